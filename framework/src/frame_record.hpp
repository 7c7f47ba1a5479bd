// The on-disk record of one finished frame in results/.partial/: its FrameInfo and, per node,
// which plugin build computed it, whether it failed (and why), and its stored output tables
// as raw column bytes, streamed to and from the columns' memory. A private format (not HDF5) so
// that workers write it without the process-wide HDF5 lock and without HDF5's per-file set-up cost;
// a checksum trailer rejects a damaged record. results.h5 is built from these, and --resume decides
// from them, node by node, what to recompute.
#pragma once

#include <filesystem>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "granpipe/measure.hpp"

namespace granpipe {

/// What one node cost on one frame: wall time of its compute and of the host's checks of its
/// outputs, and the rise of the process's peak resident memory over its size when the node
/// began (-1: not measured, as with -j > 1, where threads share the process's memory).
struct NodeCost {
  double seconds = std::numeric_limits<double>::quiet_NaN();
  std::int64_t peak_bytes = -1;
  /// The resident size when the node began, for the -v log (so base + peak is where the
  /// process stood); not in the record: -1 for a result kept from an earlier run.
  std::int64_t base_bytes = -1;
};

/// One node's result on one frame, as stored.
struct NodeRecord {
  std::string node;
  std::string build;    ///< plugin id, version and library SHA-256 that computed it
  std::string failure;  ///< empty when computed; else why not (and no tables)
  OutputTables tables;
  NodeCost cost;
};

struct FrameRecordData {
  std::int64_t position = 0;
  FrameInfo info;  ///< all of it: index, step, time, dim, cell, rates, mean field
  std::vector<std::int64_t> ids;  ///< the frame's particle ids, row by row (empty: none)
  double read_seconds = std::numeric_limits<double>::quiet_NaN();  ///< reading the frame
  std::vector<NodeRecord> nodes;
  /// Writing the record: the frame's part and every node's section, all but this field and
  /// the trailer.
  double write_seconds = std::numeric_limits<double>::quiet_NaN();
  const NodeRecord* find(const std::string& node) const;
};

/// What to write of one node: a view on tables owned elsewhere (a fresh computation, or the
/// record of an earlier run kept by --resume).
struct NodeRecordView {
  std::string node, build, failure;
  const OutputTables* tables = nullptr;  ///< null when the node failed
  std::vector<std::string> ports;        ///< which of `tables` to keep
  NodeCost cost;
};

/// A record written as its frame is computed: the frame's part when constructed, then each
/// node's as the node finishes, in the order the frame runs them (run_order.hpp; read back
/// by name), so its tables can be freed once written and no longer needed downstream (at 10⁶
/// particles a frame's outputs are about 900 MB), then finish(). Writes `file` itself, not
/// atomically (the caller renames a temporary name).
/// @throws FileIOError naming the file when it cannot be written.
class FrameRecordWriter {
 public:
  FrameRecordWriter(const std::filesystem::path& file, std::int64_t position, const FrameInfo& info,
                    std::span<const std::int64_t> ids, double read_seconds, std::size_t nodes);
  FrameRecordWriter(const FrameRecordWriter&) = delete;
  FrameRecordWriter& operator=(const FrameRecordWriter&) = delete;
  ~FrameRecordWriter();
  void node(const NodeRecordView& n);
  /// The time spent writing (itself a field of the record), then the trailer; every
  /// announced node must have been written.
  void finish();
  /// Wall time spent writing so far.
  double seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes the record to `file` as it goes (the caller writes a temporary name and renames it).
/// @throws FileIOError naming the file when it cannot be written whole.
void write_frame_record(const std::filesystem::path& file, std::int64_t position,
                        const FrameInfo& info, std::span<const std::int64_t> ids,
                        double read_seconds, const std::vector<NodeRecordView>& nodes);
/// @throws FileIOError naming the file when it is not a complete, undamaged record of this
/// version.
FrameRecordData read_frame_record(const std::filesystem::path& file);

}  // namespace granpipe
