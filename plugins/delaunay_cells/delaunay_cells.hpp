// Bagi's space cells: the triangles (2D) or tetrahedra (3D) of the regular (weighted)
// Delaunay triangulation of the particles, periodic cells included (MEASURES.md "Topology",
// 3D). See README.md beside this file.
#pragma once

#include <granpipe/measure.hpp>

namespace granpipe::plugins {

class DelaunayCells final : public Measure {
 public:
  static MeasureSpec spec();
  explicit DelaunayCells(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

 private:
  template <int D>
  void compute_d(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs);
  bool weighted_;
};

}  // namespace granpipe::plugins
