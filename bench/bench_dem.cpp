// DEM step throughput: particle-steps per second of a shear stage, side by side in the same run
// with the peer codes on the same particles (written as a LAMMPS data file), contact law, time
// step and skin, with the neighbour-list builds of both; peak memory and the scaling with N.
// - 2D disk packings beside LAMMPS (Debian's lmp, dimension 2, pair_style gran/hooke/history)
//   on 1 and 2 MPI processes; linear springs.
// - 3D sphere packings beside LIGGGHTS (Debian's liggghts 3.8, pair_style gran model hertz
//   tangential history) on 1 and 2 MPI processes; Hertz-Mindlin (material.model: hertz).
// - Each peer run twice: as it steps by default (its virial only on thermo steps), and "+vir",
//   with its virial every step, which granpipe's step always sums (the contact stress its
//   servo reads): the ratios against both.
// Usage: bench_dem [--packing FILE.h5[:FRAME]] [--sizes 1000,10816,100000] [--spheres 10000]
//                  [--steps 2000] [--threads 1,2] [--procs 1,2] [--no-peers] [--insertion-order]
//                  [--pair-at-a-time] [--rounds R] [--pin C]
// --packing: a dense 2D packing to shear (the paper's: frame 0 of `granpipe simulate
// examples/paper/biaxial.yaml`, the state at the end of its compaction); without it, relaxed
// jittered lattices of --sizes (sparser: about 1.7 contacts per particle).
// --spheres: 3D packings of these sizes (relaxed jittered cubic lattices at solid fraction
// 0.66, jammed: about 6 contacts per sphere); --spheres 0 for none.
// --no-peers: granpipe alone (--no-lammps is the same).
// --insertion-order: granpipe keeps the particles in the order they were added, instead of
// re-sorting them in space at list builds as `granpipe simulate` does (the order's effect).
// --pair-at-a-time: after each granpipe run, the same with the contact law a pair at a time
// (System::set_contact_lanes(false), the reference the vectorised blocks give the bits of),
// and the ratio of the two: the blocks' effect, measured side by side.
// --rounds R: every run of a packing R times in turn, each round's ratios printed, then each
// ratio's median [smallest, largest] over the rounds (this machine's speed drifts between
// states over minutes: one round's ratio is one sample of them).
// --pin C: the one-thread and one-process runs of both codes on CPU C (default 0; -1: where
// the kernel puts them). This VM's two CPUs need not run at one speed (one has been measured
// 35% slower than the other): unpinned, one code's single-core run may land on the fast one
// and the other's on the slow one. Each packing first times one thread on every CPU, and
// prints the most a static split over the threads can give (threads x the pinned CPU's
// speed over the slowest's): granpipe's split, as LAMMPS's, is fixed for the results to be
// the same bits, so two threads wait on the slower CPU.
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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

template <int D>
struct Packing {
  Mat<D> h;
  Vec<D> origin = Vec<D>::Zero();
  std::vector<Vec<D>> x;
  std::vector<double> d;
  std::string what;  ///< for the table
};

