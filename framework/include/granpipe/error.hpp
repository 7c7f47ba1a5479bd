// The error hierarchy shared by the host, io/ and plugins.
//
// Messages start with the component and include the offending value, e.g.
// "coordination: min_contacts must be >= 0 (got -1)". Every error type is an Error, so a
// caller that only wants "did it work" catches one type.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace granpipe {

/// Base of every granpipe exception.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The user's input (parameters, pipeline, options) is invalid on its own.
class InputError : public Error {
 public:
  using Error::Error;
};

/// Inputs are each valid but do not fit together (schema mismatch, wrong dimension, ...).
class InconsistentInputError : public InputError {
 public:
  using InputError::InputError;
};

/// A file could not be read or written, or its content is malformed. Carries the path and,
/// where known, the line and/or the frame, so that a script can show where to look.
class FileIOError : public Error {
 public:
  FileIOError(std::string path, std::string what, std::optional<std::int64_t> line = {},
              std::optional<std::int64_t> frame = {})
      : Error(format(path, what, line, frame)),
        path_(std::move(path)),
        reason_(std::move(what)),
        line_(line),
        frame_(frame) {}

  const std::string& path() const { return path_; }
  /// What is wrong, without the path, line and frame in front.
  const std::string& reason() const { return reason_; }
  std::optional<std::int64_t> line() const { return line_; }
  std::optional<std::int64_t> frame() const { return frame_; }

 private:
  static std::string format(const std::string& path, const std::string& what,
                            std::optional<std::int64_t> line, std::optional<std::int64_t> frame) {
    std::string s = path;
    if (line) s += ":" + std::to_string(*line);
    if (frame) s += " (frame " + std::to_string(*frame) + ")";
    return s + ": " + what;
  }
  std::string path_, reason_;
  std::optional<std::int64_t> line_, frame_;
};

/// The pipeline file or the DAG it describes is invalid (unknown key, cycle, bad input ref).
class PipelineError : public InputError {
 public:
  using InputError::InputError;
};

/// A measure failed while computing; the runner adds the node and frame.
class ComputeError : public Error {
 public:
  using Error::Error;
};

/// A broken invariant inside granpipe: a bug, never the user's fault.
class InternalError : public Error {
 public:
  using Error::Error;
};

}  // namespace granpipe
