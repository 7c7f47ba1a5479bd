// The mean field L-bar of a frame, its parts D-bar and W-bar, and where it came from
// (MEASURES.md "Kinematics"). See README.md beside this file.
#pragma once

#include <granpipe/measure.hpp>

namespace granpipe::plugins {

class MeanField final : public Measure {
 public:
  static MeasureSpec spec();
  explicit MeanField(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  template <int D>
  void compute_d(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs);
};

}  // namespace granpipe::plugins
