// DEM step throughput (issue "The DEM producer"): particle-steps per second of the shear
// stage on dense 2D disk packings, side by side in the same run with LAMMPS (Debian's lmp,
// dimension 2, pair_style gran/hooke/history) on the same particles, contact law, time step
// and skin; the benchmark writes LAMMPS's data and input files itself. Also the scaling with
// N and peak memory.
// Usage: bench_dem [--sizes 1000,10816,100000] [--steps 2000] [--no-lammps]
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

#include "granpipe_sim/dem/system.hpp"

namespace fs = std::filesystem;
using namespace granpipe::sim::dem;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Packing {
  double L;
  std::vector<Vec<2>> x;
  std::vector<double> d;
};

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
  p.L = std::sqrt(area / 0.8);
  const double a = p.L / side;
  for (int k = 0; k < n; ++k)
    p.x.push_back({(k % side + 0.5 + j(rng)) * a, (k / side + 0.5 + j(rng)) * a});
  return p;
}

/// Lets the lattice's overlaps relax (local damping, fixed cell), so that the timed shear
/// starts from a packing at rest, as a shear stage does, not from an exploding lattice.
void relax(Packing& p, double dt) {
  Material m;
  m.kn = m.kt = 1e4;
  m.mu = 0.5;
  m.local_damping = 0.7;
  System<2> s(Mat<2>::Identity() * p.L, Vec<2>::Zero(), m, 0.1);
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
/// contacts at the end).
std::vector<double> granpipe_run(const Packing& p, int steps, double dt, double skin, int threads) {
  int fds[2];
  if (pipe(fds) != 0) return {-1, -1, -1};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    System<2> s(Mat<2>::Identity() * p.L, Vec<2>::Zero(), material(), skin);
    for (std::size_t k = 0; k < p.x.size(); ++k)
      s.add(static_cast<std::int64_t>(k + 1), p.x[k], 0.5 * p.d[k]);
    s.set_threads(threads);
    s.L(1, 1) = -1e-3;  // compression along y (biaxial shear at a fixed x)
    s.compute_forces();
    for (int k = 0; k < 100; ++k) s.step(dt);  // warm up: lists, caches
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) s.step(dt);
    const double secs = since(t0);
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const double out[3] = {secs, u.ru_maxrss / 1024.0, static_cast<double>(s.contacts())};
    (void)!write(fds[1], out, sizeof out);
    _exit(0);
  }
  close(fds[1]);
  double in[3] = {-1, -1, -1};
  (void)!read(fds[0], in, sizeof in);
  close(fds[0]);
  waitpid(pid, nullptr, 0);
  return {in[0], in[1], in[2]};
}

/// LAMMPS on the same particles: its own "Loop time" for `steps` steps.
double lammps_run(const Packing& p, int steps, double dt, double skin, const fs::path& dir) {
  fs::create_directories(dir);
  {
    std::ofstream d(dir / "packing.data");
    d.precision(17);
    d << "granpipe bench_dem packing\n\n"
      << p.x.size() << " atoms\n1 atom types\n\n0 " << p.L << " xlo xhi\n0 " << p.L
      << " ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n";
    for (std::size_t k = 0; k < p.x.size(); ++k)
      d << k + 1 << " 1 " << p.d[k] << " 1.0 " << p.x[k][0] << " " << p.x[k][1] << " 0\n";
  }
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
  const std::string cmd =
      "cd " + dir.string() + " && lmp -in in.bench -log log.bench -screen none > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return -1;
  std::ifstream log(dir / "log.bench");
  std::string text((std::istreambuf_iterator<char>(log)), {});
  // The last "Loop time of X on 1 procs for N steps".
  std::regex re("Loop time of ([0-9.eE+-]+) on 1 procs for ([0-9]+) steps");
  double secs = -1;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    if (std::stoi((*it)[2]) == steps) secs = std::stod((*it)[1]);
  return secs;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {1000, 10816, 100000};
  int steps = 2000;
  bool lammps = true;
  std::vector<int> thread_counts = {1, 2};
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--sizes" && k + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++k]);
      for (std::string t; std::getline(ss, t, ',');) sizes.push_back(std::stoi(t));
    } else if (a == "--steps" && k + 1 < argc) {
      steps = std::stoi(argv[++k]);
    } else if (a == "--threads" && k + 1 < argc) {
      thread_counts.clear();
      std::stringstream ss(argv[++k]);
      for (std::string t; std::getline(ss, t, ',');) thread_counts.push_back(std::stoi(t));
    } else if (a == "--no-lammps") {
      lammps = false;
    }
  }
  const fs::path dir =
      fs::temp_directory_path() / ("granpipe_bench_dem_" + std::to_string(getpid()));
  std::printf(
      "DEM shear steps, 2D, kn = kt = 1e4, mu = 0.5, dt = 0.2 of critical, skin 0.1; LAMMPS on "
      "1 process (Debian's lmp is built without the OPENMP package)\n");
  std::printf("%8s %10s %8s %14s %10s %10s %14s %8s\n", "N", "contacts", "threads",
              "granpipe p-s/s", "us/step", "peak MiB", "LAMMPS p-s/s", "ratio");
  for (int n : sizes) {
    Packing p = packing(n, 1);
    System<2> probe(Mat<2>::Identity() * p.L, Vec<2>::Zero(), material(), 0.1);
    for (std::size_t k = 0; k < p.x.size(); ++k)
      probe.add(static_cast<std::int64_t>(k + 1), p.x[k], 0.5 * p.d[k]);
    const double dt = 0.2 * probe.critical_time_step();
    relax(p, dt);
    double lps = -1;
    if (lammps) {
      const double secs = lammps_run(p, steps, dt, 0.1, dir / std::to_string(n));
      if (secs > 0) lps = static_cast<double>(n) * steps / secs;
    }
    for (int threads : thread_counts) {
      const auto g = granpipe_run(p, steps, dt, 0.1, threads);
      const double ps = static_cast<double>(n) * steps / g[0];
      std::printf("%8d %10.0f %8d %14.3g %10.1f %10.0f %14.3g %8s\n", n, g[2], threads, ps,
                  1e6 * g[0] / steps, g[1], lps,
                  lps > 0 ? (std::to_string(ps / lps).substr(0, 5) + "x").c_str() : "-");
      std::fflush(stdout);
    }
  }
  fs::remove_all(dir);
  return 0;
}
