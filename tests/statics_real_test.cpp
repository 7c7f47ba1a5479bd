// The static measures (fabric, particle_stress) on real LAMMPS and LIGGGHTS output, through
// the real plugin loader: LAMMPS's own per-atom virial (compute stress/atom ... pair) against
// particle_stress, and the identities every frame must satisfy.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>

#include "granpipe_io/lammps_source.hpp"
#include "liggghts_scene.hpp"

using namespace granpipe;
using namespace granpipe::testing;

namespace {

io::LammpsSourceOptions lammps(const std::string& scene) {
  io::LammpsSourceOptions o;
  o.base_dir = LAMMPS_SCENES_DIR;
  o.atoms = {scene + ".static.atoms.dump"};
  o.contacts = {scene + ".static.contacts.dump"};
  o.has_contact_columns = true;
  o.contact_columns.id1 = "c_ppl[1]";
  o.contact_columns.id2 = "c_ppl[2]";
  o.contact_columns.force = {"c_pl[2]+c_pl[5]", "c_pl[3]+c_pl[6]", "c_pl[4]+c_pl[7]"};
  o.contact_columns.force_on = "id1";
  return o;
}

OutputTables run(const std::string& id, const Frame& f, const OutputTables* coord,
                 const ParamValues& p = {}) {
  LoadedMeasure m(id, p);
  InputTables in;
  in.set("particles", &f.particles);
  if (f.contacts) in.set("contacts", &*f.contacts);
  if (coord) {
    in.set("graph", coord->find("graph"));
    in.set("coordination", coord->find("particles"));
  }
  return m.compute(f.info, in);
}

OutputTables coordination_of(const Frame& f, std::int64_t min_contacts) {
  ParamValues p;
  p.set("min_contacts", min_contacts);
  LoadedMeasure m("coordination", p);
  InputTables in;
  in.set("particles", &f.particles);
  in.set("contacts", &*f.contacts);
  return m.compute(f.info, in);
}

/// Space cells tile a periodic cell exactly, triclinic or not.
void check_space_cells(const Frame& f, const OutputTables& coord, const std::string& where) {
  const OutputTables dc = run("delaunay_cells", f, &coord);
  EXPECT_NEAR(scalar(dc, "area_fraction"), 1.0, 1e-9) << where;
  EXPECT_GT(scalar(dc, "cells"), scalar(dc, "particles")) << where;
}

/// Identities of fabric and particle stress that hold on any frame.
void check_identities(const Frame& f, const std::string& where, std::int64_t min_contacts = 0) {
  const int d = f.info.dim;
  const OutputTables coord = coordination_of(f, min_contacts);
  ASSERT_GT(scalar(coord, "attached"), 0.0) << where;
  const OutputTables fab = run("fabric", f, &coord);
  const auto fbar = fab.find("scalars")->column("fabric").values<double>();
  double tr = 0;
  for (int q = 0; q < d; ++q) tr += fbar[q * d + q];
  EXPECT_NEAR(tr, 1.0, 1e-12) << where;
  const double alpha_max = d == 2 ? 0.5 : std::sqrt(1.0 / 3.0);
  for (double a : fab.find("particles")->column("alpha").values<double>())
    if (!std::isnan(a)) {
      ASSERT_LE(a, alpha_max + 1e-12) << where;
    }
  const OutputTables st = run("particle_stress", f, &coord);
  // sum A sigma - sum l (x) f = sum over contacts of (r_i + r_j - |l|) eta (x) f: its trace is
  // sum delta f_n, computed here from the contacts themselves.
  const auto x = f.particles.column("position").values<double>();
  const auto r = f.particles.column("radius").values<double>();
  const auto ci = f.contacts->column("i").values<std::int64_t>();
  const auto cj = f.contacts->column("j").values<std::int64_t>();
  const auto sh = f.contacts->column("shift").values<std::int32_t>();
  const auto F = f.contacts->column("force").values<double>();
  const Eigen::MatrixXd h = f.info.cell.h().topLeftCorner(d, d);
  double dfn = 0, lfn = 0;
  for (std::size_t c = 0; c < ci.size(); ++c) {
    Eigen::VectorXd l(d), s(d), fc(d);
    for (int q = 0; q < d; ++q) {
      l[q] = x[cj[c] * d + q] - x[ci[c] * d + q];
      s[q] = sh[c * d + q];
      fc[q] = F[c * d + q];
    }
    l += h * s;
    const double fn = fc.dot(l.normalized());
    dfn += (r[ci[c]] + r[cj[c]] - l.norm()) * fn;
    lfn += l.norm() * fn;
  }
  const auto tr_of = [&](const char* name) {
    const auto t = st.find("scalars")->column(name).values<double>();
    double s = 0;
    for (int q = 0; q < d; ++q) s += t[q * d + q];
    return s;
  };
  const double V = f.info.cell.volume();
  EXPECT_NEAR(tr_of("stress") * V - tr_of("contact_stress") * V, dfn, 1e-9 * std::abs(lfn))
      << where;
  EXPECT_NEAR(tr_of("contact_stress") * V, lfn, 1e-9 * std::abs(lfn)) << where;
  EXPECT_LT(scalar(st, "check"), 0.1) << where;
  EXPECT_GT(scalar(st, "p_bar"), 0.0) << where;  // a compressed packing
  EXPECT_GE(scalar(st, "q_neg_frac"), 0.0) << where;
  EXPECT_LE(scalar(st, "q_neg_frac"), 1.0) << where;
  EXPECT_EQ(scalar(st, "particles"), scalar(coord, "attached")) << where;
  check_space_cells(f, coord, where);
}

}  // namespace

