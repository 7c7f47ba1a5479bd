// Measures that exist only to exercise the host: failure on a chosen frame, slowness (for
// kill-and-resume), a cross-frame reduction, and ports that can be wired into a cycle.
#include <granpipe/plugin.hpp>

#include <sys/mman.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>

namespace testkit {
using namespace granpipe;

// The same source builds a second testkit (TESTKIT_V2, in a folder of its own), whose probe is
// version 0.2.0 and writes another `frame` column: a rebuilt plugin for --resume to notice.
#ifdef TESTKIT_V2
constexpr const char* kProbeVersion = "0.2.0";
constexpr double kFrameOffset = 1000;
#else
constexpr const char* kProbeVersion = "0.1.0";
constexpr double kFrameOffset = 0;
#endif

/// Per frame: the particle count and the frame index; sums particles across frames.
class Probe final : public Measure {
 public:
  static MeasureSpec spec() {
    MeasureSpec s;
    s.id = "probe";
    s.version = kProbeVersion;
    s.author = "granpipe tests";
    s.summary = "Counts particles; can fail or sleep on purpose";
    s.params = {
        {.name = "fail_at",
         .type = ParamType::kInt,
         .default_value = std::int64_t{-1},
         .min = -1.0,
         .doc = "frame index to throw on (-1: never)"},
        {.name = "fail_while",
         .type = ParamType::kString,
         .default_value = std::string(""),
         .doc = "a path: fail_at throws only while this file exists (a fault that goes away)"},
        {"sleep_ms", ParamType::kInt, std::int64_t{0}, "ms", 0.0, 60000.0, {}, "sleep per frame"},
        {"hold_mb",
         ParamType::kInt,
         std::int64_t{0},
         "MB",
         0.0,
         4096.0,
         {},
         "memory touched and given back to the kernel within each frame (a transient peak)"},
        {"scale", ParamType::kFloat, 1.0, "", 0.0, 10.0, {}, "multiplies the count"},
        {"label", ParamType::kString, std::string("a"), "", {}, {}, {"a", "b"}, "a choice"}};
    s.inputs = {{"particles", RowKind::kParticle, {{"id", DType::kInt64, Shape::kScalar}}, ""}};
    s.outputs = {{"scalars",
                  RowKind::kFrame,
                  {{"particles", DType::kFloat64, Shape::kScalar},
                   {"frame", DType::kFloat64, Shape::kScalar}},
                  ""}};
    s.summary_outputs = {{"total",
                          RowKind::kFrame,
                          {{"particles", DType::kFloat64, Shape::kScalar},
                           {"frames", DType::kFloat64, Shape::kScalar}},
                          ""}};
    return s;
  }
  explicit Probe(const ParamValues& p)
      : fail_at_(p.get_int("fail_at")),
        fail_while_(p.get_string("fail_while")),
        sleep_ms_(p.get_int("sleep_ms")),
        hold_bytes_(static_cast<std::size_t>(p.get_int("hold_mb")) << 20),
        scale_(p.get_float("scale")) {}
  void compute(const FrameInfo& f, const InputTables& in, OutputTables& out) override {
    if (sleep_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    if (hold_bytes_ > 0) {  // mapped, not malloc'd: munmap returns it, whatever malloc keeps
      void* m =
          mmap(nullptr, hold_bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (m == MAP_FAILED) throw ComputeError("probe: cannot map hold_mb");
      std::memset(m, 1, hold_bytes_);
      munmap(m, hold_bytes_);
    }
    if (f.index == fail_at_ && (fail_while_.empty() || std::filesystem::exists(fail_while_)))
      throw ComputeError("probe: failing on purpose at frame " + std::to_string(f.index));
    log_debug("probe: frame " + std::to_string(f.index));
    out.set("scalars", make_frame_scalars(
                           {{"particles", scale_ * static_cast<double>(in.get("particles").rows())},
                            {"frame", kFrameOffset + static_cast<double>(f.index)}}));
  }
  struct Sum final : Reduction {
    double particles = 0, frames = 0;
    void accumulate(const FrameInfo&, const OutputTables& o) override {
      particles += o.find("scalars")->column("particles").values<double>()[0];
      frames += 1;
    }
    void merge(const Reduction& later) override {
      const auto& l = dynamic_cast<const Sum&>(later);
      particles += l.particles;
      frames += l.frames;
    }
    OutputTables finish() const override {
      OutputTables o;
      o.set("total", make_frame_scalars({{"particles", particles}, {"frames", frames}}));
      return o;
    }
  };
  std::unique_ptr<Reduction> make_reduction() const override { return std::make_unique<Sum>(); }

 private:
  std::int64_t fail_at_;
  std::string fail_while_;
  std::int64_t sleep_ms_;
  std::size_t hold_bytes_;
  double scale_;
};

/// Passes on the first column of its frame-table input as `value`: two of these can be wired
/// into a cycle, and one downstream of probe depends on it.
class Echo final : public Measure {
 public:
  static MeasureSpec spec() {
    MeasureSpec s;
    s.id = "echo";
    s.version = "0.1.0";
    s.summary = "Passes on the first column of its frame-table input";
    s.inputs = {{"in", RowKind::kFrame, {}, ""}};
    s.outputs = {{"out", RowKind::kFrame, {{"value", DType::kFloat64, Shape::kScalar}}, ""}};
    return s;
  }
  explicit Echo(const ParamValues&) {}
  void compute(const FrameInfo&, const InputTables& in, OutputTables& out) override {
    const Table& t = in.get("in");
    if (t.columns().empty() || t.columns().front().dtype() != DType::kFloat64)
      throw ComputeError("echo: the input's first column is not float64");
    out.set("out", make_frame_scalars({{"value", t.columns().front().values<double>()[0]}}));
  }
};

/// Consumes an edge table (the coordination graph): wiring it to a particle table is a
/// schema mismatch.
class EdgeCount final : public Measure {
 public:
  static MeasureSpec spec() {
    MeasureSpec s;
    s.id = "edge_count";
    s.version = "0.1.0";
    s.summary = "Counts the edges of a graph";
    s.inputs = {{"graph",
                 RowKind::kEdge,
                 {{"src", DType::kInt64, Shape::kScalar}, {"dst", DType::kInt64, Shape::kScalar}},
                 ""}};
    s.outputs = {{"scalars", RowKind::kFrame, {{"edges", DType::kFloat64, Shape::kScalar}}, ""}};
    return s;
  }
  explicit EdgeCount(const ParamValues&) {}
  void compute(const FrameInfo&, const InputTables& in, OutputTables& out) override {
    out.set("scalars",
            make_frame_scalars({{"edges", static_cast<double>(in.get("graph").rows())}}));
  }
};

/// One large output column (`mb` MiB of float64 bins): a block from the SDK's large buffers,
/// made in the plugin and freed by the host.
class Filler final : public Measure {
 public:
  static MeasureSpec spec() {
    MeasureSpec s;
    s.id = "filler";
    s.version = "0.1.0";
    s.summary = "A large output column";
    s.params = {{"mb", ParamType::kInt, std::int64_t{8}, "MiB", 1.0, 1024.0, {}, "column size"}};
    s.outputs = {{"bins", RowKind::kBin, {{"value", DType::kFloat64, Shape::kScalar}}, ""}};
    return s;
  }
  explicit Filler(const ParamValues& p) : rows_(static_cast<std::size_t>(p.get_int("mb")) << 17) {}
  void compute(const FrameInfo&, const InputTables&, OutputTables& out) override {
    Table t(RowKind::kBin, rows_, 2);
    auto v = t.add_values<double>("value");
    for (std::size_t k = 0; k < rows_; ++k) v[k] = static_cast<double>(k);
    out.set("bins", std::move(t));
  }

 private:
  std::size_t rows_;
};
}  // namespace testkit

namespace testkit {

/// A per-particle output broken on purpose, as a third party's plugin might break it: a
/// table a row short, a column a row short, NaN in a column, NaN in a column declared finite.
class Misbehave final : public Measure {
 public:
  static MeasureSpec spec() {
    MeasureSpec s;
    s.id = "misbehave";
    s.version = "0.1.0";
    s.author = "granpipe tests";
    s.summary = "Writes a per-particle table broken in the way `fault` says";
    s.params = {{"fault",
                 ParamType::kString,
                 std::string("none"),
                 "",
                 {},
                 {},
                 {"none", "short_table", "short_column", "nan", "nan_in_finite"},
                 "what to break"}};
    s.inputs = {{"particles", RowKind::kParticle, {{"id", DType::kInt64, Shape::kScalar}}, ""}};
    ColumnSpec strict{"strict", DType::kFloat64, Shape::kScalar, "1", "declared finite"};
    strict.finite = true;
    s.outputs = {{"particles",
                  RowKind::kParticle,
                  {{"value", DType::kFloat64, Shape::kScalar, "1", "may be NaN"}, strict},
                  ""}};
    return s;
  }
  explicit Misbehave(const ParamValues& p) : fault_(p.get_string("fault")) {}
  void compute(const FrameInfo&, const InputTables& in, OutputTables& out) override {
    const std::size_t n = in.get("particles").rows();
    Table t(RowKind::kParticle, fault_ == "short_table" ? n - 1 : n);
    auto v = t.add_values<double>("value");
    auto st = t.add_values<double>("strict");
    for (std::size_t k = 0; k < v.size(); ++k) v[k] = st[k] = static_cast<double>(k);
    if (fault_ == "nan") v[0] = std::nan("");
    if (fault_ == "nan_in_finite") st[0] = std::nan("");
    // Column::resize is the table's alone; assigning a column of another length is what is
    // left to a plugin, and the host refuses it.
    if (fault_ == "short_column")
      t.column("value") = Column("value", DType::kFloat64, Shape::kScalar, 1, n - 1);
    out.set("particles", std::move(t));
  }