/// A packing from a file: frame FRAME (default 0) of an H5MD or dump, as granpipe's own
/// simulate would start from it (initial: {from: ...}).
Packing<2> packing_from(const std::string& spec) {
  const auto colon = spec.rfind(':');
  const bool has_frame = colon != std::string::npos && colon + 1 < spec.size() &&
                         spec.find_first_not_of("0123456789", colon + 1) == std::string::npos;
  const std::string path = has_frame ? spec.substr(0, colon) : spec;
  const std::int64_t k = has_frame ? std::stoll(spec.substr(colon + 1)) : 0;
  auto src = granpipe::io::open_source("auto", path);
  const granpipe::Frame f = src->read(k, granpipe::io::ColumnRequest{});
  if (f.info.dim != 2) throw std::runtime_error(path + ": --packing takes a 2D packing");
  Packing<2> p;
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

/// A dense disordered packing on a jittered square (cubic) lattice, relaxed before timing
/// (relax()). 2D: disks of diameters 0.56-1.7 at solid fraction 0.8; 3D: spheres of 0.75-1.25
/// at 0.66, above random close packing, so that the relaxed packing stays jammed. Diameters
/// are rescaled to a mean of 1.
template <int D>
Packing<D> lattice(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ud(D == 2 ? 0.56 : 0.75, D == 2 ? 1.7 : 1.25),
      j(-0.05, 0.05);
  Packing<D> p;
  const int side = static_cast<int>(std::ceil(std::pow(n, 1.0 / D) - 1e-9));
  for (int k = 0; k < n; ++k) p.d.push_back(ud(rng));
  double mean = 0, volume = 0;
  for (double v : p.d) mean += v / n;
  for (double& v : p.d) {
    v /= mean;
    volume += D == 2 ? kPi * v * v / 4 : kPi * v * v * v / 6;
  }
  const double L = std::pow(volume / (D == 2 ? 0.8 : 0.66), 1.0 / D);
  p.h = Mat<D>::Identity() * L;
  const double a = L / side;
  for (int k = 0; k < n; ++k) {
    Vec<D> x;
    int rest = k;
    for (int q = 0; q < D; ++q, rest /= side) x[q] = (rest % side + 0.5 + j(rng)) * a;
    p.x.push_back(x);
  }
  p.what = D == 2 ? "relaxed lattice of disks" : "relaxed lattice of spheres";
  return p;
}

/// The contact law of each dimension's comparison: LAMMPS's gran/hooke/history in 2D, and
/// LIGGGHTS's Hertz-Mindlin in 3D (restitution 0.5, tangential dashpot on as in LIGGGHTS).
template <int D>
Material material() {
  Material m;
  m.mu = 0.5;
  m.density = 1.0;
  if constexpr (D == 2) {
    m.kn = 1e4;
    m.kt = 1e4;
    m.gn = 0.1;
  } else {
    m.model = ContactModel::kHertz;
    m.youngs_modulus = 1e5;
    m.poisson_ratio = 0.3;
    m.restitution = 0.5;
  }
  return m;
}

template <int D>
System<D> system_of(const Packing<D>& p, const Material& m, double skin) {
  System<D> s(p.h, p.origin, m, skin);
  for (std::size_t k = 0; k < p.x.size(); ++k)
    s.add(static_cast<std::int64_t>(k + 1), p.x[k], 0.5 * p.d[k]);
  return s;
}

/// Lets the lattice's overlaps relax (local damping, fixed cell), so that the timed shear
/// starts from a packing at rest, as a shear stage does, not from an exploding lattice.
template <int D>
void relax(Packing<D>& p, double dt) {
  Material m = material<D>();
  m.local_damping = 0.7;
  System<D> s = system_of(p, m, 0.1);
  s.set_spatial_order(true);
  s.compute_forces();
  for (int k = 0; k < 3000; ++k) s.step(dt);
  // Back in the order of insertion: the timed runs decide their own order.
  std::vector<Vec<D>> x(p.x.size());
  for (std::size_t k = 0; k < s.x.size(); ++k) x[static_cast<std::size_t>(s.id[k] - 1)] = s.x[k];
  p.x = std::move(x);
}

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// Keeps the calling thread (and the threads it starts) on CPU `cpu` (none if cpu < 0).
void pin_to(int cpu) {
  if (cpu < 0) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0)
    std::fprintf(stderr, "bench_dem: could not pin to CPU %d; left unpinned\n", cpu);
}

/// granpipe's DEM in a child process (on CPU `cpu` if >= 0): (seconds for `steps` shear steps,
/// peak RSS MiB, contacts at the end, neighbour builds during the timed steps, pairs listed at
/// the end).
template <int D>
std::vector<double> granpipe_run(const Packing<D>& p, int steps, double dt, double skin,
                                 int threads, bool spatial_order, bool lanes = true, int cpu = -1) {
  int fds[2];
  if (pipe(fds) != 0) return {-1, -1, -1, -1, -1};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    pin_to(cpu);
    System<D> s = system_of(p, material<D>(), skin);
    s.set_threads(threads);
    s.set_spatial_order(spatial_order);
    s.set_contact_lanes(lanes);
    s.L(D - 1, D - 1) = -1e-3;  // compression along the last axis, as the peers' fix deform
    s.compute_forces();
    for (int k = 0; k < 100; ++k) s.step(dt);  // warm up: lists, caches
    const auto builds = s.counters().builds;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) s.step(dt);
    const double secs = since(t0);
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const double out[5] = {secs, u.ru_maxrss / 1024.0, static_cast<double>(s.contacts()),
                           static_cast<double>(s.counters().builds - builds),
                           static_cast<double>(s.pairs().size())};
    (void)!write(fds[1], out, sizeof out);
    _exit(0);
  }
  close(fds[1]);
  double in[5] = {-1, -1, -1, -1, -1};
  (void)!read(fds[0], in, sizeof in);
  close(fds[0]);
  waitpid(pid, nullptr, 0);
  return {in[0], in[1], in[2], in[3], in[4]};
}

