// Relative motion of particle pairs at discrete distance rho on the particle graph, against
// the mean field (MEASURES.md "Kinematics"; paper section 3.3, Figs. 5-7). See README.md.
#pragma once

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/measure.hpp>
#include <granpipe/stats.hpp>

#include <cstdint>
#include <vector>

namespace granpipe::plugins {

class DiscreteMetric final : public Measure {
 public:
  static MeasureSpec spec();
  explicit DiscreteMetric(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  template <int D>
  void compute_d(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs);
  int rho_max_, theta_bins_, threads_;
  double sample_;
  bool by_magnitudes_;  // normalisation: magnitudes (|L-bar| |l|) instead of |L-bar l|
  std::uint64_t seed_;
  std::size_t quantile_sample_;  // pairs per rho kept for the medians and quartiles
  bool tree_only_;  // bfs: tree (one Boost BFS per source, l summed along its path)
  stats::BootstrapSettings bootstrap_;
  std::vector<stats::RunningStats> source_stats_;  ///< the bootstrap's per-source sums
  /// Per thread and rho, the medians' samples: kept from frame to frame so that their
  /// buffers (0.5 MB each at a paper-size frame) are not faulted in anew each time.
  std::vector<std::vector<stats::HeterogeneityQuantiles>> quantiles_;
};

}  // namespace granpipe::plugins
