// Read access to a finished results.h5 (layout: results_store.hpp), for what is made from the
// results after a run: figures, the HTML report, VTU files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "granpipe_io/hdf5_util.hpp"

namespace granpipe::report {

/// A dataset as doubles, row-major, with its shape (rows first).
struct Array {
  std::vector<double> values;
  std::vector<std::size_t> shape;
  std::size_t rows() const { return shape.empty() ? 0 : shape[0]; }
  /// Components per row (1 for a column of scalars).
  std::size_t width() const { return rows() ? values.size() / rows() : 0; }
  double at(std::size_t row, std::size_t component = 0) const {
    return values[row * width() + component];
  }
};

class ResultsFile {
 public:
  /// @throws FileIOError when the file cannot be opened.
  explicit ResultsFile(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  /// /frames: one row per finished frame, in order.
  const std::vector<std::int64_t>& positions() const { return positions_; }
  const std::vector<std::int64_t>& steps() const { return steps_; }
  const std::vector<double>& times() const { return times_; }

  /// `path` relative to the file's root, e.g. "nodes/coordination/scalars/n_eff_cov";
  /// nullopt when absent. @throws FileIOError when present but unreadable.
  std::optional<Array> read(const std::string& path) const;
  /// The group of a per-frame table: nodes/<node>/<output>/frame_<position>.
  static std::string frame_group(const std::string& node, const std::string& output,
                                 std::int64_t position);
  /// A per-frame table's column: frame_group(...)/<column>.
  std::optional<Array> frame_column(const std::string& node, const std::string& output,
                                    std::int64_t position, const std::string& column) const;
  /// A string dataset or attribute-free text ("" when absent).
  std::string text(const std::string& path) const;
  /// A string attribute of the object at `path` ("" when absent).
  std::string attribute(const std::string& path, const std::string& name) const;
  /// The names directly under a group (none when absent).
  std::vector<std::string> children(const std::string& group) const;

 private:
  std::filesystem::path path_;
  io::H5Id file_;
  std::vector<std::int64_t> positions_, steps_;
  std::vector<double> times_;
};

}  // namespace granpipe::report
