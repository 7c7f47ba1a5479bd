// Particle rotation rates against the mean deformation rate, omega^k / |L-bar| (MEASURES.md
// "Rotation"; paper section 3.3, Fig. 12). See README.md beside this file.
#pragma once

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/measure.hpp>

namespace granpipe::plugins {

class Rotation final : public Measure {
 public:
  static MeasureSpec spec();
  explicit Rotation(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  int sign_;  ///< +1: counter-clockwise only, -1: clockwise only, 0: all
  int axis_;  ///< 3D: the axis (0-based) whose component the sign filter and means use
  stats::BootstrapSettings bootstrap_;
};

}  // namespace granpipe::plugins
