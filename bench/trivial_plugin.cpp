// A measure that does (almost) nothing: what remains of a run is the runner's own cost.
#include <granpipe/plugin.hpp>

namespace bench {
class Trivial final : public granpipe::Measure {
 public:
  static granpipe::MeasureSpec spec() {
    granpipe::MeasureSpec s;
    s.id = "bench_trivial";
    s.version = "0.1.0";
    s.summary = "Counts particles (runner-overhead benchmark)";
    s.inputs = {{"particles",
                 granpipe::RowKind::kParticle,
                 {{"id", granpipe::DType::kInt64, granpipe::Shape::kScalar}},
                 ""}};
    s.outputs = {{"scalars",
                  granpipe::RowKind::kFrame,
                  {{"n", granpipe::DType::kFloat64, granpipe::Shape::kScalar}},
                  ""}};
    return s;
  }
  explicit Trivial(const granpipe::ParamValues&) {}
  void compute(const granpipe::FrameInfo&, const granpipe::InputTables& in,
               granpipe::OutputTables& out) override {
    out.set("scalars",
            granpipe::make_frame_scalars({{"n", static_cast<double>(in.get("particles").rows())}}));
  }
};
}  // namespace bench

GRANPIPE_PLUGIN("bench_trivial", bench::Trivial)
