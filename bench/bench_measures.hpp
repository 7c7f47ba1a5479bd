// Shared by the measure benchmarks: a jittered-lattice packing with contacts, forces, spins
// and velocities; and running a measure through the real loader with its time and memory.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "granpipe/mean_field.hpp"
#include "granpipe_io/contact_detection.hpp"
#include "measure_instance.hpp"
#include "memory_probe.hpp"
#include "plugin_loader.hpp"

namespace granpipe::bench {

using Clock = std::chrono::steady_clock;

inline double rss_mib() { return static_cast<double>(memory::resident_bytes()) / (1 << 20); }

/// side^d lattice sites (hexagonal in 2D, simple cubic in 3D) with 10% left empty; radii
/// 0.5 +- 5%, jitter 0.01, spacing 0.98; normal forces; velocities L x + noise.
inline Frame packing(int side, int dim) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  const double a = 0.98;
  std::vector<Eigen::Vector3d> pos;
  std::vector<double> rad;
  const std::int64_t sites =
      dim == 2 ? std::int64_t(side) * side : std::int64_t(side) * side * side;
  for (std::int64_t k = 0; k < sites; ++k) {
    if (u01(rng) < 0.1) continue;  // vacancies make the cells irregular
    Eigen::Vector3d x;
    if (dim == 2) {
      const std::int64_t row = k / side, col = k % side;
      x << a * (col + 0.5 * (row % 2)), a * row * std::sqrt(3.0) / 2, 0;
    } else {
      x << a * (k % side), a * ((k / side) % side), a * (k / (std::int64_t(side) * side));
    }
    for (int q = 0; q < dim; ++q) x[q] += 0.01 * u(rng);
    pos.push_back(x);
    rad.push_back(0.5 * (1 + 0.05 * u(rng)));
  }
  const auto n = pos.size();
  Frame f;
  f.info.dim = dim;
  const Eigen::Vector3d hi = dim == 2 ? Eigen::Vector3d(a * side, a * side * std::sqrt(3.0) / 2, 1)
                                      : Eigen::Vector3d::Constant(a * side);
  f.info.cell = Cell::orthogonal(dim, Eigen::Vector3d::Zero(), hi, {true, true, dim == 3});
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(0, 0) = 0.5;
  L(1, 1) = -1.0;
  f.info.mean_velocity_gradient = L;
  f.particles = Table(RowKind::kParticle, n, dim);
  auto id = f.particles.add_values<std::int64_t>("id");
  auto r = f.particles.add_values<double>("radius");
  auto x = f.particles.add_values<double>("position", Shape::kVector);
  auto w = f.particles.add_values<double>("angular_velocity", Shape::kAxial);
  for (std::size_t k = 0; k < n; ++k) {
    id[k] = static_cast<std::int64_t>(k);
    r[k] = rad[k];
    for (int q = 0; q < dim; ++q) x[k * dim + q] = pos[k][q];
  }
  for (auto& v : w) v = u(rng);
  // Velocities: the mean field plus non-affine fluctuations comparable to it at one D.
  auto vel = f.particles.add_values<double>("velocity", Shape::kVector);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d vk = L * pos[k];
    for (int q = 0; q < dim; ++q) vel[k * dim + q] = vk[q] + 0.6 * u(rng);
  }
  Table c = io::detect_contacts(f.particles, f.info.cell, 0.0);
  // Normal forces proportional to the overlap, i pushing j along the branch vector.
  auto ci = c.column("i").values<std::int64_t>();
  auto cj = c.column("j").values<std::int64_t>();
  auto cs = c.column("shift").values<std::int32_t>();
  auto F = c.add_values<double>("force", Shape::kVector);
  const Eigen::Matrix3d h = f.info.cell.h();
  for (std::size_t k = 0; k < c.rows(); ++k) {
    Eigen::Vector3d l = pos[cj[k]] - pos[ci[k]];
    for (int q = 0; q < dim; ++q) l += h.col(q) * cs[k * dim + q];
    if (dim == 2) l[2] = 0;
    const double over = rad[ci[k]] + rad[cj[k]] - l.norm();
    for (int q = 0; q < dim; ++q) F[k * dim + q] = 1e3 * over * l.normalized()[q];
  }
  f.contacts = std::move(c);
  return f;
}

struct Bench {
  PluginRegistry registry;
  Bench() { registry.load_directories({std::string(GRANPIPE_BINARY_DIR) + "/plugins"}); }

  /// Median time of `reps` computes and the peak memory above the resident set before them.
  OutputTables run(const std::string& label, const std::string& id, const Frame& f,
                   const InputTables& in, int reps, const ParamValues& over = {}) {
    const PluginMeasure& m = registry.get(id);
    ParamValues p;
    for (const auto& s : m.spec.params) p.set(s.name, s.default_value);
    for (const auto& [k, v] : over.all()) p.set(k, v);
    MeasureInstance inst(m, p);
    InputTables with = in;  // as the host wires it: the frame's mean field by default
    const Table mean_field = mean_field_table(f.info);
    if (!in.find(kMeanFieldTable)) with.set(kMeanFieldTable, &mean_field);
    std::vector<double> t;
    OutputTables out;
    memory::reset_peak();
    const auto base = memory::resident_bytes();
    for (int k = 0; k < reps; ++k) {
      out = OutputTables{};
      const auto t0 = Clock::now();
      inst.compute(f.info, with, out);
      t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const double peak = static_cast<double>(memory::peak_bytes() - base) / 1024.0;  // KiB
    std::sort(t.begin(), t.end());
    const double med = t[t.size() / 2];
    std::printf("  %-28s %10.2f ms/frame  %7.1f ns/particle  peak +%7.1f MiB\n", label.c_str(),
                1e3 * med, 1e9 * med / static_cast<double>(f.particles.rows()), peak / 1024.0);
    std::fflush(stdout);
    return out;
  }
};

void scene(Bench& b, int side, int dim, int reps) {
  const Frame f = packing(side, dim);
  std::printf(
      "%dD, N = %zu particles, %zu contacts (%.2f per particle), RSS %.0f MiB\n", dim,
      f.particles.rows(), f.contacts->rows(),
      2.0 * static_cast<double>(f.contacts->rows()) / static_cast<double>(f.particles.rows()),
      rss_mib());
  InputTables base;
  base.set("particles", &f.particles);
  base.set("contacts", &*f.contacts);
  const OutputTables coord = b.run("coordination", "coordination", f, base, reps);
  InputTables in = base;
  in.set("graph", coord.find("graph"));
  in.set("coordination", coord.find("particles"));
  b.run("fabric", "fabric", f, in, reps);
  b.run("particle_stress", "particle_stress", f, in, reps);
  b.run("rotation", "rotation", f, in, reps);
  if (dim == 2) b.run("void_cells", "void_cells", f, in, reps);
  const OutputTables dc = b.run("delaunay_cells", "delaunay_cells", f, in, std::max(1, reps / 3));
  std::printf("  %-28s margin %.3f of the cell, %.0f copies for %.0f particles, %.0f cells\n", "",
              dc.find("scalars")->column("margin").values<double>()[0],
              dc.find("scalars")->column("copies").values<double>()[0],
              dc.find("scalars")->column("particles").values<double>()[0],
              dc.find("scalars")->column("cells").values<double>()[0]);
  in.set("laguerre", dc.find("particles"));
  ParamValues lag;
  lag.set("area", std::string("laguerre"));
  b.run("particle_stress (laguerre)", "particle_stress", f, in, reps, lag);
}

}  // namespace granpipe::bench
