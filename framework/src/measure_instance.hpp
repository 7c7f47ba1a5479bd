// Host-side handles over a plugin's C entry: an instance, a reduction. They turn the C status
// back into exceptions carrying the plugin's message.
#pragma once

#include <memory>
#include <string>

#include "plugin_loader.hpp"

namespace granpipe {

class ReductionHandle {
 public:
  ReductionHandle(const gp_measure_entry* e, void* r) : e_(e), r_(r) {}
  ReductionHandle(const ReductionHandle&) = delete;
  ReductionHandle& operator=(const ReductionHandle&) = delete;
  ~ReductionHandle() {
    if (r_) e_->destroy_reduction(r_);
  }
  void accumulate(const FrameInfo& f, const OutputTables& out);
  void merge(const ReductionHandle& later);
  OutputTables finish() const;

 private:
  const gp_measure_entry* e_;
  void* r_;
};

class MeasureInstance {
 public:
  /// @throws InputError when the plugin refuses the parameters.
  MeasureInstance(const PluginMeasure& m, const ParamValues& params);
  MeasureInstance(const MeasureInstance&) = delete;
  MeasureInstance& operator=(const MeasureInstance&) = delete;
  ~MeasureInstance();
  /// @throws ComputeError (or InputError for GP_ERROR_INPUT) with the plugin's message.
  void compute(const FrameInfo& f, const InputTables& in, OutputTables& out);
  /// nullptr when the measure has no reduction.
  std::unique_ptr<ReductionHandle> make_reduction();

 private:
  const PluginMeasure& m_;
  void* instance_ = nullptr;
};

}  // namespace granpipe
