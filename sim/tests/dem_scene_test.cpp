// Scenes: the file's errors, and whole runs (compaction, then biaxial loading) in 2D and 3D.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <span>
#include <sstream>

#include "granpipe/error.hpp"
#include "granpipe_sim/dem/scene.hpp"
#include "granpipe_sim/dem/simulation.hpp"

using namespace granpipe;
using namespace granpipe::sim::dem;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string error_of(const std::string& text) {
  try {
    parse_scene_text(text, "scene.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char* kScene2D = R"(
particles: {count: 120, dimension: 2, seed: 7, solid_fraction: 0.4}
material: {kn: 1.0e4, friction: 0.5, local_damping: 0.7}
time_step: 0.2
stages:
  - {name: compaction, type: compaction, friction: 0.0, mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 2.0e-3, steps: 300000}
  - {name: shear, strain: {yy: -0.01}, stress: {xx: initial}, steps: 6000}
output: {thermo_every: 200, frames_every: 2000, rate_interval: 100}
)";

struct SceneRun {
  SimulationReport report;
  std::vector<Frame> frames;
  std::string thermo;
};

SceneRun run(const std::string& text) {
  SceneRun r;
  SimulationSinks sinks;
  sinks.frame = [&](const Frame& f) { r.frames.push_back(f); };
  sinks.thermo = [&](const std::string& s) { r.thermo += s; };
  r.report = run_scene(parse_scene_text(text, "scene.yaml"), sinks);
  return r;
}

/// Column k of the thermo rows of a stage.
std::vector<double> thermo_column(const std::string& csv, const std::string& name,
                                  const std::string& stage) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  int col = -1, k = 0;
  std::istringstream h(line);
  for (std::string c; std::getline(h, c, ','); ++k)
    if (c == name) col = k;
  std::vector<double> out;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string c; std::getline(row, c, ',');) cells.push_back(c);
    if (cells.at(1) == stage) out.push_back(std::stod(cells.at(static_cast<std::size_t>(col))));
  }
  return out;
}

}  // namespace

TEST(Scene, ErrorsNameTheLineColumnAndWhatWasExpected) {
  EXPECT_NE(error_of("particles: {count: 10}\nstagez: []\n")
                .find("scene.yaml:2:1: the scene: unknown key 'stagez'"),
            std::string::npos);
  EXPECT_NE(error_of("time_step: 1.5\nstages: [{type: compaction}]\n")
                .find("scene.yaml:1:12: time_step (a fraction of the critical step) must be a "
                      "finite number in (0, 1] (got 1.5)"),
            std::string::npos)
      << error_of("time_step: 1.5\nstages: [{type: compaction}]\n");
  EXPECT_NE(
      error_of("stages: [{steps: 10, strain: {zz: -0.01}}]\n").find("unknown axis 'zz' (xx or yy)"),
      std::string::npos);
  // A 3D packing from a file in a scene that did not say it is 3D: the way out is named.
  EXPECT_NE(error_of("initial: {from: p.dump}\nstages: [{steps: 10, strain: {zz: -0.01}}]\n")
                .find("a 3D scene says particles: {dimension: 3}"),
            std::string::npos);
  EXPECT_NE(error_of("stages: [{strain: {yy: -0.01}}]\n").find("a loading stage needs steps"),
            std::string::npos);
  EXPECT_NE(error_of("stages: [{steps: 50, strain: {yy: -0.1}, stress: {yy: 0.01}}]\n")
                .find("both strain- and stress-controlled"),
            std::string::npos);
  EXPECT_NE(error_of("stages: []\n").find("at least one stage"), std::string::npos);
  EXPECT_NE(error_of("stages: [{type: compaction, local_damping: 1.5}]\n")
                .find("scene.yaml:1:44: stage.local_damping must be a finite number in [0, 1)"),
            std::string::npos)
      << error_of("stages: [{type: compaction, local_damping: 1.5}]\n");
  EXPECT_NE(error_of("stages: [{type: compaction}]\noutput: {checkpoint_every: -5}\n")
                .find("output.checkpoint_every (0: none) must be an integer in [0, "),
            std::string::npos);
  EXPECT_NE(error_of("particles: {count: 0}\nstages: [{type: compaction}]\n")
                .find("particles.count must be an integer in [1, "),
            std::string::npos);
}

// Found by fuzz_scene_file: a mapping where a key belongs escaped as yaml-cpp's BadConversion.
TEST(Scene, AMappingWhereAKeyBelongsIsASceneError) {
  const std::string e = error_of("particles: {{count: 1}: 2}\nstages: [{type: compaction}]\n");
  EXPECT_NE(e.find("scene.yaml:1:13: a key in particles must be a scalar"), std::string::npos) << e;
  EXPECT_NE(error_of("stages:\n  - {name: b,  {xx: initial}, steps: 20}\n").find("scene.yaml:2:"),
            std::string::npos);
}

