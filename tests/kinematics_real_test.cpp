// The kinematic measures on real LAMMPS output through the loader: a deforming periodic
// 2D box dumped every step, rates by finite differences of consecutive states, contacts
// from geometry. Identities that must hold on any such frame.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>

#include "granpipe_io/lammps_source.hpp"

using namespace granpipe;
using namespace granpipe::testing;

namespace {

OutputTables run(const std::string& id, const InputTables& in, const FrameInfo& info,
                 const ParamValues& p = {}) {
  LoadedMeasure m(id, p);
  return m.compute(info, in);
}

}  // namespace

TEST(KinematicsReal, DeformingLammpsBoxByFiniteDifferences) {
  io::LammpsSourceOptions o;
  o.base_dir = LAMMPS_SCENES_DIR;
  o.atoms = {"gran2d.every_step.dump"};
  o.timestep = 0.001;
  o.velocity = "peculiar";
  o.rates = "finite_difference";
  o.rate_interval = 1;
  auto src = io::open_lammps(o);
  ASSERT_GT(src->info().frames, 3);
  for (std::int64_t k = 0; k < src->info().frames; ++k) {
    const Frame f = src->read(k, {});
    ASSERT_EQ(f.info.mean_field, MeanFieldSource::kCell);
    InputTables in;
    in.set("particles", &f.particles);
    in.set("contacts", &*f.contacts);
    const OutputTables mf = run("mean_field", in, f.info);
    EXPECT_EQ(scalar(mf, "source"), 1.0);
    EXPECT_GT(scalar(mf, "L_norm"), 0.0);
    const OutputTables coord = run("coordination", in, f.info);
    in.set("graph", coord.find("graph"));
    const OutputTables vc = run("void_cells", in, f.info);
    ASSERT_NEAR(scalar(vc, "area_fraction"), 1.0, 1e-9) << k;
    in.set("cells", vc.find("cells"));
    in.set("vertices", vc.find("vertices"));
    // Internal edges cancel; the boundary carries the cell's own rate: sum A L^i = V L-bar.
    const OutputTables cg = run("cell_gradient", in, f.info);
    EXPECT_LT(scalar(cg, "area_mean_error"), 1e-6) << "frame " << k;
    EXPECT_EQ(scalar(cg, "degenerate"), 0.0);
    // Pairs at rho = 1 are the attached contacts; their statistics are defined numbers.
    ParamValues p;
    p.set("rho_max", std::int64_t{4});
    const OutputTables dm = run("discrete_metric", in, f.info, p);
    EXPECT_EQ(scalar(dm, "pairs_rho1"), scalar(coord, "contacts_eff")) << k;
    for (int r = 1; r <= 4; ++r) {
      const double par = scalar(dm, "par_mean_rho" + std::to_string(r));
      EXPECT_TRUE(std::isfinite(par)) << r;
      EXPECT_LE(scalar(dm, "neg_frac_rho" + std::to_string(r)), 1.0);
    }
    // Wider pairs follow the mean field more closely than contacts do (paper Fig. 6).
    EXPECT_LT(scalar(dm, "perp_mean_rho4"), scalar(dm, "perp_mean_rho1")) << k;
  }
}
