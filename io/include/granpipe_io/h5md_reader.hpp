// A streaming, random-access reader of H5MD files (layout: io/H5MD_LAYOUT.md).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "granpipe_io/hdf5_util.hpp"
#include "granpipe_io/source.hpp"

namespace granpipe::io {

/// Reads one frame at a time; memory holds only the frame asked for plus each element's step
/// list. Elements sampled at other steps than the positions are matched by step.
class H5mdReader final : public TrajectorySource {
 public:
  /// @throws FileIOError naming the file and the missing or malformed element.
  explicit H5mdReader(const std::string& path);
  ~H5mdReader() override;

  const SourceInfo& info() const override { return info_; }
  Frame read(std::int64_t index, const ColumnRequest& request) override;
  FrameInfo read_info(std::int64_t index) override;

 private:
  struct Element;
  Element* find(const std::string& path);
  /// Index of `step` in the element's samples, or -1 when the element has no sample there.
  std::int64_t sample_of(const Element& e, std::int64_t frame) const;
  /// Reads one sample (its first `rows_wanted` rows) into `out`, which holds `values`
  /// elements. @throws FileIOError when the sample holds another number of values.
  void read_row(const Element& e, std::int64_t sample, std::int64_t frame, void* out,
                std::size_t rows_wanted, std::size_t values) const;
  /// Reads rows [0, span) of a sample and keeps those at `slots` (present particles), in order.
  void read_slots(const Element& e, std::int64_t sample, std::int64_t frame,
                  const std::vector<std::size_t>& slots, std::size_t span, Column& col) const;
  [[noreturn]] void fail(const std::string& what, std::int64_t frame = -1) const;

  std::string path_;
  H5Id file_;
  SourceInfo info_;
  std::vector<std::int64_t> steps_;
  std::vector<double> times_;
  std::map<std::string, std::unique_ptr<Element>> elements_;
  std::array<bool, 3> periodic_{true, true, true};
};

}  // namespace granpipe::io
