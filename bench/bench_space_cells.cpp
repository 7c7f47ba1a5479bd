// 3D space cells: delaunay_cells (the regular triangulation over periodic images) and
// cell_gradient on its tetrahedra, per sphere, at 10^4 and 10^5 spheres, through the real
// loader. On the scene users have: a random jammed packing (spheres of diameters 0.75-1.25
// placed at random, overlapping, at solid fraction 0.66 in a periodic cube and relaxed by
// granpipe's DEM until they rest, O'Hern's protocol), and for comparison on bench_statics'
// jittered cubic lattice, which is near-degenerate (cospherical groups of eight) and so the
// worst case of CGAL's exact predicates. Figures, not pass/fail.
// Usage: bench_space_cells [--sizes 10000,100000] [--reps 3] [--lattice-only]
#include <spdlog/spdlog.h>

#include <sstream>

#include "allocator_policy.hpp"
#include "bench_measures.hpp"
#include "granpipe_sim/dem/system.hpp"

using namespace granpipe;
using namespace granpipe::bench;
namespace dem = granpipe::sim::dem;

namespace {

/// n spheres placed uniformly at random at solid fraction 0.66 and relaxed with linear springs
/// and local damping in a fixed periodic cube until the largest force is small: a disordered
/// packing above jamming, about 6 contacts a sphere. Velocities: the mean field L x plus noise
/// (cell_gradient's input), as bench_measures' packings.
Frame random_packing(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ud(0.75, 1.25), u01(0, 1), u(-1, 1);
  std::vector<double> d(static_cast<std::size_t>(n));
  double mean = 0, volume = 0;
  for (double& v : d) mean += (v = ud(rng)) / n;
  for (double& v : d) volume += 3.14159265358979 / 6 * std::pow(v /= mean, 3);
  const double L = std::cbrt(volume / 0.66);
  dem::Material m;
  m.kn = m.kt = 1e4;
  m.mu = 0;
  m.local_damping = 0.7;
  dem::System<3> s(dem::Mat<3>::Identity() * L, dem::Vec<3>::Zero(), m, 0.1);
  for (int k = 0; k < n; ++k)
    s.add(k + 1, dem::Vec<3>(u01(rng) * L, u01(rng) * L, u01(rng) * L),
          0.5 * d[static_cast<std::size_t>(k)]);
  s.set_spatial_order(true);
  s.set_threads(2);
  const double dt = 0.2 * s.critical_time_step();
  s.compute_forces();
  for (int k = 0; k < 4000 && (k < 500 || s.unbalanced_force_ratio() > 1e-2); ++k) s.step(dt);
  Frame f;
  f.info.dim = 3;
  f.info.cell = Cell::orthogonal(3, Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(L),
                                 {true, true, true});
  Eigen::Matrix3d Lbar = Eigen::Matrix3d::Zero();
  Lbar(0, 0) = 0.5;
  Lbar(2, 2) = -1.0;
  f.info.mean_velocity_gradient = Lbar;
  f.particles = Table(RowKind::kParticle, s.x.size(), 3);
  auto id = f.particles.add_values<std::int64_t>("id");
  auto r = f.particles.add_values<double>("radius");
  auto x = f.particles.add_values<double>("position", Shape::kVector);
  auto v = f.particles.add_values<double>("velocity", Shape::kVector);
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    id[k] = s.id[k];
    r[k] = s.r[k];
    const Eigen::Vector3d vk = Lbar * s.x[k];
    for (int q = 0; q < 3; ++q) {
      x[3 * k + q] = s.x[k][q];
      v[3 * k + q] = vk[q] + 0.6 * u(rng);
    }
  }
  f.contacts = io::detect_contacts(f.particles, f.info.cell, 0.0);
  std::printf("random jammed packing: %d spheres, relaxed to unbalanced force %.1e\n", n,
              s.unbalanced_force_ratio());
  return f;
}

void measure(Bench& b, const Frame& f, int reps) {
  std::printf(
      "  N = %zu, %zu contacts (%.2f per sphere)\n", f.particles.rows(), f.contacts->rows(),
      2.0 * static_cast<double>(f.contacts->rows()) / static_cast<double>(f.particles.rows()));
  InputTables in;
  in.set("particles", &f.particles);
  in.set("contacts", &*f.contacts);
  const OutputTables coord = b.run("coordination", "coordination", f, in, reps);
  in.set("coordination", coord.find("particles"));
  const OutputTables dc = b.run("delaunay_cells", "delaunay_cells", f, in, reps);
  const Table& sc = *dc.find("scalars");
  std::printf("  %-28s margin %.3f of the cell, %.0f copies for %.0f spheres, %.0f cells\n", "",
              sc.column("margin").values<double>()[0], sc.column("copies").values<double>()[0],
              sc.column("particles").values<double>()[0], sc.column("cells").values<double>()[0]);
  in.set("cells", dc.find("cells"));
  in.set("vertices", dc.find("vertices"));
  b.run("cell_gradient (space cells)", "cell_gradient", f, in, reps);
}

}  // namespace

int main(int argc, char** argv) {
  granpipe::apply_allocator_policy(argv, true);  // as granpipe run sets malloc
  std::vector<int> sizes = {10000, 100000};
  int reps = 3;
  bool random = true;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--sizes" && k + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++k]);
      for (std::string t; std::getline(ss, t, ',');) sizes.push_back(std::stoi(t));
    } else if (a == "--lattice-only") {
      random = false;
    } else if (a == "--reps" && k + 1 < argc) {
      reps = std::stoi(argv[++k]);
    } else {
      std::fprintf(stderr, "bench_space_cells: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  spdlog::set_level(spdlog::level::warn);
  Bench b;
  for (const int n : sizes) {
    if (random) measure(b, random_packing(n, 1), reps);
    // The lattice of about as many sites (10% vacancies).
    const int side = static_cast<int>(std::round(std::cbrt(n / 0.9)));
    std::printf("jittered cubic lattice, %d^3 sites:\n", side);
    measure(b, packing(side, 3), reps);
  }
  return 0;
}
