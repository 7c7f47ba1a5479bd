// Benchmarks of the kinematic measures (issue "Kinematic heterogeneity"): discrete_metric
// (rho <= 10) at 10,816 disks with 1 and 2 threads, its two BFS side by side, its scaling to 10^6
// disks, the speed/accuracy trade of sample_sources, and cell gradients per frame. Through the real
// loader, on the jittered-lattice packings of bench_measures.hpp. Figures, not pass/fail.
// Usage: bench_kinematics [--quick]
#include <spdlog/spdlog.h>

#include <cmath>

#include "allocator_policy.hpp"
#include "bench_measures.hpp"

using namespace granpipe;
using namespace granpipe::bench;

namespace {

double at(const OutputTables& out, const char* col, int rho) {
  return out.find("rho")->column(col).values<double>()[rho - 1];
}

double pairs_total(const OutputTables& out) {
  double s = 0;
  for (double p : out.find("rho")->column("pairs").values<double>()) s += p;
  return s;
}

void scene(Bench& b, int side, int reps, bool trade) {
  const Frame f = packing(side, 2);
  std::printf("2D, N = %zu particles, %zu contacts\n", f.particles.rows(), f.contacts->rows());
  InputTables in;
  in.set("particles", &f.particles);
  in.set("contacts", &*f.contacts);
  const OutputTables coord = b.run("coordination", "coordination", f, in, reps);
  in.set("graph", coord.find("graph"));
  OutputTables exact;
  // The BFS one source at a time (tree: the reference) against 64 at once (auto), alternated.
  for (int round = 0; round < 2; ++round)
    for (const char* bfs : {"tree", "auto"})
      for (const std::int64_t threads : {1, 2}) {
        ParamValues p;
        p.set("threads", threads);
        p.set("bfs", std::string(bfs));
        const auto t0 = Clock::now();
        exact = b.run("discrete_metric, bfs " + std::string(bfs) + ", " + std::to_string(threads) +
                          " thread(s)",
                      "discrete_metric", f, in, reps, p);
        const double s = std::chrono::duration<double>(Clock::now() - t0).count() / reps;
        std::printf("  %-28s %.3g pairs (rho 1..10) per frame, %.3g pairs/s\n", "",
                    pairs_total(exact), pairs_total(exact) / s);
      }
  const OutputTables vc = b.run("void_cells", "void_cells", f, in, reps);
  in.set("cells", vc.find("cells"));
  in.set("vertices", vc.find("vertices"));
  b.run("cell_gradient (void cells)", "cell_gradient", f, in, reps);
  const OutputTables dc = b.run("delaunay_cells", "delaunay_cells", f, in, 1);
  in.set("cells", dc.find("cells"));
  in.set("vertices", dc.find("vertices"));
  b.run("cell_gradient (space cells)", "cell_gradient", f, in, reps);
  if (!trade) return;
  // The trade: each statistic's error against the exact run, and the time, per fraction.
  std::printf("  sample_sources trade (rho = 1, 5, 10; |error| against all sources):\n");
  std::printf("  %8s %9s %11s %11s %11s %11s %11s\n", "fraction", "ms/frame", "pairs(10)",
              "par_mean(1)", "par_mean(5)", "perp_mean(10)", "neg_frac(1)");
  for (const double frac : {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0}) {
    ParamValues p;
    p.set("sample_sources", frac);
    const PluginMeasure& m = b.registry.get("discrete_metric");
    ParamValues all;
    for (const auto& s : m.spec.params) all.set(s.name, s.default_value);
    all.set("sample_sources", frac);
    MeasureInstance inst(m, all);
    OutputTables out;
    InputTables with = in;  // as the host wires it: the frame's mean field
    const Table mean_field = mean_field_table(f.info);
    with.set(kMeanFieldTable, &mean_field);
    const auto t0 = Clock::now();
    inst.compute(f.info, with, out);
    const double ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
    auto rel = [&](const char* c, int r) {
      return std::abs(at(out, c, r) - at(exact, c, r)) / std::abs(at(exact, c, r));
    };
    auto abs_err = [&](const char* c, int r) { return std::abs(at(out, c, r) - at(exact, c, r)); };
    std::printf("  %8.2f %9.1f %10.2f%% %11.2g %11.2g %11.2g %11.2g\n", frac, ms,
                100 * rel("pairs", 10), abs_err("par_mean", 1), abs_err("par_mean", 5),
                abs_err("perp_mean", 10), abs_err("neg_frac", 1));
  }
}

}  // namespace

int main(int argc, char** argv) {
  granpipe::apply_allocator_policy(argv, true);  // as granpipe run sets malloc
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  spdlog::set_level(spdlog::level::warn);
  Bench b;
  scene(b, 104, quick ? 2 : 5, true);      // the paper's 10,816 sites
  if (!quick) scene(b, 316, 2, false);     // 10^5
  scene(b, quick ? 200 : 1000, 1, false);  // 10^6
  return 0;
}