// LAMMPS's per-atom pair virial is W^k = 1/2 sum_j l (x) f (the pair's virial split evenly),
// reported as S = -W (tension positive, stress x volume). particle_stress with
// lever: half_branch computes A^k sigma^k = the same sum, compression positive.
TEST(StaticsReal, ParticleStressMatchesLammpsStressAtom) {
  for (const char* scene : {"gran2d", "gran3d"}) {
    auto src = io::open_lammps(lammps(scene));
    int checked = 0;
    for (std::int64_t k = 1; k < src->info().frames; ++k) {  // frame 0: see lammps_real_test
      const Frame f = src->read(k, {});
      const int d = f.info.dim;
      ParamValues p;
      p.set("lever", std::string("half_branch"));
      const OutputTables st = run("particle_stress", f, nullptr, p);
      const auto sigma = st.find("particles")->column("stress").values<double>();
      const auto area = st.find("particles")->column("area").values<double>();
      // stress/atom's six components: xx yy zz xy xz yz.
      const int comp[3][3] = {{1, 4, 5}, {4, 2, 6}, {5, 6, 3}};
      double scale = 0;
      for (int c = 1; c <= 6; ++c)
        for (double v : f.particles.column("c_sa[" + std::to_string(c) + "]").values<double>())
          scale = std::max(scale, std::abs(v));
      ASSERT_GT(scale, 0.0);
      for (std::size_t r = 0; r < f.particles.rows(); ++r)
        for (int a = 0; a < d; ++a)
          for (int b = a; b < d; ++b) {
            const double S =
                f.particles.column("c_sa[" + std::to_string(comp[a][b]) + "]").values<double>()[r];
            // LAMMPS tallies xy as dx * fy (not symmetrised): compare with sigma(a, b).
            ASSERT_NEAR(area[r] * sigma[r * d * d + a * d + b], -S, 1e-9 * scale)
                << scene << " frame " << k << " row " << r << " component " << a << b;
            ++checked;
          }
      check_identities(f, std::string(scene) + " frame " + std::to_string(k));
    }
    EXPECT_GT(checked, 1000) << scene;
  }
}

// On the torus a graph that tiles the cell has V - E + F = 0, so its faces' mean valence is
// m-bar = 2E/F = 2 n-bar/(n-bar - 2) (n-bar_eff 4.14 gives the paper's m-bar 3.87).
TEST(StaticsReal, VoidCellsTileTheLammpsCell) {
  auto src = io::open_lammps(lammps("gran2d"));
  for (std::int64_t k = 1; k < src->info().frames; ++k) {
    const Frame f = src->read(k, {});
    const OutputTables coord = coordination_of(f, 0);
    const OutputTables vc = run("void_cells", f, &coord);
    const double n = scalar(coord, "n_eff_mean");
    EXPECT_EQ(scalar(vc, "euler"), 0.0) << k;
    EXPECT_NEAR(scalar(vc, "area_fraction"), 1.0, 1e-9) << k;
    EXPECT_NEAR(scalar(vc, "m_mean"), 2 * n / (n - 2), 1e-12) << k;
    EXPECT_GT(scalar(vc, "cells"), 50.0) << k;
  }
}

TEST(StaticsReal, LiggghtsThreeDimensionalFrames) {
  auto src = test::open_liggghts_scene("all");
  ASSERT_GT(src->info().frames, 2);
  for (std::int64_t k = 1; k < src->info().frames; ++k) {
    const Frame f = src->read(k, {});
    ASSERT_EQ(f.info.dim, 3);
    // A lightly compressed lattice, not a jammed packing: the graph of all touching spheres.
    check_identities(f, "liggghts frame " + std::to_string(k), 1);
  }
}
