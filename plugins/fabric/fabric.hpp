// Local and assembly fabric tensors and their anisotropy (MEASURES.md "Fabric"; paper
// section 3.2, eqs. labelled eq:beta and eq:Fbar). See README.md beside this file.
#pragma once

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/measure.hpp>

#include <Eigen/Core>

namespace granpipe::plugins {

/// beta of a symmetric d x d tensor: |T'| / sqrt(2), T' = T - (tr T / d) I. In 2D this is
/// sqrt(((T11 - T22)/2)^2 + T12^2), the beta of T'T' = beta^2 I (eq:beta).
template <int D>
double anisotropy(const Eigen::Matrix<double, D, D>& t) {
  const Eigen::Matrix<double, D, D> dev =
      t - (t.trace() / D) * Eigen::Matrix<double, D, D>::Identity();
  return dev.norm() / std::sqrt(2.0);
}

class Fabric final : public Measure {
 public:
  static MeasureSpec spec();
  explicit Fabric(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  template <int D>
  void compute_d(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs);
  stats::BootstrapSettings bootstrap_;
};

}  // namespace granpipe::plugins
