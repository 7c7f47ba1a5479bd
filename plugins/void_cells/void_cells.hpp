// Void cells of a 2D packing: the faces of the planar particle graph (on the torus when the
// cell is periodic), traced from the rotation system (MEASURES.md "Topology"; paper
// section 3.1). See README.md beside this file.
#pragma once

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/measure.hpp>

namespace granpipe::plugins {

class VoidCells final : public Measure {
 public:
  static MeasureSpec spec();
  explicit VoidCells(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  stats::BootstrapSettings bootstrap_;
};

}  // namespace granpipe::plugins