// Every number is checked where it enters, as finite and in range, naming line and column:
// NaN slipped through every `v < 0` test before (friction .nan ran as kt = 0), inf through
// `v > 0`, and a strain too fast for the neighbour list hung it.
TEST(Scene, EveryNumberIsFiniteAndInRangeAtLoadTime) {
  const std::string stage = "stages: [{type: compaction}]\n";
  for (const auto& [text, said] : std::vector<std::pair<std::string, std::string>>{
           {"material: {friction: .nan}\n" + stage,
            "scene.yaml:1:22: material.friction must be a finite number in [0, 100] (got nan)"},
           {"material: {local_damping: .nan}\n" + stage,
            "scene.yaml:1:27: material.local_damping must be a finite number in [0, 1) (got nan)"},
           {"material: {kn: .inf}\n" + stage,
            "scene.yaml:1:16: material.kn must be a finite number in (0, 1e+30] (got inf)"},
           {"stages: [{steps: 100, strain: {yy: .nan}}]\n",
            "scene.yaml:1:36: stage.strain must be a finite number in (-1, 100] (got nan)"},
           {"skin: 1e6\n" + stage,
            "scene.yaml:1:7: skin (x mean diameter) must be a finite number "
            "in (0, 10] (got 1e+06)"},
           {"stages: [{steps: 20, strain: {yy: -0.9}}]\n",
            "scene.yaml:1:35: stage.strain -0.9 in 20 steps is 0.115129 of (log) strain a step; "
            "at most 0.01: give the stage more steps"},
           {"output: {thermo_every: 1e300}\n" + stage,
            "scene.yaml:1:24: output.thermo_every must be an integer"},
           {"stages: [{type: compaction, mean_stress: -.inf}]\n",
            "stage.mean_stress must be a finite number in (0, 0.1] (got -inf)"},
       }) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(said), std::string::npos) << text << "\n-> " << e;
  }
}

// The paper's protocol in small: frictionless compaction to 5e-4 kn, then eps_yy = -0.01 at
// constant sigma_xx. The servo converges and holds; the strain is reached exactly; frames come
// with their rate pairs; two runs are identical.
TEST(Scene, CompactionThenBiaxialLoadingIn2D) {
  const SceneRun a = run(kScene2D);
  ASSERT_EQ(a.report.stages.size(), 2u);
  const StageReport& c = a.report.stages[0];
  EXPECT_TRUE(c.converged);
  EXPECT_NEAR(c.mean_stress, 5.0, 0.02 * 5.0);
  EXPECT_LT(c.unbalanced, 2e-3);
  EXPECT_GT(c.coordination, 3.0);
  EXPECT_GT(c.solid_fraction, 0.8);
  // Loading: sigma_xx held at its initial value, eps_yy reaches -0.01.
  const auto sxx = thermo_column(a.thermo, "stress_xx", "shear");
  const auto eyy = thermo_column(a.thermo, "strain_yy", "shear");
  // The target is sigma_xx as loading starts: the compacted state's, about 5 (isotropic).
  ASSERT_GT(sxx.size(), 10u);
  double mean = 0;
  for (double v : sxx) {
    EXPECT_NEAR(v, 5.0, 0.1 * 5.0);
    mean += v / static_cast<double>(sxx.size());
  }
  EXPECT_NEAR(mean, 5.0, 0.04 * 5.0);
  EXPECT_NEAR(eyy.back(), -0.01, 1e-6);
  const auto syy = thermo_column(a.thermo, "stress_yy", "shear");
  EXPECT_GT(syy.back(), 1.3 * sxx.back()) << "compression along y loads y";
  EXPECT_EQ(a.report.dangerous_builds, 0);
  // Frames, each with its rate pair 100 steps later: the compacted state (0) and its pair (1),
  // which is also where loading starts, so 1's pair (2); then 2000, 4000 and 6000 steps into
  // the loading (3, 5, 7) and their pairs.
  ASSERT_EQ(a.frames.size(), 9u);
  for (std::size_t k : {0u, 1u, 3u, 5u, 7u})
    EXPECT_EQ(a.frames[k + 1].info.step, a.frames[k].info.step + 100) << k;
  EXPECT_EQ(a.frames[7].info.step - a.frames[1].info.step, 6000);
  const Frame& f = a.frames.back();
  EXPECT_EQ(f.particles.rows(), 120u);
  ASSERT_TRUE(f.contacts);
  EXPECT_GT(f.contacts->rows(), 100u);
  ASSERT_TRUE(f.info.cell_velocity_gradient);
  EXPECT_LT((*f.info.cell_velocity_gradient)(1, 1), 0);
  // The system re-sorts its particles in space; every frame still lists them by increasing
  // id, and each contact names the rows of two touching particles (its image shift and its
  // force, i pushing j away, with them).
  for (const Frame& fr : a.frames) {
    const auto id = fr.particles.column("id").values<std::int64_t>();
    for (std::size_t k = 1; k < id.size(); ++k) ASSERT_LT(id[k - 1], id[k]);
    const auto x = fr.particles.column("position").values<double>();
    const auto rad = fr.particles.column("radius").values<double>();
    const auto ci = fr.contacts->column("i").values<std::int64_t>();
    const auto cj = fr.contacts->column("j").values<std::int64_t>();
    const auto sh = fr.contacts->column("shift").values<std::int32_t>();
    const auto cf = fr.contacts->column("force").values<double>();
    const Eigen::Matrix2d h = fr.info.cell.h().topLeftCorner<2, 2>();
    for (std::size_t q = 0; q < ci.size(); ++q) {
      const auto i = static_cast<std::size_t>(ci[q]), j = static_cast<std::size_t>(cj[q]);
      const Eigen::Vector2d l = Eigen::Vector2d(x[2 * j], x[2 * j + 1]) +
                                h * Eigen::Vector2d(sh[2 * q], sh[2 * q + 1]) -
                                Eigen::Vector2d(x[2 * i], x[2 * i + 1]);
      ASSERT_LT(l.norm(), rad[i] + rad[j]) << "frame " << fr.info.index << " contact " << q;
      ASSERT_GT(l.dot(Eigen::Vector2d(cf[2 * q], cf[2 * q + 1])), 0) << q;
    }
  }
  // Deterministic for a seed.
  const SceneRun b = run(kScene2D);
  EXPECT_EQ(a.thermo, b.thermo);
  const auto xa = a.frames.back().particles.column("position").values<double>();
  const auto xb = b.frames.back().particles.column("position").values<double>();
  EXPECT_TRUE(std::equal(xa.begin(), xa.end(), xb.begin(), xb.end()));
}

