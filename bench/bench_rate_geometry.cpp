// Finite-difference rates against the velocities LAMMPS integrated, interval by interval:
// rate_geometry start (the pair's first frame) against mid (its middle). Debian's lmp makes
// the scene (bench/rate_geometry.in: 2,000 disks compressed at a constant rate, dumped every
// 5 steps); each rate is compared with the velocity columns at the time it stands for (the
// first frame for start, the middle for mid), relative to the rms non-affine velocity.
// Usage: bench_rate_geometry [SOURCE_DIR]
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "granpipe_io/lammps_source.hpp"

namespace fs = std::filesystem;
using namespace granpipe;

int main(int argc, char** argv) {
  const fs::path src = argc > 1 ? fs::path(argv[1]) : fs::path(GRANPIPE_SOURCE_DIR);
  spdlog::set_level(spdlog::level::warn);
  const fs::path dir = fs::temp_directory_path() / ("granpipe_rates_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string make = "cd " + dir.string() + " && /usr/bin/python3 " +
                           (src / "tests/lammps/outside/make_disks.py").string() +
                           " 2000 5 disks.data && lmp -in " +
                           (src / "bench/rate_geometry.in").string() + " -log none -screen none";
  if (std::system(make.c_str()) != 0) {
    std::fprintf(stderr, "bench_rate_geometry: lmp failed\n");
    return 1;
  }
  auto open = [&](const std::string& rates, std::int64_t interval, const std::string& geometry) {
    io::LammpsSourceOptions o;
    o.atoms = {(dir / "rates.dump").string()};
    o.timestep = 0.002;
    o.velocity = "peculiar";
    o.detect_contacts = false;
    o.rates = rates;
    if (rates == "finite_difference") {
      o.rate_interval = interval;
      o.rate_geometry = geometry;
    }
    return io::open_lammps(o);
  };
  // The velocity columns (peculiar + the box's affine field) by step.
  auto columns = open("velocity", 0, "");
  std::map<std::int64_t, Frame> by_step;
  for (std::int64_t k = 0; k < columns->info().frames; ++k) {
    Frame f = columns->read(k, {});
    by_step.emplace(f.info.step, std::move(f));
  }
  const std::int64_t first = by_step.begin()->first;
  std::printf("frames: %zu, steps %lld to %lld\n", by_step.size(), static_cast<long long>(first),
              static_cast<long long>(by_step.rbegin()->first));
  std::printf("2,000 disks, y compressed at 0.05 per time unit (dt 0.002), dump every 5 steps\n");
  std::printf("rms |v_fd - v(t)| / rms |v(t) - L x|, over 8 start frames\n");
  std::printf("%10s %14s %14s\n", "interval", "start", "mid");
  for (const std::int64_t interval : {10, 20, 40, 100, 200, 400, 1000, 2000}) {
    double err[2] = {0, 0}, ref[2] = {0, 0};
    int g = 0;
    for (const std::string geometry : {"start", "mid"}) {
      auto fd = open("finite_difference", interval, geometry);
      for (int s = 0; s < 8; ++s) {
        const std::int64_t step = first + s * 200;
        std::int64_t k = 0;
        while (k < fd->info().frames && fd->read_info(k).step != step) ++k;
        if (k == fd->info().frames) continue;
        const Frame f = fd->read(k, {});
        const auto it = by_step.find(geometry == "mid" ? step + interval / 2 : step);
        if (it == by_step.end()) {
          std::fprintf(stderr, "no frame at step %lld\n", static_cast<long long>(step));
          continue;
        }
        const Frame& at = it->second;
        const auto v = f.particles.column("velocity").values<double>();
        const auto w = at.particles.column("velocity").values<double>();
        const auto x = at.particles.column("position").values<double>();
        const Eigen::Matrix3d L = *at.info.mean_velocity_gradient;
        for (std::size_t r = 0; r < f.particles.rows(); ++r)
          for (int a = 0; a < 2; ++a) {
            const double affine = L(a, 0) * x[2 * r] + L(a, 1) * x[2 * r + 1];
            err[g] += std::pow(v[2 * r + a] - w[2 * r + a], 2);
            ref[g] += std::pow(w[2 * r + a] - affine, 2);
          }
      }
      ++g;
    }
    std::printf("%10lld %14.4f %14.4f\n", static_cast<long long>(interval),
                std::sqrt(err[0] / ref[0]), std::sqrt(err[1] / ref[1]));
  }
  fs::remove_all(dir);
  return 0;
}
