// Dump ingest throughput (issue "Reanalyze LAMMPS and LIGGGHTS dumps"): a generated
// dump custom of 10^6-particle frames with 12 columns, read by granpipe (one core, warm cache),
// side by side in the same run with `wc -l` (the floor) and MDAnalysis's LAMMPSDUMP reader.
// Peak memory is measured for half and for all the frames (separate processes).
// Usage: bench_dump_ingest [--mb SIZE] [--particles N] [--shuffled] [--no-mdanalysis]
//                          [--repeat K] [--dump FILE]   (FILE instead of a generated dump; 3D)
//        bench_dump_ingest --contacts [--particles N]   (joining a contact dump instead)
// Each figure but MDAnalysis's is the best of K runs (3): this machine's noise is +-20%.
// --shuffled writes each frame's atoms in a random order (LAMMPS's default without
// dump_modify sort id), which costs granpipe a sort and a permutation per frame.
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "granpipe_io/lammps_source.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double run_seconds(const std::string& cmd) {
  const auto t0 = Clock::now();
  const int rc = std::system(cmd.c_str());
  const double s = since(t0);
  return rc == 0 ? s : -1.0;
}

struct Read {
  double open = -1, total = -1, rss_mib = -1;  ///< seconds to open (index), all; peak RSS
  std::int64_t particles = 0, contacts = 0;
};

/// Reads frames [0, frames) of the source `o` with every column, in a fresh process (so that
/// peak memory is this read's alone). `drop` (an index file) is removed first, inside the
/// time, when not empty.
Read timed_read(const granpipe::io::LammpsSourceOptions& o, std::int64_t frames,
                const std::string& drop) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    if (!drop.empty()) fs::remove(drop);
    const auto t0 = Clock::now();
    auto src = granpipe::io::open_lammps(o);
    const double opened = since(t0);
    std::int64_t n = 0, m = 0;
    for (std::int64_t k = 0; k < std::min(frames, src->info().frames); ++k) {
      const granpipe::Frame f = src->read(k, {});
      n += static_cast<std::int64_t>(f.particles.rows());
      if (f.contacts) m += static_cast<std::int64_t>(f.contacts->rows());
    }
    const double s = since(t0);
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const double out[5] = {opened, s, u.ru_maxrss / 1024.0, static_cast<double>(n),
                           static_cast<double>(m)};
    (void)!write(fds[1], out, sizeof out);
    _exit(0);
  }
  close(fds[1]);
  double in[5] = {-1, -1, -1, 0, 0};
  (void)!read(fds[0], in, sizeof in);
  close(fds[0]);
  waitpid(pid, nullptr, 0);
  return {in[0], in[1], in[2], static_cast<std::int64_t>(in[3]), static_cast<std::int64_t>(in[4])};
}

/// granpipe reads the 3D dump's frames [0, frames); cold: the frame index is built first,
/// inside the time.
Read granpipe_read(const fs::path& dump, std::int64_t frames, bool cold) {
  granpipe::io::LammpsSourceOptions o;
  o.atoms = {dump.string()};
  o.dimension = 3;
  o.detect_contacts = false;
  return timed_read(o, frames, cold ? dump.string() + ".gpidx" : "");
}

/// The fastest of `repeat` runs (the machine's noise only ever adds time).
template <class F>
auto best_of(int repeat, F&& f) {
  auto best = f();
  for (int k = 1; k < repeat; ++k) {
    auto r = f();
    if (r.total >= 0 && (best.total < 0 || r.total < best.total)) best = r;
  }
  return best;
}

}  // namespace

