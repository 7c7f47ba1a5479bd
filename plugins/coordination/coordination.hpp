// Coordination number on the particle graph, with iterative removal of unattached particles
// (MEASURES.md "Topology"; paper section 3.1). See README.md beside this file.
#pragma once

#include <granpipe/measure.hpp>

namespace granpipe::plugins {

class Coordination final : public Measure {
 public:
  static MeasureSpec spec();
  explicit Coordination(const ParamValues& params);
  void compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) override;

  /// The min_contacts in force for a dimension (the parameter, or 2 in 2D / 3 in 3D for 0).
  int min_contacts(int dim) const { return min_contacts_ > 0 ? min_contacts_ : (dim == 2 ? 2 : 3); }

 private:
  int min_contacts_;
};

}  // namespace granpipe::plugins
