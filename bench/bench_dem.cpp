// DEM step throughput: particle-steps per second of the shear stage on 2D disk packings, side
// by side in the same run with LAMMPS (Debian's lmp, dimension 2, pair_style
// gran/hooke/history) on 1 and 2 MPI processes, on the same particles (written as a LAMMPS
// data file), contact law, time step and skin; with the neighbour-list builds of both. Also
// the scaling with N and peak memory.
// Usage: bench_dem [--packing FILE.h5[:FRAME]] [--sizes 1000,10816,100000] [--steps 2000]
//                  [--threads 1,2] [--procs 1,2] [--no-lammps] [--insertion-order]
// --packing: a dense packing to shear (the paper's: frame 0 of `granpipe simulate
// examples/paper/biaxial.yaml`, the state at the end of its compaction); without it, relaxed
// jittered lattices of --sizes (sparser: about 1.7 contacts per particle).
// --insertion-order: granpipe keeps the particles in the order they were added, instead of
// re-sorting them in space at list builds as `granpipe simulate` does (the order's effect).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "granpipe_io/lammps_data.hpp"
#include "granpipe_io/open_source.hpp"
#include "granpipe_sim/dem/system.hpp"

namespace fs = std::filesystem;
using namespace granpipe::sim::dem;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Packing {
  Mat<2> h;
  Vec<2> origin = Vec<2>::Zero();
  std::vector<Vec<2>> x;
  std::vector<double> d;
  std::string what;  ///< for the table
};

/// A packing from a file: frame FRAME (default 0) of an H5MD or dump, as granpipe's own
/// simulate would start from it (initial: {from: ...}).
Packing packing_from(const std::string& spec) {
  const auto colon = spec.rfind(':');
  const bool has_frame = colon != std::string::npos && colon + 1 < spec.size() &&
                         spec.find_first_not_of("0123456789", colon + 1) == std::string::npos;
  const std::string path = has_frame ? spec.substr(0, colon) : spec;
  const std::int64_t k = has_frame ? std::stoll(spec.substr(colon + 1)) : 0;
  auto src = granpipe::io::open_source("auto", path);
  const granpipe::Frame f = src->read(k, granpipe::io::ColumnRequest{});
  if (f.info.dim != 2) throw std::runtime_error(path + ": bench_dem shears 2D packings");
  Packing p;
  p.h = f.info.cell.h().topLeftCorner<2, 2>();
  p.origin = f.info.cell.origin().head<2>();
  const auto x = f.particles.column("position").values<double>();
  const auto r = f.particles.column("radius").values<double>();
  for (std::size_t q = 0; q < f.particles.rows(); ++q) {
    p.x.push_back({x[2 * q], x[2 * q + 1]});
    p.d.push_back(2 * r[q]);
  }
  p.what = path + " frame " + std::to_string(k);
  return p;
}

/// A dense disordered packing: polydisperse disks (0.56-1.7, mean 1) on a jittered square
/// lattice whose spacing gives solid fraction ~0.8 (relaxed before timing: relax()).
Packing packing(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ud(0.56, 1.7), j(-0.05, 0.05);
  Packing p;
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  double area = 0;
  for (int k = 0; k < n; ++k) {
    p.d.push_back(ud(rng));
  }
  double mean = 0;
  for (double v : p.d) mean += v / n;
  for (double& v : p.d) {
    v /= mean;
    area += kPi * v * v / 4;
  }
  const double L = std::sqrt(area / 0.8);
  p.h = Mat<2>::Identity() * L;
  const double a = L / side;
  for (int k = 0; k < n; ++k)
    p.x.push_back({(k % side + 0.5 + j(rng)) * a, (k / side + 0.5 + j(rng)) * a});
  p.what = "relaxed lattice";
  return p;
}

/// Lets the lattice's overlaps relax (local damping, fixed cell), so that the timed shear
/// starts from a packing at rest, as a shear stage does, not from an exploding lattice.
void relax(Packing& p, double dt) {
  Material m;
  m.kn = m.kt = 1e4;
  m.mu = 0.5;
  m.local_damping = 0.7;
  System<2> s(p.h, p.origin, m, 0.1);
  for (std::size_t k = 0; k < p.x.size(); ++k)
    s.add(static_cast<std::int64_t>(k + 1), p.x[k], 0.5 * p.d[k]);
  s.compute_forces();
  for (int k = 0; k < 3000; ++k) s.step(dt);
  p.x = s.x;
}

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

Material material() {
  Material m;
  m.kn = 1e4;
  m.kt = 1e4;
  m.mu = 0.5;
  m.gn = 0.1;
  m.density = 1.0;
  return m;
}

