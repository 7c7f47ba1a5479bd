// What a run cost, frame by frame and node by node: the figures results.h5 keeps under
// provenance/timings, and their summaries for the log (-v: every frame) and the report.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "frame_record.hpp"

namespace granpipe {

struct NodeCosts {
  std::string node;
  std::vector<double> seconds;           ///< per frame; NaN: not computed there
  std::vector<std::int64_t> peak_bytes;  ///< per frame; -1: not measured
};

/// Per frame of results.h5 (in its frame order).
struct RunCosts {
  std::vector<double> read_seconds;
  std::vector<double> write_seconds;  ///< writing the frame's record (NaN: not known)
  std::vector<NodeCosts> nodes;  ///< in the pipeline's order
};

/// A node's (or the reading's) cost over the frames that have one.
struct CostStats {
  std::size_t frames = 0;  ///< frames with a time
  double median = std::numeric_limits<double>::quiet_NaN(), mean = median, max = median;
  double total = 0;
  std::int64_t peak_max = -1;  ///< the largest measured peak; -1: none measured
};
CostStats cost_stats(std::span<const double> seconds, std::span<const std::int64_t> peak_bytes);

/// The run's summary for the log: the median time per frame of the reading and of each node
/// with its share of all nodes' time (as the report gives it), each node's largest peak
/// where measured, and the median time of writing a frame's record.
std::vector<std::string> run_cost_lines(const RunCosts& costs);

/// One frame's costs in a line: "read 12.1 ms; coordination 1.3 ms (+0.4 MB), ...".
std::string frame_cost_text(double read_seconds, const std::vector<NodeRecordView>& nodes);

/// "12.3 ms", "1.25 s", "540 us": a duration for people.
std::string duration_text(double seconds);
/// "+12.4 MB": a peak's rise.
std::string peak_text(std::int64_t bytes);

}  // namespace granpipe
