// Particle stress sigma^k from contact forces, its heterogeneity against the assembly stress,
// and the check against the contact assembly stress (MEASURES.md "Particle stress"; paper
// section 3.4). See README.md beside this file.
#pragma once

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/measure.hpp>

#include <string>

namespace granpipe::plugins {

class ParticleStress final : public Measure {
 public:
  static MeasureSpec spec();
  explicit ParticleStress(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  template <int D>
  void compute_d(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs);
  bool half_branch_;  ///< lever "half_branch": l/2 (LAMMPS stress/atom) instead of r eta
  bool laguerre_;     ///< area "laguerre": A^k from delaunay_cells instead of solid / phi
  // The reading of sigma^k against sigma-bar (par, perp, align): which part of the tensors
  // is compared and with which inner product. The paper's text leaves these open.
  bool deviatoric_;   ///< compare "deviatoric": s = sigma - (tr sigma / d) I
  bool symmetric_;    ///< symmetric: the symmetric part (sigma + sigma^T)/2
  bool independent_;  ///< inner_product "independent": each off-diagonal pair once
  double hist_lo_, hist_hi_;
  int hist_bins_;
  stats::BootstrapSettings bootstrap_;
};

}  // namespace granpipe::plugins
