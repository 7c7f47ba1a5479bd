// Void cells of a 2D packing: the faces of the planar particle graph (on the torus when the
// cell is periodic), traced from the rotation system (MEASURES.md "Topology"; paper
// section 3.1). See README.md beside this file.
#pragma once

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/measure.hpp>

#include <cstdint>
#include <vector>

namespace granpipe::plugins {

class VoidCells final : public Measure {
 public:
  static MeasureSpec spec();
  explicit VoidCells(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  stats::BootstrapSettings bootstrap_;
  // Per-worker scratch, reused across frames.
  std::vector<std::int64_t> sorted_, rev_, slot_, walk_;
  std::vector<double> angle_;
  std::vector<std::uint8_t> seen_;
};

}  // namespace granpipe::plugins
