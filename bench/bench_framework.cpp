// Benchmarks of the framework (issue "Framework foundation"): figures, not pass/fail.
//  1. runner overhead per frame: a trivial measure over many small frames, -j 1 and -j 2;
//  2. coordination throughput (particles/s) and peak memory at 10^4 and 10^6 particles;
//  3. contact detection from geometry (io/) at 10^4 and 10^6 disks and 10^5 spheres;
//  4. pipeline-file validation (parse + build_dag) at 10^3..1.75*10^5 nodes: it must scale
//     linearly (a sort inside Kahn's loop once made it quadratic);
//  5. memory from the kernel: writing 256 MiB of fresh pages (4 KiB, and transparent huge
//     pages where the kernel offers them) against writing it again, the cost behind
//     allocator_policy.hpp.
// Usage: bench_framework [--quick]
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "../plugins/coordination/coordination.hpp"
#include "allocator_policy.hpp"
#include "granpipe_io/contact_detection.hpp"
#include "granpipe_io/h5md_reader.hpp"
#include "granpipe_io/h5md_writer.hpp"
#include "pipeline_file.hpp"
#include "pipeline_graph.hpp"
#include "plugin_loader.hpp"
#include "runner.hpp"

namespace fs = std::filesystem;
using namespace granpipe;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

void runner_overhead(int frames, const fs::path& work) {
  const fs::path traj = work / "many_frames.h5";
  {
    io::H5mdWriter w(traj.string(), 2);
    Frame f;
    f.info.dim = 2;
    f.info.cell = Cell::orthogonal(2, Eigen::Vector3d::Zero(), Eigen::Vector3d(10, 10, 1),
                                   {true, true, false});
    f.particles = Table(RowKind::kParticle, 100, 2);
    auto id = f.particles.add_values<std::int64_t>("id");
    auto x = f.particles.add_values<double>("position", Shape::kVector);
    for (int k = 0; k < 100; ++k) {
      id[k] = k;
      x[2 * k] = k % 10;
      x[2 * k + 1] = k / 10;
    }
    for (int t = 0; t < frames; ++t) {
      f.info.step = t;
      w.append(f);
    }
  }
  PluginRegistry reg;
  reg.load_directories({BENCH_PLUGIN_DIR});
  for (int jobs : {1, 2}) {
    const std::string yaml =
        "source: {format: h5md, path: " + traj.string() +
        "}\nnodes: {t: {plugin: bench_trivial}}\noutput: {dir: " + (work / "out").string() +
        ", want: t}\n";
    const PipelineSpec spec = parse_pipeline_text(yaml, work / "p.yaml");
    io::H5mdReader src(traj.string());
    const Dag dag = build_dag(spec, reg, &src.info());
    RunOptions opt;
    opt.jobs = jobs;
    opt.progress = false;
    const auto t0 = Clock::now();
    const RunReport r = run_pipeline(spec, dag, src, opt);
    const double s = seconds_since(t0);
    std::printf(
        "runner overhead   -j %d: %d frames of 100 particles in %.3f s = %.1f us/frame (read + "
        "compute + "
        "atomic per-frame file + assembly)%s\n",
        jobs, frames, s, 1e6 * s / frames, r.exit_code == 0 ? "" : "  [RUN FAILED]");
  }
}

/// A periodic triangular lattice of n ~ side^2 particles with 15% of bonds removed at random:
/// n = 6 less the removed bonds, with rattlers and dangling particles for the pruning to do.
void lattice_frame(int side, Table& particles, Table& contacts) {
  const std::int64_t n = static_cast<std::int64_t>(side) * side;
  particles = Table(RowKind::kParticle, n, 2);
  auto id = particles.add_values<std::int64_t>("id");
  for (std::int64_t k = 0; k < n; ++k) id[k] = k;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::array<std::int64_t, 4>> bonds;
  bonds.reserve(3 * n);
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c) {
      const std::int64_t a = static_cast<std::int64_t>(r) * side + c;
      const int nbr[3][2] = {{0, 1}, {1, 0}, {1, (r % 2) ? 1 : -1}};
      for (const auto& o : nbr) {
        if (u(rng) < 0.15) continue;
        const int rr = r + o[0], cc = c + o[1];
        const std::int64_t b =
            static_cast<std::int64_t>((rr + side) % side) * side + (cc + side) % side;
        bonds.push_back({a, b, cc >= side ? 1 : cc < 0 ? -1 : 0, rr >= side ? 1 : 0});
      }
    }
  contacts = Table(RowKind::kContact, bonds.size(), 2);
  auto ci = contacts.add_values<std::int64_t>("i");
  auto cj = contacts.add_values<std::int64_t>("j");
  auto cs = contacts.add_raw("shift", DType::kInt32, Shape::kVector, 2).values<std::int32_t>();
  for (std::size_t k = 0; k < bonds.size(); ++k) {
    ci[k] = bonds[k][0];
    cj[k] = bonds[k][1];
    cs[2 * k] = static_cast<std::int32_t>(bonds[k][2]);
    cs[2 * k + 1] = static_cast<std::int32_t>(bonds[k][3]);
  }
}