/// The packing as a LAMMPS data file (granpipe's writer: what `read_data` takes, LAMMPS's
/// atom_style sphere and LIGGGHTS's granular alike).
template <int D>
void write_data(const Packing<D>& p, const fs::path& file) {
  granpipe::Frame f;
  f.info.dim = D;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h.topLeftCorner<D, D>() = p.h;
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  o.head<D>() = p.origin;
  f.info.cell = granpipe::Cell(D, h, o, {true, true, D == 3});
  f.particles = granpipe::Table(granpipe::RowKind::kParticle, p.x.size(), D);
  auto id = f.particles.add_values<std::int64_t>("id");
  auto r = f.particles.add_values<double>("radius");
  auto x = f.particles.add_values<double>("position", granpipe::Shape::kVector);
  for (std::size_t k = 0; k < p.x.size(); ++k) {
    id[k] = static_cast<std::int64_t>(k + 1);
    r[k] = 0.5 * p.d[k];
    for (int a = 0; a < D; ++a) x[D * k + static_cast<std::size_t>(a)] = p.x[k][a];
  }
  granpipe::io::write_lammps_data(file, f, material<D>().density);
}

/// The peer's input for the same shear: LAMMPS's in 2D, LIGGGHTS's in 3D.
template <int D>
std::string peer_input(int steps, double dt, double skin, bool virial) {
  const Material m = material<D>();
  std::ostringstream in;
  if constexpr (D == 2) {
    // gran/hooke/history: Fn = kn delta - meff gamma_n vn; granpipe's damping ratio zeta gives
    // gamma_n = 2 zeta sqrt(kn / meff), which LAMMPS cannot take per pair: gamma_n is set for
    // the mean pair (meff of two unit disks), gamma_t = 0 as granpipe's gt = 0.
    const double meff = kPi / 4 / 2;
    const double gamma_n = 2 * m.gn * std::sqrt(m.kn / meff);
    in << "units lj\ndimension 2\natom_style sphere\nboundary p p p\ncomm_modify vel yes\n"
       << "read_data packing.data\nset group all density/disc " << m.density << "\n"
       << "pair_style gran/hooke/history " << m.kn << " " << m.kt << " " << gamma_n << " 0.0 "
       << m.mu << " 1\npair_coeff * *\n"
       << "neighbor " << skin << " bin\nneigh_modify delay 0 every 1 check yes\n"
       << "fix 1 all nve/sphere disc\nfix 2 all enforce2d\n"
       << "fix 3 all deform 1 y erate -1e-3 remap x\n";
  } else {
    // LIGGGHTS's Hertz-Mindlin with the same constants; limitForce: a normal force that never
    // pulls, as granpipe's. (soft_particles: LIGGGHTS refuses E < 5e6 in SI units otherwise;
    // the numbers are granpipe's dimensionless ones.)
    in << "atom_style granular\natom_modify map array\nboundary p p p\nnewton off\n"
       << "communicate single vel yes\nunits si\nsoft_particles yes\nread_data packing.data\n"
       << "neighbor " << skin << " bin\nneigh_modify delay 0 every 1 check yes\n"
       << "fix m1 all property/global youngsModulus peratomtype " << m.youngs_modulus << "\n"
       << "fix m2 all property/global poissonsRatio peratomtype " << m.poisson_ratio << "\n"
       << "fix m3 all property/global coefficientRestitution peratomtypepair 1 " << m.restitution
       << "\n"
       << "fix m4 all property/global coefficientFriction peratomtypepair 1 " << m.mu << "\n"
       << "pair_style gran model hertz tangential history limitForce on\npair_coeff * *\n"
       << "fix 1 all nve/sphere\nfix 3 all deform 1 z erate -1e-3 remap x\n";
  }
  // granpipe's step always sums the contact stress (its servo and its thermo read it every
  // step); the peers sum their virial only on the steps a compute asks for it. With `virial`
  // a compute of the pressure's virial is invoked every step (fix ave/time 1 1 1), as a
  // stress-controlled stage would need: the same work on both sides. (thermo_temp: LIGGGHTS's
  // compute pressure wants a temperature even with `virial`, which leaves it unused.)
  if (virial) in << "compute p all pressure thermo_temp virial\nfix av all ave/time 1 1 1 c_p\n";
  in << "timestep " << dt << "\nthermo 100000\nrun 100\nrun " << steps << "\n";
  return in.str();
}

