// Test support shared by the plugins' own tests (not part of the SDK, never installed):
// synthetic frames with known geometry, and running a measure through the real plugin
// loader on them, exactly as `granpipe run` would.
#pragma once

#include <granpipe/mean_field.hpp>
#include <granpipe/measure.hpp>

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "measure_instance.hpp"
#include "plugin_loader.hpp"

namespace granpipe::testing {

/// A frame assembled in a test: particles with positions and radii, optional contacts.
struct SyntheticFrame {
  FrameInfo info;
  Table particles{RowKind::kParticle, 0};
  Table contacts{RowKind::kContact, 0};
};

struct TestContact {
  std::int64_t i, j;
  std::array<int, 3> shift{0, 0, 0};
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< i's force on j
};

inline void set_contacts(SyntheticFrame& f, const std::vector<TestContact>& cs);

/// Particles at x (d x N, columns) with radii r in `cell`; ids 100, 103, 106, ... (not rows).
inline SyntheticFrame make_frame(const Cell& cell, const Eigen::MatrixXd& x,
                                 const std::vector<double>& r) {
  SyntheticFrame f;
  const int d = cell.dim();
  f.info.dim = d;
  f.info.cell = cell;
  const auto n = static_cast<std::size_t>(x.cols());
  f.particles = Table(RowKind::kParticle, n, d);
  auto id = f.particles.add_values<std::int64_t>("id");
  auto rad = f.particles.add_values<double>("radius");
  auto pos = f.particles.add_values<double>("position", Shape::kVector);
  for (std::size_t k = 0; k < n; ++k) {
    id[k] = static_cast<std::int64_t>(100 + 3 * k);
    rad[k] = r.empty() ? 0.5 : r[k];
    for (int q = 0; q < d; ++q) pos[k * d + q] = x(q, static_cast<Eigen::Index>(k));
  }
  set_contacts(f, {});
  return f;
}

inline void set_contacts(SyntheticFrame& f, const std::vector<TestContact>& cs) {
  const int d = f.info.dim;
  f.contacts = Table(RowKind::kContact, cs.size(), d);
  auto i = f.contacts.add_values<std::int64_t>("i");
  auto j = f.contacts.add_values<std::int64_t>("j");
  auto s = f.contacts.add_raw("shift", DType::kInt32, Shape::kVector, d).values<std::int32_t>();
  auto F = f.contacts.add_values<double>("force", Shape::kVector);
  for (std::size_t k = 0; k < cs.size(); ++k) {
    i[k] = cs[k].i;
    j[k] = cs[k].j;
    for (int q = 0; q < d; ++q) {
      s[k * d + q] = cs[k].shift[q];
      F[k * d + q] = cs[k].force[q];
    }
  }
}

/// All pairs whose surfaces are within `gap` of touching, over the 27 (9 in 2D) nearest
/// images: contacts by brute force, for lattices and hand-made cells.
inline std::vector<TestContact> touching_pairs(const SyntheticFrame& f, double gap = 1e-9) {
  const int d = f.info.dim;
  const auto x = f.particles.column("position").values<double>();
  const auto r = f.particles.column("radius").values<double>();
  const auto n = static_cast<std::int64_t>(f.particles.rows());
  const Eigen::Matrix3d h = f.info.cell.h();
  std::vector<TestContact> out;
  const int lim = 1;
  for (std::int64_t a = 0; a < n; ++a)
    for (std::int64_t b = a; b < n; ++b)
      for (int s0 = -lim; s0 <= lim; ++s0)
        for (int s1 = -lim; s1 <= lim; ++s1)
          for (int s2 = (d == 3 ? -lim : 0); s2 <= (d == 3 ? lim : 0); ++s2) {
            const std::array<int, 3> s{s0, s1, s2};
            if (a == b && s <= std::array<int, 3>{0, 0, 0}) continue;  // own image once
            bool ok = true;
            for (int q = 0; q < d; ++q) ok = ok && (s[q] == 0 || f.info.cell.periodic(q));
            if (!ok) continue;
            Eigen::Vector3d dx = Eigen::Vector3d::Zero();
            for (int q = 0; q < d; ++q) dx[q] = x[b * d + q] - x[a * d + q];
            dx += h * Eigen::Vector3d(s0, s1, s2);
            if (d == 2) dx[2] = 0.0;
            if (dx.norm() <= r[a] + r[b] + gap) out.push_back({a, b, s});
          }
  return out;
}

/// The hand-computed 3-disk cell: A(0,0), B(1,0), C(0,1) with radii that make every pair
/// touch exactly (r_A + r_B = r_A + r_C = 1, r_B + r_C = sqrt 2), in `box`, with its three
/// contacts (no forces).
inline SyntheticFrame three_disk_cell(const Cell& box) {
  const double rb = std::sqrt(0.5), ra = 1.0 - rb;
  Eigen::MatrixXd x(2, 3);
  x << 0, 1, 0, 0, 0, 1;
  SyntheticFrame f = make_frame(box, x, {ra, rb, rb});
  set_contacts(f, touching_pairs(f));
  return f;
}

/// The directory the build puts the built-in plugins in.
inline std::string plugin_dir() {
  return std::string(GRANPIPE_BINARY_DIR) + "/plugins";
}

/// One plugin loaded by the real loader, its parameters the declared defaults plus overrides.
class LoadedMeasure {
 public:
  explicit LoadedMeasure(const std::string& id, const ParamValues& overrides = {}) {
    registry_.load_directories({plugin_dir()});
    const PluginMeasure& m = registry_.get(id);
    ParamValues p;
    for (const auto& s : m.spec.params) p.set(s.name, s.default_value);
    for (const auto& [k, v] : overrides.all()) p.set(k, v);
    instance_ = std::make_unique<MeasureInstance>(m, p);
    for (const auto& port : m.spec.inputs) wants_mean_field_ |= port.name == kMeanFieldTable;
  }
  /// As `granpipe run` wires it: a `mean_field` port the test leaves unset gets the frame's
  /// own estimate (FrameInfo::mean_velocity_gradient).
  OutputTables compute(const FrameInfo& f, const InputTables& in) {
    InputTables with = in;
    Table mean_field;
    if (wants_mean_field_ && !in.find(kMeanFieldTable)) {
      mean_field = mean_field_table(f);
      with.set(kMeanFieldTable, &mean_field);
    }
    OutputTables out;
    instance_->compute(f, with, out);
    return out;
  }