/// granpipe's DEM in a child process: (seconds for `steps` shear steps, peak RSS MiB,
/// contacts at the end, neighbour builds during the timed steps).
std::vector<double> granpipe_run(const Packing& p, int steps, double dt, double skin, int threads,
                                 bool spatial_order) {
  int fds[2];
  if (pipe(fds) != 0) return {-1, -1, -1};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    System<2> s(p.h, p.origin, material(), skin);
    for (std::size_t k = 0; k < p.x.size(); ++k)
      s.add(static_cast<std::int64_t>(k + 1), p.x[k], 0.5 * p.d[k]);
    s.set_threads(threads);
    s.set_spatial_order(spatial_order);
    s.L(1, 1) = -1e-3;  // compression along y (biaxial shear at a fixed x)
    s.compute_forces();
    for (int k = 0; k < 100; ++k) s.step(dt);  // warm up: lists, caches
    const auto builds = s.counters().builds;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) s.step(dt);
    const double secs = since(t0);
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const double out[4] = {secs, u.ru_maxrss / 1024.0, static_cast<double>(s.contacts()),
                           static_cast<double>(s.counters().builds - builds)};
    (void)!write(fds[1], out, sizeof out);
    _exit(0);
  }
  close(fds[1]);
  double in[4] = {-1, -1, -1, -1};
  (void)!read(fds[0], in, sizeof in);
  close(fds[0]);
  waitpid(pid, nullptr, 0);
  return {in[0], in[1], in[2], in[3]};
}

/// The packing as a LAMMPS data file (granpipe's writer: what `read_data` takes).
void write_data(const Packing& p, const fs::path& file) {
  granpipe::Frame f;
  f.info.dim = 2;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h.topLeftCorner<2, 2>() = p.h;
  f.info.cell = granpipe::Cell(2, h, {p.origin[0], p.origin[1], 0}, {true, true, false});
  f.particles = granpipe::Table(granpipe::RowKind::kParticle, p.x.size(), 2);
  auto id = f.particles.add_values<std::int64_t>("id");
  auto r = f.particles.add_values<double>("radius");
  auto x = f.particles.add_values<double>("position", granpipe::Shape::kVector);
  for (std::size_t k = 0; k < p.x.size(); ++k) {
    id[k] = static_cast<std::int64_t>(k + 1);
    r[k] = 0.5 * p.d[k];
    x[2 * k] = p.x[k][0];
    x[2 * k + 1] = p.x[k][1];
  }
  granpipe::io::write_lammps_data(file, f, 1.0);
}

struct LammpsRun {
  double seconds = -1;
  long builds = -1;
};