namespace {

/// 80 spheres compacted frictionless to `mean_stress` (x kn, or x E for Hertz) and then
/// compressed along z at constant lateral stresses.
SceneRun three_dimensional_scene(const std::string& material, const std::string& time_step,
                                 double mean_stress) {
  return run(R"(
particles: {count: 80, dimension: 3, seed: 11, solid_fraction: 0.3}
material: )" +
             material + "\n" + time_step + R"(
stages:
  - {name: compaction, type: compaction, friction: 0.0, mean_stress: )" +
             std::to_string(mean_stress) + R"(, tolerance: 0.03, unbalanced: 5.0e-3, steps: 300000}
  - {name: shear, strain: {zz: -0.01}, stress: {xx: initial, yy: initial}, steps: 3000}
output: {thermo_every: 100, frames_every: 1000, rate_interval: 50}
)");
}

}  // namespace

TEST(Scene, ThreeDimensionalScene) {
  const SceneRun a =
      three_dimensional_scene("{kn: 1.0e4, friction: 0.3, local_damping: 0.7}", "", 5.0e-4);
  EXPECT_TRUE(a.report.stages[0].converged);
  EXPECT_NEAR(a.report.stages[0].mean_stress, 5.0, 0.03 * 5.0);
  EXPECT_GT(a.report.stages[0].solid_fraction, 0.5);
  EXPECT_NEAR(thermo_column(a.thermo, "strain_zz", "shear").back(), -0.01, 1e-6);
  EXPECT_EQ(a.frames.back().info.dim, 3);
  EXPECT_EQ(a.frames.back().particles.column("angular_velocity").components(), 3);
}

// A Hertz-Mindlin scene (LIGGGHTS's law; time_step a fraction of the Rayleigh time): the
// stresses are in units of E, and the compaction reaches its 1e-4 E with the servo's gain
// from Hertz's tangent stiffness.
TEST(Scene, HertzSceneCompactsToItsStressInUnitsOfE) {
  const SceneRun a = three_dimensional_scene(
      "{model: hertz, youngs_modulus: 1.0e5, poisson_ratio: 0.3, restitution: 0.5, "
      "friction: 0.3, local_damping: 0.3}",
      "time_step: 0.2", 1.0e-4);
  EXPECT_TRUE(a.report.stages[0].converged);
  EXPECT_NEAR(a.report.stages[0].mean_stress, 10.0, 0.03 * 10.0);
  EXPECT_GT(a.report.stages[0].solid_fraction, 0.5);
  EXPECT_NEAR(thermo_column(a.thermo, "strain_zz", "shear").back(), -0.01, 1e-6);
}