struct PeerRun {
  double seconds = -1;
  long builds = -1;
};

/// The peer (LAMMPS in 2D, LIGGGHTS in 3D) on the same particles, on `procs` MPI processes:
/// its own "Loop time" for `steps` steps and its "Neighbor list builds" of that run.
template <int D>
PeerRun peer_run(const Packing<D>& p, int steps, double dt, double skin, int procs, bool virial,
                 int cpu, const fs::path& dir) {
  fs::create_directories(dir);
  write_data(p, dir / "packing.data");
  std::ofstream(dir / "in.bench") << peer_input<D>(steps, dt, skin, virial);
  const std::string exe = D == 2 ? "lmp" : "liggghts";
  const std::string launch = procs > 1 ? "mpirun --allow-run-as-root --oversubscribe -np " +
                                             std::to_string(procs) + " " + exe
                             : cpu >= 0 ? "taskset -c " + std::to_string(cpu) + " " + exe
                                        : exe;
  const std::string cmd = "cd " + dir.string() + " && " + launch +
                          " -in in.bench -log log.bench -screen none > /dev/null 2>&1";
  PeerRun out;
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

struct Options {
  int steps = 2000;
  bool peers = true, spatial_order = true, reference = false;
  int rounds = 1;
  int pin = 0;  ///< the CPU of the single-core runs (-1: unpinned)
  std::vector<int> threads = {1, 2}, procs = {1, 2};
  fs::path dir;
};

/// The ratios of one round: granpipe over the peer per core at each count of threads and
/// processes alike, and each code's speed-up from 2 over 1 (throughput: per core times cores).
struct Ratios {
  std::vector<std::pair<std::string, double>> named;
  void add(const std::string& what, double v) {
    if (v > 0) named.push_back({what, v});
  }
};

/// Throughput per core at each core count (threads or processes), of one code.
using PerCore = std::vector<std::pair<int, double>>;

template <int D>
Ratios ratios_of(int n, const char* peer, const PerCore& ours, const PerCore& theirs,
                 const PerCore& theirs_virial) {
  Ratios r;
  const std::string scene = std::to_string(D) + "D N " + std::to_string(n) + ": ";
  auto per_core = [&](const PerCore& peer_side, const std::string& how) {
    for (const auto& [t, ps] : ours)
      for (const auto& [np, lps] : peer_side)
        if (np == t)
          r.add(scene + "granpipe " + std::to_string(t) + " thread(s) / " + peer + " " +
                    std::to_string(np) + " process(es)" + how + ", per core",
                ps / lps);
  };
  per_core(theirs, "");
  per_core(theirs_virial, " with its virial every step");
  auto speedup = [](const PerCore& v) {
    double one = -1, two = -1;
    for (const auto& [cores, per_core] : v) {
      if (cores == 1) one = per_core;
      if (cores == 2) two = 2 * per_core;
    }
    return one > 0 && two > 0 ? two / one : -1.0;
  };
  r.add(scene + "granpipe 2 threads over 1", speedup(ours));
  r.add(scene + peer + " 2 processes over 1", speedup(theirs));
  r.add(scene + peer + " with its virial every step, 2 processes over 1", speedup(theirs_virial));
  return r;
}

/// One round of a packing's table rows: granpipe on each thread count, the peer on each
/// process count, and their ratios (printed, and returned).
template <int D>
Ratios one_round(const Packing<D>& p, double dt, const Options& o) {
  const int n = static_cast<int>(p.x.size());
  const char* peer = D == 2 ? "LAMMPS" : "LIGGGHTS";
  double contacts = -1, listed = -1;
  PerCore ours;
  for (int threads : o.threads) {
    const int cpu = threads == 1 ? o.pin : -1;
    const auto g = granpipe_run(p, o.steps, dt, 0.1, threads, o.spatial_order, true, cpu);
    contacts = g[2];
    listed = g[4];
    const double ps = static_cast<double>(n) * o.steps / g[0] / threads;
    ours.push_back({threads, ps});
    std::printf("%8d %9.0f %8.2f %-15s %14.3g %9.1f %8.0f %10.0f\n", n, g[2], 2 * g[2] / n,
                ("granpipe " + std::to_string(threads)).c_str(), ps, 1e6 * g[0] / o.steps, g[3],
                g[1]);
    std::fflush(stdout);
    if (o.reference) {
      const auto r = granpipe_run(p, o.steps, dt, 0.1, threads, o.spatial_order, false, cpu);
      std::printf("%8d %9.0f %8.2f %-15s %14.3g %9.1f %8.0f %10.0f\n", n, r[2], 2 * r[2] / n,
                  ("granpipe " + std::to_string(threads) + " ref").c_str(),
                  static_cast<double>(n) * o.steps / r[0] / threads, 1e6 * r[0] / o.steps, r[3],
                  r[1]);
      std::printf("# %dD N %d, %d thread(s): the law in blocks over a pair at a time: %.2fx\n", D,
                  n, threads, r[0] / g[0]);
      std::fflush(stdout);
    }
  }
  std::printf("# granpipe's list: %.0f pairs, %.2f per contact\n", listed, listed / contacts);
  // Each process count plain, then with the virial every step, side by side.
  PerCore theirs, theirs_virial;
  for (int np : o.peers ? o.procs : std::vector<int>{})
    for (const bool virial : {false, true}) {
      const std::string code =
          std::string(peer) + " " + std::to_string(np) + (virial ? " +vir" : "");
      const PeerRun l = peer_run(p, o.steps, dt, 0.1, np, virial, np == 1 ? o.pin : -1,
                                 o.dir / (std::to_string(D) + "d_" + std::to_string(n)));
      if (l.seconds <= 0) {
        std::printf("%8d %9s %8s %-15s %14s (%s failed)\n", n, "", "", code.c_str(), "-", peer);
        continue;
      }
      const double ps = static_cast<double>(n) * o.steps / l.seconds / np;
      (virial ? theirs_virial : theirs).push_back({np, ps});
      std::printf("%8d %9.0f %8.2f %-15s %14.3g %9.1f %8ld %10s\n", n, contacts, 2 * contacts / n,
                  code.c_str(), ps, 1e6 * l.seconds / o.steps, l.builds, "-");
      std::fflush(stdout);
    }
  Ratios r = ratios_of<D>(n, peer, ours, theirs, theirs_virial);
  for (const auto& [what, v] : r.named) std::printf("# %s: %.2fx\n", what.c_str(), v);
  return r;
}

/// One thread's step on each CPU in turn, and what that allows a static split over the
/// threads: T threads take at least (work / T) at the slowest CPU's speed.
template <int D>
void cpu_speeds(const Packing<D>& p, double dt, const Options& o) {
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  const int most = *std::max_element(o.threads.begin(), o.threads.end());
  if (cpus < 2 || most < 2) return;
  const int steps = std::min(o.steps, 1000);
  std::vector<double> us;
  for (int c = 0; c < cpus; ++c) {
    us.push_back(1e6 * granpipe_run(p, steps, dt, 0.1, 1, o.spatial_order, true, c)[0] / steps);
    std::printf("# one thread on CPU %d: %.1f us a step\n", c, us.back());
  }
  const double slowest = *std::max_element(us.begin(), us.end());
  const double pinned = o.pin >= 0 && o.pin < cpus ? us[static_cast<std::size_t>(o.pin)]
                                                   : *std::min_element(us.begin(), us.end());
  std::printf(
      "# so %d threads can give at most %.2fx over one (a static split waits on the "
      "slowest CPU)\n",
      most, std::min<double>(most, cpus) * pinned / slowest);
  std::fflush(stdout);
}

/// A packing's rounds (--rounds R: this machine's speed drifts over minutes, so each round's
/// ratios come from runs side by side), then each ratio's median and range over them.
template <int D>
void compare(Packing<D> p, bool relaxed, const Options& o) {
  const double dt = 0.2 * system_of(p, material<D>(), 0.1).critical_time_step();
  if (relaxed) relax(p, dt);
  std::printf("# %s, %dD, %s\n", p.what.c_str(), D,
              D == 2 ? "kn = kt = 1e4, mu = 0.5, normal damping 0.1, dt = 0.2 of critical"
                     : "Hertz E = 1e5, nu = 0.3, e = 0.5, mu = 0.5, dt = 0.2 of Rayleigh");
  cpu_speeds(p, dt, o);
  std::vector<Ratios> rounds;
  for (int round = 1; round <= o.rounds; ++round) {
    if (o.rounds > 1) std::printf("# round %d of %d\n", round, o.rounds);
    rounds.push_back(one_round(p, dt, o));
  }
  if (o.rounds < 2) return;
  // Each ratio over the rounds (a round that lacks it, a failed peer run, is left out).
  for (const auto& named : rounds.front().named) {
    const std::string& what = named.first;
    std::vector<double> v;
    for (const Ratios& r : rounds)
      for (const auto& [w, x] : r.named)
        if (w == what) v.push_back(x);
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size();
    const double median = m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
    std::printf("# %s, %zu rounds: median %.2fx [%.2f, %.2f]\n", what.c_str(), m, median, v.front(),
                v.back());
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {1000, 10816, 100000}, spheres = {10000};
  Options o;
  std::string packing_file;
  auto list = [](const char* text) {
    std::vector<int> v;
    std::stringstream ss(text);
    for (std::string t; std::getline(ss, t, ',');)
      if (const int n = std::stoi(t); n > 0) v.push_back(n);
    return v;
  };
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--sizes" && k + 1 < argc) {
      sizes = list(argv[++k]);
    } else if (a == "--spheres" && k + 1 < argc) {
      spheres = list(argv[++k]);
    } else if (a == "--steps" && k + 1 < argc) {
      o.steps = std::stoi(argv[++k]);
    } else if (a == "--threads" && k + 1 < argc) {
      o.threads = list(argv[++k]);
    } else if (a == "--procs" && k + 1 < argc) {
      o.procs = list(argv[++k]);
    } else if (a == "--packing" && k + 1 < argc) {
      packing_file = argv[++k];
    } else if (a == "--pin" && k + 1 < argc) {
      o.pin = std::stoi(argv[++k]);
    } else if (a == "--rounds" && k + 1 < argc) {
      o.rounds = std::max(1, std::stoi(argv[++k]));
    } else if (a == "--pair-at-a-time") {
      o.reference = true;
    } else if (a == "--insertion-order") {
      o.spatial_order = false;
    } else if (a == "--no-peers" || a == "--no-lammps") {
      o.peers = false;
    } else {
      std::fprintf(stderr, "bench_dem: unknown argument '%s' (see the file's header)\n", a.c_str());
      return 2;
    }
  }
  if (const long cpus = sysconf(_SC_NPROCESSORS_ONLN); o.pin >= cpus || o.pin < -1) {
    std::fprintf(stderr, "bench_dem: --pin %d: expected -1 or a CPU in 0..%ld\n", o.pin, cpus - 1);
    return 2;
  }
  o.dir = fs::temp_directory_path() / ("granpipe_bench_dem_" + std::to_string(getpid()));
  std::printf(
      "DEM shear steps, skin 0.1 (mean diameters 1); particle-steps/s per core (granpipe: per "
      "thread; LAMMPS and LIGGGHTS: per MPI process)\n");
  std::printf("%8s %9s %8s %-15s %14s %9s %8s %10s\n", "N", "contacts", "n_mean", "code",
              "p-s/s/core", "us/step", "builds", "peak MiB");
  if (!packing_file.empty())
    compare(packing_from(packing_file), false, o);
  else
    for (int n : sizes) compare(lattice<2>(n, 1), true, o);
  for (int n : spheres) compare(lattice<3>(n, 1), true, o);
  fs::remove_all(o.dir);
  return 0;
}
