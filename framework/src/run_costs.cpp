#include "run_costs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "granpipe/quantile_sketch.hpp"

namespace granpipe {

CostStats cost_stats(std::span<const double> seconds, std::span<const std::int64_t> peak_bytes) {
  CostStats s;
  std::vector<double> t;
  for (double v : seconds)
    if (!std::isnan(v)) t.push_back(v);
  for (std::int64_t p : peak_bytes) s.peak_max = std::max(s.peak_max, p);
  s.frames = t.size();
  if (t.empty()) return s;
  for (double v : t) s.total += v;
  s.mean = s.total / static_cast<double>(t.size());
  s.max = *std::max_element(t.begin(), t.end());
  s.median = stats::quantile_in_place(t, 0.5);
  return s;
}

std::string duration_text(double seconds) {
  char buf[32];
  if (std::isnan(seconds)) return "-";
  if (seconds >= 10)
    std::snprintf(buf, sizeof buf, "%.1f s", seconds);
  else if (seconds >= 1)
    std::snprintf(buf, sizeof buf, "%.2f s", seconds);
  else if (seconds >= 1e-3)
    std::snprintf(buf, sizeof buf, "%.3g ms", seconds * 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.3g us", seconds * 1e6);
  return buf;
}

std::string peak_text(std::int64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "+%.3g MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

std::vector<std::string> run_cost_lines(const RunCosts& costs) {
  const CostStats read = cost_stats(costs.read_seconds, {});
  std::vector<CostStats> node;
  double total = 0;
  for (const NodeCosts& n : costs.nodes) {
    node.push_back(cost_stats(n.seconds, n.peak_bytes));
    total += node.back().total;
  }
  if (read.frames == 0 && total == 0) return {};
  std::string times = "time per frame (median of " + std::to_string(read.frames) +
                      " frames): read " + duration_text(read.median);
  std::string peaks;
  for (std::size_t k = 0; k < costs.nodes.size(); ++k) {
    const CostStats& s = node[k];
    if (!s.frames) continue;
    times += "; " + costs.nodes[k].node + " " + duration_text(s.median);
    if (total > 0) {
      char share[16];
      std::snprintf(share, sizeof share, " (%.0f%%)", 100 * s.total / total);
      times += share;
    }
    if (s.peak_max >= 0)
      peaks += (peaks.empty() ? "" : ", ") + costs.nodes[k].node + " " + peak_text(s.peak_max);
  }
  std::vector<std::string> lines{times};
  if (!peaks.empty()) lines.push_back("largest memory peak per node: " + peaks);
  if (const CostStats w = cost_stats(costs.write_seconds, {}); w.frames > 0)
    lines.push_back("frame records written in " + duration_text(w.median) + " (median of " +
                    std::to_string(w.frames) + " frames)");
  return lines;
}

std::string frame_cost_text(double read_seconds, const std::vector<NodeRecordView>& nodes) {
  std::string s = "read " + duration_text(read_seconds);
  for (const NodeRecordView& n : nodes) {
    if (std::isnan(n.cost.seconds)) continue;
    s += "; " + n.node + " " + duration_text(n.cost.seconds);
    if (n.cost.peak_bytes >= 0) {
      s += " (" + peak_text(n.cost.peak_bytes);
      if (n.cost.base_bytes >= 0) {
        char on[32];
        std::snprintf(on, sizeof on, " on %.4g MB", static_cast<double>(n.cost.base_bytes) / 1e6);
        s += on;
      }
      s += ")";
    }
  }
  return s;
}

}  // namespace granpipe