// The Hertz model's keys are its own: a key of the other model is refused, not ignored.
TEST(Scene, HertzKeysAreCheckedAndNotMixedWithTheLinearModels) {
  const std::string stage = "stages: [{type: compaction}]\n";
  for (const auto& [text, said] : std::vector<std::pair<std::string, std::string>>{
           {"material: {model: herz}\n" + stage,
            "scene.yaml:1:19: material.model must be linear or hertz (got 'herz')"},
           {"material: {model: hertz}\n" + stage,
            "scene.yaml:1:11: material: the Hertz model needs youngs_modulus (E)"},
           {"material: {model: hertz, youngs_modulus: 1e5, kn: 10}\n" + stage,
            "scene.yaml:1:51: material.kn belongs to the linear model (material.model: linear)"},
           {"material: {youngs_modulus: 1e5}\n" + stage,
            "scene.yaml:1:28: material.youngs_modulus belongs to the Hertz model"},
           {"material: {model: hertz, youngs_modulus: 1e5, poisson_ratio: 0.6}\n" + stage,
            "material.poisson_ratio must be a finite number in (-1, 0.5] (got 0.6)"},
           {"material: {model: hertz, youngs_modulus: 1e5, restitution: 0}\n" + stage,
            "material.restitution must be a finite number in (0, 1] (got 0)"},
           {"material: {model: hertz, youngs_modulus: 1e5, tangential_damping: 0.2}\n" + stage,
            "material.tangential_damping (Hertz) must be true or false"},
       }) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(said), std::string::npos) << text << "\n-> " << e;
  }
}

// Density scaling (material.min_mass): every particle lighter than min_mass x the mean mass
// takes that mass, so each stage's critical step is the floor's: sqrt(m / kn) frictionless,
// sqrt(m / 3 kt) with friction (a disk's rolling, 1 + m r^2 / I = 3). The key is refused out
// of range and with Hertz, whose step masses do not set.
TEST(Scene, MinMassRaisesTheLightParticlesAndSetsEachStagesCriticalStep) {
  std::string text = kScene2D;
  text.replace(text.find("local_damping: 0.7}"), 19, "local_damping: 0.7, min_mass: 1.0}");
  const SceneRun r = run(text);
  ASSERT_FALSE(r.frames.empty());
  const auto radius = r.frames[0].particles.column("radius").values<double>();
  double mean = 0;
  std::int64_t lighter = 0;
  for (const double a : radius) mean += kPi * a * a / static_cast<double>(radius.size());
  for (const double a : radius) lighter += kPi * a * a < mean;
  EXPECT_NEAR(r.report.raised_mass, mean, 1e-12 * mean);
  EXPECT_EQ(r.report.masses_raised, lighter);
  EXPECT_GT(lighter, 0);
  EXPECT_LT(lighter, static_cast<std::int64_t>(radius.size()));
  ASSERT_EQ(r.report.stages.size(), 2u);
  EXPECT_NEAR(r.report.stages[0].critical_dt, std::sqrt(mean / 1e4), 1e-12);
  EXPECT_NEAR(r.report.stages[1].critical_dt, std::sqrt(mean / 3e4), 1e-12);
  EXPECT_TRUE(r.report.stages[0].converged);

  const std::string stage = "stages: [{type: compaction}]\n";
  for (const auto& [bad, said] : std::vector<std::pair<std::string, std::string>>{
           {"material: {min_mass: 0}\n" + stage,
            "scene.yaml:1:22: material.min_mass (x the mean particle mass) must be a finite "
            "number in (0, 100] (got 0)"},
           {"material: {min_mass: .nan}\n" + stage, "(got nan)"},
           {"material: {model: hertz, youngs_modulus: 1e5, min_mass: 1}\n" + stage,
            "scene.yaml:1:57: material.min_mass: the Hertz model's step is the Rayleigh time"},
       }) {
    const std::string e = error_of(bad);
    EXPECT_NE(e.find(said), std::string::npos) << bad << "\n-> " << e;
  }
}