/// LAMMPS on the same particles, on `procs` MPI processes: its own "Loop time" for `steps`
/// steps and its "Neighbor list builds" of that run.
LammpsRun lammps_run(const Packing& p, int steps, double dt, double skin, int procs,
                     const fs::path& dir) {
  fs::create_directories(dir);
  write_data(p, dir / "packing.data");
  const Material m = material();
  // gran/hooke/history: Fn = kn delta - meff gamma_n vn; granpipe's damping ratio zeta gives
  // gamma_n = 2 zeta sqrt(kn / meff), which LAMMPS cannot take per pair: gamma_n is set for
  // the mean pair (meff of two unit disks), gamma_t = 0 as granpipe's gt = 0.
  const double meff = kPi / 4 / 2;
  const double gamma_n = 2 * m.gn * std::sqrt(m.kn / meff);
  std::ofstream(dir / "in.bench")
      << "units lj\ndimension 2\natom_style sphere\nboundary p p p\ncomm_modify vel yes\n"
      << "read_data packing.data\nset group all density/disc 1.0\n"
      << "pair_style gran/hooke/history " << m.kn << " " << m.kt << " " << gamma_n << " 0.0 "
      << m.mu << " 1\npair_coeff * *\n"
      << "neighbor " << skin << " bin\nneigh_modify delay 0 every 1 check yes\n"
      << "fix 1 all nve/sphere disc\nfix 2 all enforce2d\n"
      << "fix 3 all deform 1 y erate -1e-3 remap x\n"
      << "timestep " << dt << "\nthermo 100000\nrun 100\nrun " << steps << "\n";
  const std::string launch =
      procs > 1 ? "mpirun --allow-run-as-root --oversubscribe -np " + std::to_string(procs) + " lmp"
                : "lmp";
  const std::string cmd = "cd " + dir.string() + " && " + launch +
                          " -in in.bench -log log.bench -screen none > /dev/null 2>&1";
  LammpsRun out;
  if (std::system(cmd.c_str()) != 0) return out;
  std::ifstream log(dir / "log.bench");
  std::string text((std::istreambuf_iterator<char>(log)), {});
  // The last "Loop time of X on P procs for N steps", and the builds after it.
  std::regex re("Loop time of ([0-9.eE+-]+) on [0-9]+ procs .*for ([0-9]+) steps");
  std::regex builds("Neighbor list builds = ([0-9]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    if (std::stoi((*it)[2]) == steps) {
      out.seconds = std::stod((*it)[1]);
      std::smatch b;
      const std::string rest = text.substr(static_cast<std::size_t>(it->position()));
      if (std::regex_search(rest, b, builds)) out.builds = std::stol(b[1]);
    }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {1000, 10816, 100000};
  int steps = 2000;
  bool lammps = true, spatial_order = true;
  std::string packing_file;
  std::vector<int> thread_counts = {1, 2}, procs = {1, 2};
  auto list = [](const char* text) {
    std::vector<int> v;
    std::stringstream ss(text);
    for (std::string t; std::getline(ss, t, ',');) v.push_back(std::stoi(t));
    return v;
  };
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--sizes" && k + 1 < argc) {
      sizes = list(argv[++k]);
    } else if (a == "--steps" && k + 1 < argc) {
      steps = std::stoi(argv[++k]);
    } else if (a == "--threads" && k + 1 < argc) {
      thread_counts = list(argv[++k]);
    } else if (a == "--procs" && k + 1 < argc) {
      procs = list(argv[++k]);
    } else if (a == "--packing" && k + 1 < argc) {
      packing_file = argv[++k];
    } else if (a == "--insertion-order") {
      spatial_order = false;
    } else if (a == "--no-lammps") {
      lammps = false;
    } else {
      std::fprintf(stderr, "bench_dem: unknown argument '%s' (see the file's header)\n", a.c_str());
      return 2;
    }
  }
  const fs::path dir =
      fs::temp_directory_path() / ("granpipe_bench_dem_" + std::to_string(getpid()));
  std::printf(
      "DEM shear steps, 2D, kn = kt = 1e4, mu = 0.5, normal damping 0.1, dt = 0.2 of critical, "
      "skin 0.1; particle-steps/s per core (granpipe: per thread; LAMMPS: per MPI process)\n");
  std::printf("%8s %9s %8s %-10s %14s %9s %8s %10s\n", "N", "contacts", "n_mean", "code",
              "p-s/s/core", "us/step", "builds", "peak MiB");
  std::vector<Packing> packings;
  if (!packing_file.empty())
    packings.push_back(packing_from(packing_file));
  else
    for (int n : sizes) packings.push_back(packing(n, 1));
  for (Packing& p : packings) {
    const int n = static_cast<int>(p.x.size());
    System<2> probe(p.h, p.origin, material(), 0.1);
    for (std::size_t k = 0; k < p.x.size(); ++k)
      probe.add(static_cast<std::int64_t>(k + 1), p.x[k], 0.5 * p.d[k]);
    const double dt = 0.2 * probe.critical_time_step();
    if (packing_file.empty()) relax(p, dt);
    std::printf("# %s\n", p.what.c_str());
    double contacts = -1;
    std::vector<std::pair<int, double>> ours;
    for (int threads : thread_counts) {
      const auto g = granpipe_run(p, steps, dt, 0.1, threads, spatial_order);
      contacts = g[2];
      const double ps = static_cast<double>(n) * steps / g[0] / threads;
      ours.push_back({threads, ps});
      std::printf("%8d %9.0f %8.2f %-10s %14.3g %9.1f %8.0f %10.0f\n", n, g[2], 2 * g[2] / n,
                  ("granpipe " + std::to_string(threads)).c_str(), ps, 1e6 * g[0] / steps, g[3],
                  g[1]);
      std::fflush(stdout);
    }
    std::vector<std::pair<int, double>> theirs;
    for (int np : lammps ? procs : std::vector<int>{}) {
      const LammpsRun l = lammps_run(p, steps, dt, 0.1, np, dir / std::to_string(n));
      if (l.seconds <= 0) {
        std::printf("%8d %9s %8s %-10s %14s (lmp failed)\n", n, "", "", "LAMMPS", "-");
        continue;
      }
      const double ps = static_cast<double>(n) * steps / l.seconds / np;
      theirs.push_back({np, ps});
      std::printf("%8d %9.0f %8.2f %-10s %14.3g %9.1f %8ld %10s\n", n, contacts, 2 * contacts / n,
                  ("LAMMPS " + std::to_string(np)).c_str(), ps, 1e6 * l.seconds / steps, l.builds,
                  "-");
      std::fflush(stdout);
    }
    // The ratios: granpipe over LAMMPS per core, at the same count of threads and processes;
    // and each code's speed-up from 2 over 1.
    for (const auto& [t, ps] : ours)
      for (const auto& [np, lps] : theirs)
        if (np == t)
          std::printf("# N %d: granpipe %d thread(s) / LAMMPS %d process(es), per core: %.2fx\n", n,
                      t, np, ps / lps);
    // Throughput of the whole run (per core times cores) at 2 over that at 1.
    auto speedup = [](const std::vector<std::pair<int, double>>& v) {
      double one = -1, two = -1;
      for (const auto& [cores, per_core] : v) {
        if (cores == 1) one = per_core;
        if (cores == 2) two = 2 * per_core;
      }
      return one > 0 && two > 0 ? two / one : -1.0;
    };
    if (speedup(ours) > 0)
      std::printf("# N %d: granpipe 2 threads over 1: %.2fx\n", n, speedup(ours));
    if (speedup(theirs) > 0)
      std::printf("# N %d: LAMMPS 2 processes over 1: %.2fx\n", n, speedup(theirs));
  }
  fs::remove_all(dir);
  return 0;
}
