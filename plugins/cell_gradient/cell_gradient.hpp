// Velocity gradients of void cells and space cells by the boundary formula, their
// heterogeneity against L-bar, the ranked distribution and the microband filter
// (MEASURES.md "Void-cell deformation"; paper section 3.3, Figs. 8-9). See README.md.
#pragma once

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/measure.hpp>

#include <Eigen/Core>

namespace granpipe::plugins {

class CellGradient final : public Measure {
 public:
  static MeasureSpec spec();
  explicit CellGradient(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  template <int D>
  void compute_d(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs);
  Eigen::Matrix2d phi_;
  int bins_;
  double min_area_ratio_;
  stats::BootstrapSettings bootstrap_;
};

}  // namespace granpipe::plugins