// A stage's normal_damping overrides the material's for that stage only: dashpots in the shear
// alone leave the compaction bit for bit the undamped one's, and the material's dashpots
// switched off for the compaction give the same run bit for bit.
TEST(Scene, AStagesNormalDampingHoldsForThatStageOnly) {
  auto scene = [](const std::string& material, const std::string& compaction,
                  const std::string& shear) {
    std::string t = kScene2D;
    t.replace(t.find("local_damping: 0.7}"), 19, "local_damping: 0.7" + material + "}");
    t.replace(t.find("friction: 0.0,"), 14, "friction: 0.0," + compaction);
    t.replace(t.find("stress: {xx: initial},"), 22, "stress: {xx: initial}," + shear);
    return t;
  };
  const SceneRun plain = run(scene("", "", ""));
  const SceneRun shear_only = run(scene("", "", " normal_damping: 0.3,"));
  const SceneRun switched_off = run(scene(", normal_damping: 0.3", " normal_damping: 0.0,", ""));
  auto positions = [](const Frame& f) { return f.particles.column("position").values<double>(); };
  ASSERT_EQ(plain.frames.size(), shear_only.frames.size());
  ASSERT_EQ(shear_only.frames.size(), switched_off.frames.size());
  const auto p0 = positions(plain.frames[0]), s0 = positions(shear_only.frames[0]);
  EXPECT_TRUE(std::equal(p0.begin(), p0.end(), s0.begin(), s0.end())) << "the compaction";
  const auto pe = positions(plain.frames.back()), se = positions(shear_only.frames.back());
  EXPECT_FALSE(std::equal(pe.begin(), pe.end(), se.begin(), se.end())) << "the damped shear";
  for (std::size_t k = 0; k < shear_only.frames.size(); ++k) {
    const auto a = positions(shear_only.frames[k]), b = positions(switched_off.frames[k]);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "frame " << k;
  }
  EXPECT_EQ(shear_only.thermo, switched_off.thermo);
  EXPECT_NE(error_of("material: {model: hertz, youngs_modulus: 1e5}\n"
                     "stages: [{type: compaction, normal_damping: 0.3}]\n")
                .find("scene.yaml:2:45: stage.normal_damping is the linear model's"),
            std::string::npos);
  EXPECT_NE(error_of("stages: [{type: compaction, normal_damping: -1}]\n")
                .find("stage.normal_damping must be a finite number in [0, "),
            std::string::npos);
}

TEST(Scene, FireCompactionReachesTheTargetsInFewerStepsThanDamping) {
  // The same frictionless compaction of the quickstart's 1,000 disks to an unbalanced-force
  // ratio of 1e-3: with FIRE (no local damping) and with local damping 0.1, the examples'
  // setting, from three random starts (one start's count moves by 2x between realisations
  // of the same protocol; when written, FIRE 40,178 / 66,502 / 42,280 steps against 84,806 /
  // 187,066 / 46,964: 0.47 of damping's in all).
  auto scene = [](const std::string& relaxation, int seed) {
    return "particles: {count: 1000, dimension: 2, seed: " + std::to_string(seed) +
           ", solid_fraction: 0.4}\n"
           "material: {kn: 1.0e4, friction: 0.5, local_damping: 0.7}\n"
           "stages:\n  - {name: c, type: compaction, friction: 0.0, " +
           relaxation +
           " mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 1.0e-3, steps: 400000}\n"
           "output: {thermo_every: 1000, rate_interval: 0}\n";
  };
  std::int64_t fire_steps = 0, damped_steps = 0;
  for (int seed = 1; seed <= 3; ++seed) {
    const SceneRun fire = run(scene("relaxation: fire,", seed));
    const SceneRun damped = run(scene("local_damping: 0.1,", seed));
    for (const SceneRun* r : {&fire, &damped}) {
      const StageReport& c = r->report.stages.at(0);
      EXPECT_TRUE(c.converged);
      EXPECT_LT(c.unbalanced, 1e-3);
      EXPECT_NEAR(c.mean_stress, 5.0, 0.02 * 5.0);
      EXPECT_GT(c.solid_fraction, 0.8);
    }
    fire_steps += fire.report.stages[0].steps;
    damped_steps += damped.report.stages[0].steps;
    // Deterministic, as every stage.
    if (seed == 1) {
      EXPECT_EQ(run(scene("relaxation: fire,", seed)).thermo, fire.thermo);
    }
  }
  EXPECT_LT(fire_steps, damped_steps * 6 / 10)
      << "FIRE " << fire_steps << ", damping " << damped_steps;
}

TEST(Scene, FireIsACompactionsOrAQuasiStaticLoadingsAndExcludesLocalDamping) {
  EXPECT_NE(error_of("stages: [{steps: 10, relaxation: fire}]\n")
                .find("scene.yaml:1:34: stage.relaxation is a compaction's, or a quasi-static "
                      "loading's (with relax_every)"),
            std::string::npos)
      << error_of("stages: [{steps: 10, relaxation: fire}]\n");
  EXPECT_NE(error_of("stages: [{type: compaction, relaxation: fast}]\n")
                .find("stage.relaxation must be damping or fire (got 'fast')"),
            std::string::npos);
  EXPECT_NE(error_of("stages: [{type: compaction, relaxation: fire, local_damping: 0.1}]\n")
                .find("FIRE relaxes without local damping"),
            std::string::npos);
  EXPECT_NE(error_of("stages: [{type: compaction, fire_max_step: 0.5}]\n")
                .find("stage.fire_max_step needs relaxation: fire"),
            std::string::npos);
  EXPECT_NE(error_of("stages: [{type: compaction, relaxation: fire, fire_max_step: 1.5}]\n")
                .find("must be a finite number in (0, 1]"),
            std::string::npos);
}