/// --contacts: one frame of side^2 disks on a jittered triangular lattice (radii 0.5,
/// spacing 0.98, periodic), its atom dump and a LAMMPS dump local of its 3 side^2 lattice
/// contacts with forces; read without contacts, with the contact dump joined, and with the
/// contacts detected from geometry instead.
void contact_join(const fs::path& dir, int side, int repeat) {
  const std::int64_t n = static_cast<std::int64_t>(side) * side;
  const double a = 0.98, w = a * side, hgt = a * side * std::sqrt(3.0) / 2;
  const fs::path atoms = dir / "join.atoms.dump", local = dir / "join.contacts.dump";
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::FILE* f = std::fopen(atoms.c_str(), "w");
  std::fprintf(f,
               "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%lld\nITEM: BOX BOUNDS pp pp pp\n0 "
               "%.17g\n0 %.17g\n-0.5 0.5\nITEM: ATOMS id type x y z radius\n",
               static_cast<long long>(n), w, hgt);
  for (std::int64_t k = 0; k < n; ++k) {
    const int row = static_cast<int>(k / side), col = static_cast<int>(k % side);
    std::fprintf(f, "%lld 1 %.10g %.10g 0 0.5\n", static_cast<long long>(k + 1),
                 a * (col + 0.5 * (row % 2)) + 0.005 * u(rng),
                 a * row * std::sqrt(3.0) / 2 + 0.005 * u(rng));
  }
  std::fclose(f);
  f = std::fopen(local.c_str(), "w");
  std::fprintf(f,
               "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n%lld\nITEM: BOX BOUNDS pp pp pp\n0 "
               "%.17g\n0 %.17g\n-0.5 0.5\nITEM: ENTRIES c_ppl[1] c_ppl[2] c_pl[1] c_pl[2]\n",
               static_cast<long long>(3 * n), w, hgt);
  for (std::int64_t k = 0; k < n; ++k) {
    const int row = static_cast<int>(k / side), col = static_cast<int>(k % side);
    // The right, upper and upper-diagonal neighbours (the diagonal's side alternates by row).
    const int up_col = row % 2 ? (col + 1) % side : col,
              up_left = row % 2 ? col : (col + side - 1) % side;
    const std::int64_t right = row * side + (col + 1) % side;
    const std::int64_t up = ((row + 1) % side) * side + up_col;
    const std::int64_t diag = ((row + 1) % side) * side + up_left;
    for (std::int64_t j : {right, up, diag})
      std::fprintf(f, "%lld %lld %.6g %.6g\n", static_cast<long long>(k + 1),
                   static_cast<long long>(j + 1), u(rng), u(rng));
  }
  std::fclose(f);
  granpipe::io::LammpsSourceOptions o;
  o.atoms = {atoms.string()};
  o.dimension = 2;
  o.detect_contacts = false;
  auto best = [&](const granpipe::io::LammpsSourceOptions& opt) {
    return best_of(repeat, [&] { return timed_read(opt, 1, ""); });
  };
  const Read plain = best(o);
  granpipe::io::LammpsSourceOptions joined = o;
  joined.contacts = {local.string()};
  joined.has_contact_columns = true;
  joined.contact_columns.id1 = "c_ppl[1]";
  joined.contact_columns.id2 = "c_ppl[2]";
  joined.contact_columns.force = {"c_pl[1]", "c_pl[2]"};
  const Read join = best(joined);
  granpipe::io::LammpsSourceOptions detected = o;
  detected.detect_contacts = true;
  const Read detect = best(detected);
  std::printf("contact join: %lld disks, %lld contact lines (%.0f + %.0f MiB); best of %d runs\n",
              static_cast<long long>(n), static_cast<long long>(3 * n),
              static_cast<double>(fs::file_size(atoms)) / 1048576.0,
              static_cast<double>(fs::file_size(local)) / 1048576.0, repeat);
  std::printf("atoms alone           : %.3f s\n", plain.total);
  std::printf(
      "atoms + contact dump  : %.3f s, %lld contacts joined: %.3f s more = %.3g contacts/s\n",
      join.total, static_cast<long long>(join.contacts), join.total - plain.total,
      join.contacts / (join.total - plain.total));
  std::printf("atoms + detection     : %.3f s, %lld contacts detected from geometry\n",
              detect.total, static_cast<long long>(detect.contacts));
}