 private:
  PluginRegistry registry_;
  std::unique_ptr<MeasureInstance> instance_;
  bool wants_mean_field_ = false;
};

/// Runs the coordination plugin (through the loader) on a frame: its outputs feed most measures.
inline OutputTables coordination(const SyntheticFrame& f, std::int64_t min_contacts = 0) {
  ParamValues p;
  p.set("min_contacts", min_contacts);
  LoadedMeasure m("coordination", p);
  InputTables in;
  in.set("particles", &f.particles);
  in.set("contacts", &f.contacts);
  return m.compute(f.info, in);
}

inline double scalar(const OutputTables& out, const std::string& name,
                     const std::string& port = "scalars") {
  return out.find(port)->column(name).values<double>()[0];
}

/// A triangular (hexagonal-packed) lattice of nx x ny unit-diameter disks in a periodic cell.
inline SyntheticFrame hexagonal_lattice(int nx, int ny, const Eigen::Vector2d& offset = {0, 0}) {
  const double lx = nx, ly = ny * std::sqrt(3.0) / 2.0;
  Eigen::MatrixXd x(2, nx * ny);
  for (int b = 0; b < ny; ++b)
    for (int a = 0; a < nx; ++a)
      x.col(b * nx + a) = offset + Eigen::Vector2d(a + 0.5 * (b % 2), b * std::sqrt(3.0) / 2.0);
  const Cell cell = Cell::orthogonal(2, {offset[0], offset[1], 0},
                                     {offset[0] + lx, offset[1] + ly, 1}, {true, true, false});
  SyntheticFrame f = make_frame(cell, x, std::vector<double>(nx * ny, 0.5));
  set_contacts(f, touching_pairs(f));
  return f;
}

}  // namespace granpipe::testing