TEST(Scene, AFireCompactionResumedFromItsCheckpointIsBitForBit) {
  // FIRE's step, mixing and count are part of the checkpoint: a run resumed from the last one
  // ends exactly where the uninterrupted run ended.
  const std::string text =
      "particles: {count: 300, dimension: 2, seed: 4, solid_fraction: 0.4}\n"
      "material: {kn: 1.0e4, friction: 0.5, local_damping: 0.7}\n"
      "stages:\n  - {name: c, type: compaction, friction: 0.0, relaxation: fire, mean_stress: "
      "5.0e-4, tolerance: 0.02, unbalanced: 1.0e-3, steps: 400000}\n"
      "output: {thermo_every: 1000, rate_interval: 0, checkpoint_every: 3000}\n";
  const Scene scene = parse_scene_text(text, "scene.yaml");
  const auto file = std::filesystem::temp_directory_path() /
                    ("granpipe_fire_checkpoint_" + std::to_string(::getpid()));
  CheckpointOptions ck;
  ck.file = file;
  ck.every = 3000;
  ck.scene_key = "fire";
  std::vector<Frame> whole, resumed;
  SimulationSinks sinks;
  sinks.frame = [&](const Frame& f) { whole.push_back(f); };
  const SimulationReport a = run_scene(scene, sinks, ck);
  ASSERT_GT(a.checkpoints, 1);
  ASSERT_TRUE(std::filesystem::exists(file));  // the last one, before the end
  sinks.frame = [&](const Frame& f) { resumed.push_back(f); };
  ck.resume = true;
  const SimulationReport b = run_scene(scene, sinks, ck);
  std::filesystem::remove(file);
  EXPECT_GT(b.resumed_from, 0);
  EXPECT_EQ(a.steps, b.steps);
  ASSERT_FALSE(whole.empty());
  ASSERT_FALSE(resumed.empty());
  const auto xa = whole.back().particles.column("position").values<double>();
  const auto xb = resumed.back().particles.column("position").values<double>();
  EXPECT_TRUE(std::equal(xa.begin(), xa.end(), xb.begin(), xb.end()));
}

namespace {

// The unbalanced-force ratio of a frame, from its tables: the mean net force on a particle
// over the mean contact force (System::unbalanced_force_ratio's definition).
double frame_unbalance(const Frame& f) {
  const auto net = f.particles.column("force").values<double>();
  const auto fc = f.contacts->column("force").values<double>();
  const int D = f.info.dim;
  auto mean_norm = [D](std::span<const double> v) {
    double sum = 0;
    for (std::size_t k = 0; k < v.size(); k += static_cast<std::size_t>(D)) {
      double q = 0;
      for (int a = 0; a < D; ++a)
        q += v[k + static_cast<std::size_t>(a)] * v[k + static_cast<std::size_t>(a)];
      sum += std::sqrt(q);
    }
    return sum / static_cast<double>(v.size() / static_cast<std::size_t>(D));
  };
  return mean_norm(net) / mean_norm(fc);
}

// 120 disks compacted by FIRE, then sheared quasi-statically: `loading` is the shear stage's
// extra keys.
std::string quasi_static_scene(const std::string& loading, const std::string& output = "") {
  return "particles: {count: 120, dimension: 2, seed: 7, solid_fraction: 0.4}\n"
         "material: {kn: 1.0e4, friction: 0.5, local_damping: 0.7}\n"
         "stages:\n"
         "  - {name: compaction, type: compaction, friction: 0.0, relaxation: fire, mean_stress: "
         "5.0e-4, tolerance: 0.02, unbalanced: 1.0e-4, steps: 300000}\n"
         "  - {name: shear, strain: {yy: -0.01}, stress: {xx: initial}, steps: 2000, " +
         loading +
         "}\n"
         "output: {thermo_every: 7, frames_every: 500, rate_interval: 50" +
         output + "}\n";
}

}  // namespace

