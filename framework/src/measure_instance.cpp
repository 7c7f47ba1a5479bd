#include "measure_instance.hpp"

namespace granpipe {

namespace {
void check(const gp_status& st, int32_t rc) {
  if (rc == GP_OK) return;
  if (st.code == GP_ERROR_INPUT) throw InputError(st.message);
  if (st.code == GP_ERROR_INTERNAL) throw InternalError(st.message);
  throw ComputeError(st.message);
}
}  // namespace

void ReductionHandle::accumulate(const FrameInfo& f, const OutputTables& out) {
  gp_status st{};
  check(st, e_->accumulate(r_, &f, &out, &st));
}
void ReductionHandle::merge(const ReductionHandle& later) {
  gp_status st{};
  check(st, e_->merge(r_, later.r_, &st));
}
OutputTables ReductionHandle::finish() const {
  OutputTables out;
  gp_status st{};
  check(st, e_->finish(r_, &out, &st));
  return out;
}

MeasureInstance::MeasureInstance(const PluginMeasure& m, const ParamValues& params) : m_(m) {
  gp_status st{};
  instance_ = m.entry->create(&params, &st);
  if (!instance_) throw InputError(st.message[0] ? st.message : "plugin returned no instance");
}

MeasureInstance::~MeasureInstance() {
  if (instance_) m_.entry->destroy(instance_);
}

void MeasureInstance::compute(const FrameInfo& f, const InputTables& in, OutputTables& out) {
  gp_status st{};
  check(st, m_.entry->compute(instance_, &f, &in, &out, &st));
}

std::unique_ptr<ReductionHandle> MeasureInstance::make_reduction() {
  gp_status st{};
  void* r = m_.entry->create_reduction(instance_, &st);
  check(st, st.code == GP_OK ? 0 : 1);
  return r ? std::make_unique<ReductionHandle>(m_.entry, r) : nullptr;
}

}  // namespace granpipe
