// contact_forces tested as the shipped plugins test themselves: granpipe::testing loads the
// built plugin through granpipe's own loader (its ABI, build-tag and layout checks) and runs
// it on frames whose answers are known.
#include <gtest/gtest.h>

#include <granpipe/testing.hpp>

#include <cmath>

using namespace granpipe;
using namespace granpipe::testing;

namespace {

/// The plugin as this build made it (PLUGIN_DIR), its parameters the defaults plus `p`.
LoadedMeasure contact_forces(const ParamValues& p = {}) {
  return LoadedMeasure("contact_forces", p, {PLUGIN_DIR});
}

/// The hand-computed 3-disk cell with forces of magnitude 3, 4 and 5 on its three contacts.
SyntheticFrame three_forces() {
  SyntheticFrame f =
      three_disk_cell(Cell::orthogonal(2, {-5, -5, 0}, {5, 5, 1}, {true, true, false}));
  std::vector<TestContact> cs = touching_pairs(f);
  const double magnitude[] = {3, 4, 5};
  for (std::size_t k = 0; k < cs.size(); ++k)
    cs[k].force = {magnitude[k] * 0.6, magnitude[k] * 0.8, 0};
  set_contacts(f, cs);
  return f;
}

OutputTables run(LoadedMeasure& m, const SyntheticFrame& f) {
  InputTables in;
  in.set("contacts", &f.contacts);
  return m.compute(f.info, in);
}

}  // namespace

TEST(ContactForces, StatisticsOfThreeKnownForces) {
  LoadedMeasure m = contact_forces();
  const SyntheticFrame f = three_forces();
  ASSERT_EQ(f.contacts.rows(), 3u);
  const OutputTables out = run(m, f);
  // |f| = 3, 4, 5: mean 4, population std sqrt(2/3), max/mean 5/4, one above the mean.
  EXPECT_NEAR(scalar(out, "f_mean"), 4.0, 1e-12);
  EXPECT_NEAR(scalar(out, "f_cov"), std::sqrt(2.0 / 3.0) / 4.0, 1e-12);
  EXPECT_NEAR(scalar(out, "f_max_over_mean"), 1.25, 1e-12);
  EXPECT_NEAR(scalar(out, "strong_fraction"), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(out.find("magnitude")->column("f").values<double>()[2], 5.0, 1e-12);
}

TEST(ContactForces, TheReductionAveragesTheFrames) {
  LoadedMeasure m = contact_forces();
  SyntheticFrame f = three_forces();
  const OutputTables first = run(m, f);
  set_contacts(f, {{0, 1, {0, 0, 0}, {2, 0, 0}}});  // one contact, |f| = 2
  const OutputTables second = run(m, f);
  const OutputTables total = m.reduce({{f.info, first}, {f.info, second}});
  EXPECT_NEAR(scalar(total, "f_mean", "over_frames"), 3.0, 1e-12);  // (4 + 2) / 2
  EXPECT_EQ(scalar(total, "frames", "over_frames"), 2.0);
}

TEST(ContactForces, AnEmptyFrameGivesNaNNotADivisionByZero) {
  LoadedMeasure m = contact_forces();
  SyntheticFrame f = three_forces();
  set_contacts(f, {});
  const OutputTables out = run(m, f);
  EXPECT_TRUE(std::isnan(scalar(out, "f_mean")));
  EXPECT_TRUE(std::isnan(scalar(out, "strong_fraction")));
}

TEST(ContactForces, ABadParameterIsRefusedByTheHost) {
  ParamValues p;
  p.set("strong", -1.0);
  EXPECT_THROW(contact_forces(p), Error);
}