TEST(Scene, AQuasiStaticLoadingTakesEveryFrameAndPairAtRest) {
  for (const std::string relaxation : {"damping", "fire"}) {
    SCOPED_TRACE(relaxation);
    const SceneRun r =
        run(quasi_static_scene("relax_every: 50, unbalanced: 1.0e-4, tolerance: "
                               "0.01, relaxation: " +
                               relaxation));
    const StageReport& g = r.report.stages.at(1);
    // Every increment of 50 loading steps ended in a relaxation, and every one came to rest.
    EXPECT_EQ(g.steps, 2000);
    EXPECT_EQ(g.relaxations, 2000 / 50);
    EXPECT_EQ(g.unrelaxed, 0);
    EXPECT_GT(g.relax_steps, 0);
    EXPECT_LT(g.relaxed_unbalanced_max, 1e-4);
    EXPECT_LE(g.relaxed_unbalanced_mean, g.relaxed_unbalanced_max);
    // The compaction's frame and pair (where the shear starts, so not repeated as its first
    // frame), then the shear's frames at 500, ..., 2000 loading steps, each with its pair 50
    // loading steps later (the first frame's too); all at rest, to the stage's ratio.
    ASSERT_EQ(r.frames.size(), 2u + 1 + 4 * 2);
    const Frame& start = r.frames[1];  // the compaction's pair: where the shear starts
    for (std::size_t k = 2; k < r.frames.size(); ++k) {
      SCOPED_TRACE(k);
      EXPECT_LT(frame_unbalance(r.frames[k]), 1e-4 * (1 + 1e-9));
    }
    // The strain is the loading's whatever the relaxations (and FIRE's varying step): the
    // last frame (before its pair) is at exactly eps_yy = -0.01, each frame at its share.
    const Frame& last = r.frames[9];
    const double h0 = start.info.cell.h()(1, 1);
    EXPECT_NEAR(last.info.cell.h()(1, 1) / h0 - 1, -0.01, 1e-12);
    const double mid = r.frames[5].info.cell.h()(1, 1) / h0 - 1;  // after 1000 loading steps
    EXPECT_NEAR(std::log1p(mid), 0.5 * std::log1p(-0.01), 1e-12);
    // The trajectory's clock counts loading only: each pair 50 steps and 50 nominal steps'
    // time after its frame, the last frame 2,000 after the shear's start, so a pipeline pairs
    // the frames by rate_interval and its rates are per loading time.
    const double dt = g.dt;
    for (std::size_t k = 1; k + 1 < r.frames.size(); k += 2) {
      EXPECT_EQ(r.frames[k + 1].info.step - r.frames[k].info.step, 50) << k;
      EXPECT_NEAR(r.frames[k + 1].info.time - r.frames[k].info.time, 50 * dt, 1e-7 * 50 * dt) << k;
    }
    EXPECT_EQ(last.info.step - start.info.step, 2000);
    EXPECT_NEAR(last.info.time - start.info.time, 2000 * dt, 1e-8 * 2000 * dt);
    EXPECT_GT(r.report.steps, r.frames.back().info.step + g.relax_steps - 1);
    // Each pair is one increment (50 loading steps) after its frame.
    const double pair = r.frames[6].info.cell.h()(1, 1) / r.frames[5].info.cell.h()(1, 1);
    EXPECT_NEAR(std::log(pair), std::log1p(-0.01) * 50 / 2000, 1e-12);
  }
}

TEST(Scene, AQuasiStaticLoadingIsQuieterThanTheDynamicOneAtTheSameLoadingSteps) {
  // The same shear, 2,000 loading steps, dynamic (local damping 0.7) and quasi-static (FIRE,
  // at rest every 50): the frames of the quasi-static one are at least ten times nearer
  // equilibrium.
  const SceneRun dynamic = run(quasi_static_scene(""));
  const SceneRun still =
      run(quasi_static_scene("relax_every: 50, unbalanced: 1.0e-4, relaxation: fire"));
  ASSERT_EQ(dynamic.frames.size(), still.frames.size());
  double worst_still = 0, mean_dynamic = 0;
  for (std::size_t k = 2; k < still.frames.size(); ++k) {
    worst_still = std::max(worst_still, frame_unbalance(still.frames[k]));
    mean_dynamic +=
        frame_unbalance(dynamic.frames[k]) / static_cast<double>(still.frames.size() - 2);
  }
  EXPECT_LT(10 * worst_still, mean_dynamic) << worst_still << " " << mean_dynamic;
}

