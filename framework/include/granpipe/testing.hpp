// Testing a measure plugin as `granpipe run` runs it: synthetic frames with known geometry
// (a hand-made cell, a hexagonal lattice, contacts by brute force), and LoadedMeasure, which
// loads a plugin through granpipe's own loader (the same checks: ABI, build tag, layout)
// and calls it through the C boundary, wiring the host's default inputs as a pipeline would.
// The shipped plugins' tests use it; so can yours, out of tree:
//   find_package(granpipe) ... target_link_libraries(my_test PRIVATE granpipe::testing)
// (examples/plugin_template has a test that does). Only SDK headers are included here.
#pragma once

#include <granpipe/mean_field.hpp>
#include <granpipe/measure.hpp>
#include <granpipe/param.hpp>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

// LoadedMeasure is the library's one exported class (libgranpipe_testing.so hides the rest).
#define GRANPIPE_TESTING_API __attribute__((visibility("default")))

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

/// One plugin loaded by granpipe's loader, its parameters the declared defaults plus
/// `overrides`. The plugin is looked for in `plugin_dirs`, then $GRANPIPE_PLUGIN_PATH, then
/// granpipe's own plugin folder (its build tree's, or the installed one), so that a
/// third-party test finds both its plugin and the shipped ones its inputs come from.
/// @throws granpipe::Error when the plugin is refused or absent, or a parameter is unknown,
/// mistyped or out of range (checked as a pipeline file's are).
class GRANPIPE_TESTING_API LoadedMeasure {
 public:
  explicit LoadedMeasure(const std::string& id, const ParamValues& overrides = {},
                         const std::vector<std::string>& plugin_dirs = {});
  ~LoadedMeasure();
  LoadedMeasure(LoadedMeasure&&) noexcept;
  LoadedMeasure& operator=(LoadedMeasure&&) noexcept;

  const MeasureSpec& spec() const;
  /// compute() through the C boundary. As `granpipe run` wires it, a `mean_field` port the
  /// test leaves unset gets the frame's own estimate (FrameInfo::mean_velocity_gradient).
  OutputTables compute(const FrameInfo& f, const InputTables& in);
  /// The measure's cross-frame reduction over these frames' outputs (empty when it has none).
  OutputTables reduce(const std::vector<std::pair<FrameInfo, OutputTables>>& frames);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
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