 private:
  std::string fault_;
};

}  // namespace testkit

namespace testkit {

/// Another estimate of the mean field: a rigid spin at rate w, L = [[0, -w], [w, 0]] in the xy
/// plane, for a pipeline to wire into a measure's `mean_field` input instead of the source's.
class ConstantField final : public Measure {
 public:
  static MeasureSpec spec() {
    MeasureSpec s;
    s.id = "constant_field";
    s.version = "0.1.0";
    s.summary = "A mean field of our own: a rigid spin at rate w";
    s.params = {{"w", ParamType::kFloat, 0.25, "1/time", -1e6, 1e6, {}, "spin rate"}};
    s.outputs = {{"field",
                  RowKind::kFrame,
                  {{"L", DType::kFloat64, Shape::kTensor, "1/time", "the spin's gradient"}},
                  ""}};
    return s;
  }
  explicit ConstantField(const ParamValues& p) : w_(p.get_float("w")) {}
  void compute(const FrameInfo& f, const InputTables&, OutputTables& out) override {
    Eigen::MatrixXd L = Eigen::MatrixXd::Zero(f.dim, f.dim);
    L(0, 1) = -w_;
    L(1, 0) = w_;
    out.set("field", FrameRow(f.dim).add("L", L).take());
  }

 private:
  double w_;
};

}  // namespace testkit

GRANPIPE_PLUGIN("testkit", testkit::Probe, testkit::Echo, testkit::EdgeCount, testkit::Misbehave,
                testkit::ConstantField, testkit::Filler)