TEST(Scene, QuasiStaticKeysAreALoadingsAndItsIncrementsDivideTheOutputsIntervals) {
  const std::string bad_rest = error_of("stages: [{type: compaction, relax_every: 10}]\n");
  EXPECT_NE(bad_rest.find("scene.yaml:1:42: stage.relax_every is a loading stage's"),
            std::string::npos)
      << bad_rest;
  for (const char* key : {"unbalanced: 1.0e-4", "tolerance: 0.01", "relax_limit: 100"}) {
    const std::string e = error_of(std::string("stages: [{steps: 10, ") + key + "}]\n");
    EXPECT_NE(e.find("is a compaction's, or a quasi-static loading's (with relax_every)"),
              std::string::npos)
        << e;
  }
  const std::string e = error_of(quasi_static_scene("relax_every: 30"));
  EXPECT_NE(e.find("stage.relax_every 30 must divide the stage's steps (2000), "
                   "output.frames_every (500) and output.rate_interval (50)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("scene.yaml:5:"), std::string::npos) << e;
  EXPECT_NE(error_of(quasi_static_scene("relax_every: 0")).find("must be an integer in [1,"),
            std::string::npos);
  EXPECT_EQ(error_of(quasi_static_scene("relax_every: 25, relax_limit: 10")), "");
}

TEST(Scene, AQuasiStaticLoadingHittingItsRelaxLimitSaysSo) {
  // Relaxations capped at 3 steps cannot reach 1e-6: each stops at the cap and is counted.
  const SceneRun r = run(
      quasi_static_scene("relax_every: 50, unbalanced: 1.0e-6, relax_limit: 3, relaxation: fire"));
  const StageReport& g = r.report.stages.at(1);
  EXPECT_EQ(g.relaxations, 40);
  EXPECT_EQ(g.unrelaxed, 40);
  EXPECT_EQ(g.relax_steps, 40 * 3);
  EXPECT_GT(g.relaxed_unbalanced_max, 1e-6);
}

TEST(Scene, AQuasiStaticLoadingKilledInARelaxationResumesBitForBit) {
  // Checkpoints every 7 steps; the run is stopped right after one that falls inside a
  // relaxation (two thermo rows 7 steps apart at one strain: no loading step between them),
  // and resumed from it: its frames after the checkpoint, and its report, are the whole run's.
  const std::string text = quasi_static_scene(
      "relax_every: 50, unbalanced: 1.0e-4, relaxation: fire", ", checkpoint_every: 7");
  const Scene scene = parse_scene_text(text, "scene.yaml");
  const auto file = std::filesystem::temp_directory_path() /
                    ("granpipe_quasi_static_checkpoint_" + std::to_string(::getpid()));
  CheckpointOptions ck;
  ck.file = file;
  ck.every = 7;
  ck.scene_key = "quasi-static";
  std::vector<Frame> whole;
  std::string thermo;
  SimulationSinks sinks;
  sinks.frame = [&](const Frame& f) { whole.push_back(f); };
  sinks.thermo = [&](const std::string& s) { thermo += s; };
  const SimulationReport a = run_scene(scene, sinks, ck);
  const auto strain = thermo_column(thermo, "strain_yy", "shear");
  const auto steps = thermo_column(thermo, "step", "shear");
  std::int64_t kill = -1;
  for (std::size_t k = 1; k + 1 < strain.size() && kill < 0; ++k)
    if (strain[k] == strain[k - 1] && strain[k] < -0.003 &&
        static_cast<std::int64_t>(steps[k]) - static_cast<std::int64_t>(steps[k - 1]) == 7)
      kill = static_cast<std::int64_t>(steps[k]);
  ASSERT_GT(kill, 0) << "no checkpoint inside a relaxation";
  // Killed: the checkpoint sink throws just before the checkpoint after `kill` (the thermo
  // row of a step comes before its checkpoint).
  std::vector<Frame> before;
  sinks.frame = [&](const Frame& f) { before.push_back(f); };
  std::int64_t row_step = 0;
  sinks.thermo = [&](const std::string& s) {
    if (std::isdigit(static_cast<unsigned char>(s[0]))) row_step = std::stoll(s);
  };
  sinks.checkpoint = [&]() -> std::uint64_t {
    if (row_step > kill) throw std::runtime_error("killed");
    return 0;
  };
  EXPECT_THROW(run_scene(scene, sinks, ck), std::runtime_error);
  sinks.checkpoint = nullptr;
  std::vector<Frame> after;
  std::int64_t frames_kept = -1;
  sinks.frame = [&](const Frame& f) { after.push_back(f); };
  sinks.resumed = [&](const ResumePoint& p) {
    EXPECT_EQ(p.step, kill);
    frames_kept = p.frames;
  };
  ck.resume = true;
  const SimulationReport b = run_scene(scene, sinks, ck);
  std::filesystem::remove(file);
  EXPECT_EQ(b.resumed_from, kill);
  EXPECT_EQ(a.steps, b.steps);
  ASSERT_GE(frames_kept, 0);
  ASSERT_EQ(static_cast<std::size_t>(frames_kept) + after.size(), whole.size());
  for (std::size_t k = 0; k < after.size(); ++k) {
    const auto xa = whole[static_cast<std::size_t>(frames_kept) + k]
                        .particles.column("position")
                        .values<double>();
    const auto xb = after[k].particles.column("position").values<double>();
    EXPECT_TRUE(std::equal(xa.begin(), xa.end(), xb.begin(), xb.end())) << k;
  }
  const StageReport &ga = a.stages.at(1), &gb = b.stages.at(1);
  EXPECT_EQ(ga.relaxations, gb.relaxations);
  EXPECT_EQ(ga.relax_steps, gb.relax_steps);
  EXPECT_EQ(ga.relaxed_unbalanced_mean, gb.relaxed_unbalanced_mean);
  EXPECT_EQ(ga.relaxed_unbalanced_max, gb.relaxed_unbalanced_max);
}