void coordination_throughput(int side, int reps) {
  Table particles, contacts;
  lattice_frame(side, particles, contacts);
  const long rss_input = peak_rss_kib();
  ParamValues p;
  p.set("min_contacts", std::int64_t{2});
  plugins::Coordination c(p);
  FrameInfo f;
  f.dim = 2;
  InputTables in;
  in.set("particles", &particles);
  in.set("contacts", &contacts);
  std::vector<double> times;
  double n_eff = 0;
  for (int r = 0; r < reps; ++r) {
    OutputTables out;
    const auto t0 = Clock::now();
    c.compute(f, in, out);
    times.push_back(seconds_since(t0));
    n_eff = out.find("scalars")->column("n_eff_mean").values<double>()[0];
  }
  std::sort(times.begin(), times.end());
  const double med = times[times.size() / 2];
  std::printf(
      "coordination      N = %9lld, %9zu contacts: median %.4f s/frame over %d reps = %.3g "
      "particles/s; "
      "peak RSS %.1f MiB (input frame alone %.1f MiB); n_eff_mean %.3f\n",
      static_cast<long long>(particles.rows()), contacts.rows(), med, reps, particles.rows() / med,
      peak_rss_kib() / 1024.0, rss_input / 1024.0, n_eff);
}

/// Contact detection from geometry: a jittered triangular packing of side^2 disks (radii
/// 0.5 +- 5%, spacing 0.98: about six contacts each) in a periodic cell, 2D; and a jittered
/// cubic packing in 3D.
void detection_throughput(int side, int dim) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::int64_t n = dim == 2 ? static_cast<std::int64_t>(side) * side
                                  : static_cast<std::int64_t>(side) * side * side;
  Table p(RowKind::kParticle, n, dim);
  auto r = p.add_values<double>("radius");
  auto x = p.add_values<double>("position", Shape::kVector);
  const double a = 0.98;
  for (std::int64_t k = 0; k < n; ++k) {
    r[k] = 0.5 * (1 + 0.05 * u(rng));
    if (dim == 2) {
      const int row = static_cast<int>(k / side), col = static_cast<int>(k % side);
      x[2 * k] = a * (col + 0.5 * (row % 2)) + 0.01 * u(rng);
      x[2 * k + 1] = a * row * std::sqrt(3.0) / 2 + 0.01 * u(rng);
    } else {
      const std::int64_t i = k % side, j = (k / side) % side,
                         l = k / (static_cast<std::int64_t>(side) * side);
      x[3 * k] = a * i + 0.01 * u(rng);
      x[3 * k + 1] = a * j + 0.01 * u(rng);
      x[3 * k + 2] = a * l + 0.01 * u(rng);
    }
  }
  const Eigen::Vector3d hi = dim == 2 ? Eigen::Vector3d(a * side, a * side * std::sqrt(3.0) / 2, 1)
                                      : Eigen::Vector3d::Constant(a * side);
  const Cell cell = Cell::orthogonal(dim, Eigen::Vector3d::Zero(), hi, {true, true, dim == 3});
  const auto t0 = Clock::now();
  const Table c = io::detect_contacts(p, cell, 0.0);
  const double s = seconds_since(t0);
  std::printf(
      "contact detection %dD N = %9lld: %.3f s, %9zu contacts (%.2f per particle), %.3g "
      "particles/s, peak RSS %.0f MiB\n",
      dim, static_cast<long long>(n), s, c.rows(), 2.0 * c.rows() / n, n / s,
      peak_rss_kib() / 1024.0);
}