int main(int argc, char** argv) {
  double mb = 1024;
  long n = 1000000;
  bool mdanalysis = true, shuffled = false, contacts = false, deforming = false;
  int repeat = 3;
  std::string given;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--mb" && k + 1 < argc)
      mb = std::stod(argv[++k]);
    else if (a == "--particles" && k + 1 < argc)
      n = std::stol(argv[++k]);
    else if (a == "--no-mdanalysis")
      mdanalysis = false;
    else if (a == "--repeat" && k + 1 < argc)
      repeat = std::max(1, std::stoi(argv[++k]));
    else if (a == "--contacts")
      contacts = true;
    else if (a == "--shuffled")
      shuffled = true;
    else if (a == "--deforming")  // the box shrinks 0.1% a frame, atoms with it
      deforming = true;
    else if (a == "--dump" && k + 1 < argc)
      given = argv[++k];
  }
  spdlog::set_level(spdlog::level::warn);
  const fs::path dir = fs::temp_directory_path() / ("granpipe_ingest_" + std::to_string(getpid()));
  fs::create_directories(dir);
  if (contacts) {
    contact_join(dir, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n)))), repeat);
    fs::remove_all(dir);
    return 0;
  }
  const fs::path dump = given.empty() ? dir / "big.dump" : fs::path(given);
  if (given.empty()) {
    std::FILE* f = std::fopen(dump.c_str(), "w");
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    std::int64_t frames = 0;
    for (; static_cast<double>(fs::exists(dump) ? std::ftell(f) : 0) < mb * 1048576.0; ++frames) {
      const double l = deforming ? 100.0 * (1.0 - 0.001 * static_cast<double>(frames)) : 100.0;
      std::fprintf(f,
                   "ITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%ld\nITEM: BOX BOUNDS pp pp pp\n0 "
                   "%.17g\n0 %.17g\n0 %.17g\n"
                   "ITEM: ATOMS id type x y z vx vy vz fx fy fz radius\n",
                   static_cast<long long>(1000 * frames), n, l, l, l);
      std::vector<long> ids(n);
      std::iota(ids.begin(), ids.end(), 1L);
      if (shuffled) std::shuffle(ids.begin(), ids.end(), rng);
      for (long k = 0; k < n; ++k)
        std::fprintf(f, "%ld 1 %.8g %.8g %.8g %.6g %.6g %.6g %.6g %.6g %.6g %.6g\n", ids[k],
                     l * u(rng), l * u(rng), l * u(rng), u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5,
                     u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5, 0.5 + 0.1 * u(rng));
    }
    std::fclose(f);
  }
  const double size_mb = static_cast<double>(fs::file_size(dump)) / 1048576.0;
  run_seconds("cat " + dump.string() + " > /dev/null");  // warm the page cache
  struct Timed {
    double total;
  };
  const double wc = best_of(repeat, [&] {
                      return Timed{run_seconds("wc -l " + dump.string() + " > /dev/null")};
                    }).total;
  const Read cold = best_of(repeat, [&] { return granpipe_read(dump, INT64_MAX, true); });
  const Read warm = best_of(repeat, [&] { return granpipe_read(dump, INT64_MAX, false); });
  const std::int64_t particles = warm.particles;
  std::int64_t frames = particles / n;
  if (!given.empty()) {
    granpipe::io::LammpsSourceOptions o;
    o.atoms = {dump.string()};
    o.dimension = 3;  // not detected: that reads a frame, whose memory the children below inherit
    frames = granpipe::io::open_lammps(o)->info().frames;
    n = static_cast<long>(particles / std::max<std::int64_t>(1, frames));
  }
  const std::int64_t half_frames = std::max<std::int64_t>(1, frames / 2);
  const Read half = granpipe_read(dump, half_frames, false);
  std::printf("dump: %.0f MiB, %lld frames of %ld particles, 12 columns%s%s; best of %d runs\n",
              size_mb, static_cast<long long>(frames), n, shuffled ? ", atoms in random order" : "",
              deforming ? ", a box that shrinks every frame" : "", repeat);
  std::printf("wc -l        : %.3f s = %.0f MiB/s\n", wc, size_mb / wc);
  std::printf(
      "granpipe     : %.3f s = %.0f MiB/s, %.3g particles/s (index + parse, all columns, one "
      "core); %.2fx wc -l\n",
      cold.total, size_mb / cold.total, particles / cold.total, cold.total / wc);
  std::printf("  of which the frame index: %.3f s = %.0f MiB/s\n", cold.open, size_mb / cold.open);
  std::printf(
      "granpipe     : %.3f s = %.0f MiB/s with the index already built (FILE.gpidx); %.2fx wc -l\n",
      warm.total, size_mb / warm.total, warm.total / wc);
  std::printf("peak memory  : %.0f MiB reading %lld frames, %.0f MiB reading %lld frames\n",
              cold.rss_mib, static_cast<long long>(frames), half.rss_mib,
              static_cast<long long>(half_frames));
  if (mdanalysis) {
    const std::string py =
        "/usr/bin/python3 -W ignore -c \"import MDAnalysis as mda; u = mda.Universe('" +
        dump.string() +
        "', topology_format='LAMMPSDUMP', format='LAMMPSDUMP'); [ts.frame for ts in "
        "u.trajectory]\"";
    const double md = run_seconds(py + " 2>/dev/null");
    if (md > 0)
      std::printf(
          "MDAnalysis   : %.2f s = %.0f MiB/s (one run); granpipe is %.1fx faster (%.1fx with "
          "the index built)\n",
          md, size_mb / md, md / cold.total, md / warm.total);
    else
      std::printf("MDAnalysis   : failed to read the file\n");
  }
  fs::remove_all(dir);
  return 0;
}
