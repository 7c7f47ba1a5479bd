// Contact-force heterogeneity: how unevenly the load is carried by the contacts.
#pragma once

#include <granpipe/measure.hpp>

namespace example {

class ContactForces final : public granpipe::Measure {
 public:
  static granpipe::MeasureSpec spec();
  explicit ContactForces(const granpipe::ParamValues& params);
  void compute(const granpipe::FrameInfo& frame, const granpipe::InputTables& inputs,
               granpipe::OutputTables& outputs) override;
  std::unique_ptr<granpipe::Reduction> make_reduction() const override;

 private:
  double strong_;  // a contact is "strong" above strong_ x mean |f|
};

}  // namespace example
