// Writes frames to an H5MD 1.1 file (layout: io/H5MD_LAYOUT.md).
#pragma once

#include <map>
#include <memory>
#include <string>

#include "granpipe/frame.hpp"
#include "granpipe_io/hdf5_util.hpp"
#include "granpipe_io/unit_styles.hpp"

namespace granpipe::io {

struct H5mdWriterOptions {
  std::string author = "granpipe";
  std::string creator = "granpipe";
  std::string creator_version;  ///< defaults to granpipe's version
  /// The unit style of the frames' numbers (unit_styles.hpp), written as H5MD 1.1's units
  /// module (system = the style's name) with a `unit` on every dimensioned element; empty:
  /// not declared, no units module.
  std::string units;
};

/// Appends frames to a new H5MD file: every column of the particle table, the contact table
/// when present, the box and the cell velocity gradient. Columns may appear or vanish between
/// frames and particle counts may change (shorter frames are padded with id -1, H5MD's fill).
/// Not thread-safe; takes hdf5_lock() per call.
class H5mdWriter {
 public:
  /// Creates (truncates) `path`. @throws FileIOError when it cannot be created.
  H5mdWriter(const std::string& path, int dim, H5mdWriterOptions options = {});
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  /// @throws InputError when the frame's dimension differs from the file's.
  void append(const Frame& frame);
  /// Flushes HDF5 buffers to disk (the file stays readable if the process dies later).
  void flush();
  std::int64_t frames() const { return frames_; }

 private:
  struct Element;
  Element& element(const std::string& group_path, DType dtype, bool per_row,
                   const std::vector<hsize_t>& inner, double fill, Dimension unit,
                   std::size_t first_rows = 0);
  void append_element(Element& e, std::int64_t step, double time, std::size_t rows,
                      const void* data);

  std::string path_;
  int dim_;
  const UnitStyle* units_ = nullptr;  ///< nullptr: not declared
  H5Id file_;
  std::map<std::string, std::unique_ptr<Element>> elements_;
  std::int64_t frames_ = 0;
};

}  // namespace granpipe::io