/// Writes a fresh anonymous mapping of 256 MiB a byte every 4 KiB, then all of it again; with
/// `huge`, the mapping is advised for transparent huge pages first. Prints GB/s and the cost
/// of a 4 KiB page, fresh and reused.
void fresh_memory(bool huge) {
  const std::size_t n = std::size_t{256} << 20;
  void* m = mmap(nullptr, n, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) return;
  const bool advised = huge && madvise(m, n, MADV_HUGEPAGE) == 0;
  auto* p = static_cast<volatile char*>(m);
  auto t0 = Clock::now();
  for (std::size_t i = 0; i < n; i += 4096) p[i] = 1;
  const double fresh = seconds_since(t0);
  t0 = Clock::now();
  for (std::size_t i = 0; i < n; i += 4096) p[i] = 2;
  const double again = seconds_since(t0);
  munmap(m, n);
  const double pages = static_cast<double>(n / 4096);
  std::printf(
      "memory from the kernel, %-22s fresh %7.2f GB/s (%6.2f us a 4 KiB page), "
      "written again %7.3f us a page\n",
      huge ? (advised ? "huge pages advised:" : "huge pages refused:") : "4 KiB pages:",
      static_cast<double>(n) / fresh / 1e9, 1e6 * fresh / pages, 1e6 * again / pages);
}

}  // namespace

/// Parses and validates a pipeline of `nodes` bench_trivial nodes, every one wanted.
void pipeline_validation(int nodes, const fs::path& work) {
  const fs::path p = work / ("pipeline_" + std::to_string(nodes) + ".yaml");
  {
    std::ofstream out(p);
    out << "source: {format: h5md, path: none.h5}\nnodes:\n";
    for (int k = 0; k < nodes; ++k) out << "  n" << k << ": {plugin: bench_trivial}\n";
    out << "output: {dir: out, want: [";
    for (int k = 0; k < nodes; ++k) out << (k ? ", n" : "n") << k;
    out << "]}\n";
  }
  PluginRegistry registry;
  registry.load_directories({BENCH_PLUGIN_DIR});
  const auto t0 = Clock::now();
  const PipelineSpec spec = parse_pipeline_file(p);
  const double parse = seconds_since(t0);
  const auto t1 = Clock::now();
  const Dag dag = build_dag(spec, registry, nullptr);
  const double validate = seconds_since(t1);
  std::printf(
      "pipeline validation: %7d nodes (%5.1f MB): parse %6.3f s, build_dag %6.3f s, "
      "%5.2f us/node, peak RSS %ld MiB\n",
      nodes, static_cast<double>(fs::file_size(p)) / 1e6, parse, validate,
      1e6 * (parse + validate) / nodes, peak_rss_kib() / 1024);
  if (dag.nodes.size() != static_cast<std::size_t>(nodes)) std::printf("  (wrong node count)\n");
}

int main(int argc, char** argv) {
  granpipe::apply_allocator_policy(argv, true);  // as granpipe run sets malloc
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  spdlog::set_level(spdlog::level::warn);
  const fs::path work = fs::temp_directory_path() / ("granpipe_bench_" + std::to_string(getpid()));
  fs::create_directories(work);
  runner_overhead(quick ? 200 : 2000, work);
  // Each size in its own process, so that its peak memory is its own.
  for (int side : {100, quick ? 300 : 1000}) {
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
      coordination_throughput(side, side > 300 ? 5 : 50);
      std::fflush(stdout);
      _exit(0);
    }
    int st = 0;
    waitpid(pid, &st, 0);
  }
  for (const auto& [side, dim] :
       std::vector<std::pair<int, int>>{{100, 2}, {quick ? 300 : 1000, 2}, {quick ? 20 : 47, 3}}) {
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
      detection_throughput(side, dim);
      std::fflush(stdout);
      _exit(0);
    }
    int st = 0;
    waitpid(pid, &st, 0);
  }
  for (int nodes : {1000, 10000, quick ? 20000 : 175000}) {
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
      pipeline_validation(nodes, work);
      std::fflush(stdout);
      _exit(0);
    }
    int st = 0;
    waitpid(pid, &st, 0);
  }
  for (int round = 0; round < 2; ++round) {  // the first huge pages may wait for compaction
    fresh_memory(false);
    fresh_memory(true);
  }
  fs::remove_all(work);
  return 0;
}
