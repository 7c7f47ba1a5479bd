// The run directory holds one writer, and no run overwrites its own input: two real granpipe
// processes into one directory, a trajectory that is an output's path, convert X X, and
// job counts out of range.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "shell.hpp"

namespace fs = std::filesystem;
using granpipe::test::sh;
using granpipe::test::spawn;

namespace {

const std::string kBin = std::string(GRANPIPE_BINARY_DIR) + "/granpipe";

/// A 200-disk trajectory of 7 frames in `dir`, and a pipeline over it whose probe node sleeps
/// `sleep_ms` a frame, writing into `out`.
fs::path pipeline(const fs::path& dir, const fs::path& traj, const fs::path& out, int sleep_ms) {
  const fs::path p = dir / "pipeline.yaml";
  std::ofstream(p) << "source: {format: h5md, path: " << traj.string() << "}\n"
                   << "plugin_path: [" << TESTKIT_DIR << "]\n"
                   << "nodes:\n  probe: {plugin: probe, params: {sleep_ms: " << sleep_ms
                   << "}}\noutput: {dir: " << out.string() << ", want: [probe]}\n";
  return p;
}

fs::path trajectory(const fs::path& at) {
  const auto r = sh(std::string(GRANPIPE_BINARY_DIR) + "/granpipe-pack -o " + at.string() +
                    " -n 200 --frames 6 --seed 5");
  EXPECT_EQ(r.code, 0) << r.out;
  return at;
}

int wait_for(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace

TEST(RunIntegrity, ASecondRunIntoTheSameDirectoryIsRefusedOrWaits) {
  const fs::path d = granpipe::test::scratch("run_integrity", "two_runs");
  const fs::path traj = trajectory(d / "t.h5");
  // 7 frames of 1.5 s: the second run has 10 s to start, under a sanitizer too.
  const fs::path slow = pipeline(d, traj, d / "out", 1500);
  const pid_t first = spawn({kBin, "run", "-q", "-j", "1", slow.string()});
  ASSERT_GT(first, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!fs::exists(d / "out/.partial") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto second = sh(kBin + " run -q " + slow.string());
  EXPECT_EQ(second.code, 2) << second.out;
  EXPECT_NE(second.out.find("is in use by another granpipe (pid " + std::to_string(first)),
            std::string::npos)
      << second.out;
  // With --wait another run into the same directory starts when the first is done, and both
  // end complete (the later one's results are the ones left).
  fs::create_directories(d / "fast");
  const auto waited =
      sh(kBin + " run -q --wait " + pipeline(d / "fast", traj, d / "out", 0).string());
  EXPECT_EQ(waited.code, 0) << waited.out;
  EXPECT_EQ(wait_for(first), 0);
  const auto check =
      sh("/usr/bin/python3 -c \"import h5py; f = h5py.File('" + (d / "out/results.h5").string() +
         "'); print(len(f['frames/position']), 'failures' in f)\"");
  EXPECT_EQ(check.out, "7 False\n") << check.out;
  // Two simulations into one folder: the second is refused while the first runs.
  const fs::path scene = fs::path(GRANPIPE_SOURCE_DIR) / "examples/quickstart/scene.yaml";
  const pid_t sim = spawn({kBin, "simulate", "-q", scene.string(), "--out", (d / "sim").string()});
  ASSERT_GT(sim, 0);
  while (!fs::exists(d / "sim/.granpipe.lock") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto again = sh(kBin + " simulate -q " + scene.string() + " --out " + (d / "sim").string());
  kill(sim, SIGKILL);
  wait_for(sim);
  EXPECT_EQ(again.code, 2) << again.out;
  EXPECT_NE(again.out.find("is in use by another granpipe"), std::string::npos) << again.out;
}

TEST(RunIntegrity, AnInputThatIsAnOutputIsRefusedBeforeTheFirstFrame) {
  const fs::path d = granpipe::test::scratch("run_integrity", "overwrite");
  // The trajectory is named results.h5 and the output directory is its folder; and a link
  // to it (another name, the same file) under series/.
  const fs::path traj = trajectory(d / "results.h5");
  const auto size = fs::file_size(traj);
  auto r = sh(kBin + " run -q " + pipeline(d, traj, d, 0).string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("is the output"), std::string::npos) << r.out;
  EXPECT_EQ(fs::file_size(traj), size) << "the input is untouched";
  fs::create_directories(d / "elsewhere/series");
  fs::create_hard_link(traj, d / "elsewhere/series/t.h5");
  r = sh(kBin + " run -q " + pipeline(d, d / "elsewhere/series/t.h5", d / "elsewhere", 0).string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("lies in"), std::string::npos) << r.out;
  // convert X X, and X to a hard link of X.
  r = sh(kBin + " convert " + traj.string() + " " + traj.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("is the input"), std::string::npos) << r.out;
  fs::create_hard_link(traj, d / "same.h5");
  r = sh(kBin + " convert " + traj.string() + " " + (d / "same.h5").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(fs::file_size(traj), size);
}

TEST(RunIntegrity, AJobCountOutOfRangeIsRefused) {
  const fs::path d = granpipe::test::scratch("run_integrity", "jobs");
  const fs::path p = pipeline(d, trajectory(d / "t.h5"), d / "out", 0);
  for (const char* j : {"100000", "1025", "-1"}) {
    const auto r = sh(kBin + " run -q -j " + std::string(j) + " " + p.string());
    EXPECT_EQ(r.code, 2) << j << ": " << r.out;
    EXPECT_FALSE(fs::exists(d / "out")) << "nothing was run";
  }
  EXPECT_EQ(sh(kBin + " run -q -j 2 " + p.string()).code, 0);
}

// --resume identifies a run by its inputs' content (a touch is no change) and by each node's
// plugin build (a rebuilt library is: its results would mix with the old build's).
TEST(RunIntegrity, ResumeSeesContentAndPluginBuildsNotMtimes) {
  const fs::path d = granpipe::test::scratch("run_integrity", "resume_id");
  const fs::path traj = trajectory(d / "t.h5");
  fs::create_directories(d / "plugins");
  fs::copy_file(fs::path(TESTKIT_DIR) / "granpipe_testkit.so", d / "plugins/granpipe_testkit.so");
  const fs::path p = d / "pipeline.yaml";
  std::ofstream(p) << "source: {format: h5md, path: " << traj.string() << "}\n"
                   << "plugin_path: [" << (d / "plugins").string() << "]\n"
                   << "nodes:\n  probe: {plugin: probe, params: {sleep_ms: 300}}\n"
                   << "output: {dir: " << (d / "out").string() << ", want: [probe]}\n";
  auto kill_midway = [&] {
    const pid_t pid = spawn({kBin, "run", "-q", "-j", "1", p.string()});
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    auto finished = [&] {
      int n = 0;
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(d / "out/.partial", ec))
        n += e.path().extension() == ".gpf";
      return n;
    };
    while (finished() < 2 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    kill(pid, SIGKILL);
    wait_for(pid);
  };
  kill_midway();
  ASSERT_EQ(sh("touch " + traj.string()).code, 0);
  auto r = sh(kBin + " run -v --resume " + p.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("already finished"), std::string::npos) << "a touch is no change: " << r.out;

  // Rebuilt as probe 0.2.0 with another output between the kill and the resume: the frames
  // 0.1.0 finished are computed again, so the series is 0.2.0's throughout, as the provenance
  // says.
  kill_midway();
  fs::copy_file(fs::path(TESTKIT_V2_DIR) / "granpipe_testkit.so", d / "plugins/granpipe_testkit.so",
                fs::copy_options::overwrite_existing);
  r = sh(kBin + " run -v --resume " + p.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("node 'probe' is computed again on"), std::string::npos) << r.out;
  const auto py =
      sh("/usr/bin/python3 -c \"import h5py; f = h5py.File('" + (d / "out/results.h5").string() +
         "'); print(list(f['nodes/probe/scalars/frame'][:]), "
         "f['provenance/nodes/probe'].attrs['version'].decode())\"");
  EXPECT_EQ(py.out, "[1000.0, 1001.0, 1002.0, 1003.0, 1004.0, 1005.0, 1006.0] 0.2.0\n") << py.out;
}

// A node that fails on a frame loses its result there and those of the nodes it feeds, and
// nothing else: every frame and every independent node is kept, /failures has a row per
// (node, frame), the exit is 5, and --resume computes only what failed.
TEST(RunIntegrity, AFailingNodeCostsOnlyItsOwnResults) {
  const fs::path d = granpipe::test::scratch("run_integrity", "node_failure");
  const fs::path traj = trajectory(d / "t.h5");
  const fs::path fault = d / "fault.present";
  std::ofstream(fault) << "";
  auto pipeline = [&](const fs::path& out, const std::string& fail_while) {
    const fs::path p = d / (out.filename().string() + ".yaml");
    std::ofstream(p) << "source: {format: h5md, path: " << traj.string() << "}\n"
                     << "plugin_path: [" << TESTKIT_DIR << "]\n"
                     << "nodes:\n"
                     << "  coordination: {plugin: coordination}\n"
                     << "  probe: {plugin: probe, params: {fail_at: 2, fail_while: '" << fail_while
                     << "'}}\n"
                     << "  echo: {plugin: echo, inputs: {in: probe.scalars}}\n"
                     << "output: {dir: " << out.string()
                     << ", want: [coordination, probe, echo]}\n";
    return p;
  };
  const fs::path p = pipeline(d / "out", fault.string());
  auto r = sh(kBin + " run -j 1 " + p.string());
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("node 'probe' (plugin 'probe') failed on frame 2"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("node 'echo' (plugin 'echo') failed on frame 2"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("comes from node 'probe', which failed on this frame"), std::string::npos)
      << r.out;
  auto show = [&](const fs::path& out) {
    return sh("/usr/bin/python3 -c \"import h5py, numpy; f = h5py.File('" +
              (out / "results.h5").string() +
              "'); print(list(f['frames/index'][:]));"
              "print(list(f['nodes/probe/scalars/frame'][:]), list(f['nodes/echo/out/value'][:]));"
              "print(int(numpy.isnan(f['nodes/coordination/scalars/n_mean'][:]).sum()));"
              "g = f.get('failures'); print([(int(i), n.decode()) for i, n in "
              "zip(g['index'][:], g['node'][:])] if g else None)\"")
        .out;
  };
  EXPECT_EQ(show(d / "out"),
            "[0, 1, 2, 3, 4, 5, 6]\n"
            "[0.0, 1.0, nan, 3.0, 4.0, 5.0, 6.0] [200.0, 200.0, nan, 200.0, 200.0, 200.0, 200.0]\n"
            "0\n"
            "[(2, 'probe'), (2, 'echo')]\n");

  // The fault goes away: --resume computes probe and echo on frame 2 only.
  fs::remove(fault);
  r = sh(kBin + " run -v -j 1 --resume " + p.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("6 of 7 frames already finished"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("node 'probe' is computed again on 1 finished frame(s)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("node 'echo' is computed again on 1 finished frame(s)"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("node 'coordination' is computed again"), std::string::npos) << r.out;
  const fs::path ref = d / "ref";
  ASSERT_EQ(sh(kBin + " run -q -j 1 " + pipeline(ref, (d / "no.such.file").string()).string()).code,
            0);
  EXPECT_EQ(show(d / "out"), show(ref));
  EXPECT_EQ(show(ref),
            "[0, 1, 2, 3, 4, 5, 6]\n"
            "[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0] "
            "[200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0]\n"
            "0\nNone\n");
}

// A NaN or negative radius, or a NaN contact force, in an H5MD input is refused where it
// enters, naming the file, the element, the frame and the particle (exit 3), as positions are.
TEST(RunIntegrity, BadNumbersInH5mdAreRefusedWhereTheyEnter) {
  const fs::path d = granpipe::test::scratch("run_integrity", "h5md_numbers");
  const fs::path good = trajectory(d / "good.h5");
  const fs::path p = d / "pipeline.yaml";
  for (const auto& [name, edit] :
       {std::pair<std::string, std::string>{"nan_radius",
                                            "f['particles/all/radius/value'][2, 5] = float('nan')"},
        {"negative_radius", "f['particles/all/radius/value'][2, 5] = -0.5"},
        {"nan_force", "f['connectivity/contacts_force/value'][2, 0, 0] = float('nan')"}}) {
    const fs::path t = d / (name + ".h5");
    fs::copy_file(good, t, fs::copy_options::overwrite_existing);
    const auto py = sh("/usr/bin/python3 -c \"import h5py; f = h5py.File('" + t.string() +
                       "', 'r+'); " + edit + "\"");
    ASSERT_EQ(py.code, 0) << py.out;
    std::ofstream(p) << "source: {format: h5md, path: " << t.string() << "}\n"
                     << "nodes:\n  stress: {plugin: particle_stress}\n"
                     << "output: {dir: " << (d / ("out_" + name)).string() << ", want: [stress]}\n";
    const auto r = sh(kBin + " run -q -j 1 " + p.string());
    EXPECT_EQ(r.code, 3) << name << ": " << r.out;
    EXPECT_NE(r.out.find(t.filename().string()), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(frame 2)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(name == "nan_force" ? "non-finite force" : "the radius of particle id"),
              std::string::npos)
        << r.out;
  }
}

// Outputs are checked against the frame and themselves before they are stored: a table or a
// column a row short fails that frame of that node (exit 5, naming both); NaN is counted and
// warned about once per column, and fails where the column is declared finite.
TEST(RunIntegrity, BrokenOutputsOfAThirdPartyPluginAreCaught) {
  const fs::path d = granpipe::test::scratch("run_integrity", "outputs");
  const fs::path traj = trajectory(d / "t.h5");
  auto run = [&](const std::string& fault) {
    const fs::path p = d / (fault + ".yaml");
    std::ofstream(p) << "source: {format: h5md, path: " << traj.string() << "}\n"
                     << "plugin_path: [" << TESTKIT_DIR << "]\n"
                     << "nodes:\n  m: {plugin: misbehave, params: {fault: " << fault << "}}\n"
                     << "output: {dir: " << (d / ("out_" + fault)).string() << ", want: [m]}\n";
    return sh(kBin + " run -j 1 " + p.string());
  };
  auto r = run("none");
  EXPECT_EQ(r.code, 0) << r.out;
  r = run("short_table");
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("node 'm' (plugin 'misbehave') failed on frame 0"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("has 199 rows; the frame has 200 particle rows"), std::string::npos)
      << r.out;
  r = run("short_column");
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("column 'value' has 199 rows"), std::string::npos) << r.out;
  r = run("nan");
  EXPECT_EQ(r.code, 0) << r.out;
  const std::string said = "NaN or inf in 1 column(s): particles.value (1 of 200)";
  EXPECT_NE(r.out.find(said), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find(said), r.out.rfind(said)) << "once per column: " << r.out;
  r = run("nan_in_finite");
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("NaN or inf in particles.strict (1 of 200), a column declared finite"),
            std::string::npos)
      << r.out;
}

// A run killed after results.h5 was assembled but before its products (figures, report, VTU)
// were made: --resume computes no frame, keeps results.h5 as it is, and makes the products.
TEST(RunIntegrity, ResumeAfterTheResultsRedoesOnlyTheProducts) {
  const fs::path d = granpipe::test::scratch("run_integrity", "products");
  const fs::path traj = trajectory(d / "t.h5");
  const fs::path p = d / "pipeline.yaml";
  std::ofstream(p) << "source: {format: h5md, path: " << traj.string() << "}\n"
                   << "nodes:\n  coordination: {plugin: coordination}\n"
                   << "output: {dir: " << (d / "out").string()
                   << ", want: [coordination], vtu: true}\n";
  ASSERT_EQ(sh(kBin + " run -q " + p.string()).code, 0);
  ASSERT_TRUE(fs::exists(d / "out/vtu"));
  const auto before = fs::last_write_time(d / "out/results.h5");
  fs::remove_all(d / "out/vtu");  // where the kill left it
  const auto r = sh(kBin + " run -v --resume " + p.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("is complete; only its products are made again"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("frames: 1/"), std::string::npos) << "no frame is computed: " << r.out;
  EXPECT_TRUE(fs::exists(d / "out/vtu"));
  EXPECT_EQ(fs::last_write_time(d / "out/results.h5"), before);
}

// A pipeline file of 200,000 nodes in one chain (9 MB) is validated: the pruning walk once
// recursed per node and overflowed the stack (SIGSEGV), and Kahn's loop sorted per node.
// Validation reaches the source (exit 3: its input does not exist).
TEST(RunIntegrity, AHugePipelineFileIsValidatedWithoutOverflowingTheStack) {
  const fs::path d = granpipe::test::scratch("run_integrity", "huge_pipeline");
  const fs::path p = d / "chain.yaml";
  const int n = 200000;
  {
    std::ofstream out(p);
    out << "source: {format: h5md, path: " << (d / "none.h5").string() << "}\n"
        << "plugin_path: [" << TESTKIT_DIR << "]\nnodes:\n  p: {plugin: probe}\n"
        << "  e0: {plugin: echo, inputs: {in: p.scalars}}\n";
    for (int k = 1; k < n; ++k)
      out << "  e" << k << ": {plugin: echo, inputs: {in: e" << k - 1 << ".out}}\n";
    out << "output: {dir: " << (d / "out").string() << ", want: [e" << n - 1 << "]}\n";
  }
  const auto r = sh(kBin + " run -q " + p.string());
  EXPECT_EQ(r.code, 3) << r.out.substr(0, 2000);
  EXPECT_NE(r.out.find("none.h5"), std::string::npos) << r.out.substr(0, 2000);
}

// A scene's numbers are checked before the run, and the run watches itself: a count whose run
// cannot fit is refused before anything is allocated (exit 2); an unstable time step without
// damping, which once ended with exit 0 and the kinetic energy grown 4e4-fold, stops with exit
// 5 naming the stage and step; a compaction that misses its targets is a warning.
TEST(RunIntegrity, ASceneIsValidatedAndARunThatBlowsUpStops) {
  const fs::path d = granpipe::test::scratch("run_integrity", "scene_checks");
  auto simulate = [&](const std::string& name, const std::string& text) {
    const fs::path scene = d / (name + ".yaml");
    std::ofstream(scene) << text;
    return sh(kBin + " simulate " + scene.string() + " --out " + (d / name).string());
  };
  auto r = simulate("huge", "particles: {count: 2000000000}\nstages: [{type: compaction}]\n");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("huge.yaml: the run needs about"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("MiB are available: use fewer particles or a smaller skin"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(d / "huge/trajectory.h5.partial")) << "refused before the first byte";

  r = simulate("nan", "material: {friction: .nan}\nstages: [{type: compaction}]\n");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("nan.yaml:1:22: material.friction must be a finite number"),
            std::string::npos)
      << r.out;

  r = simulate("blowup",
               "particles: {count: 400, dimension: 2, seed: 3}\n"
               "material: {kn: 1.0e4, friction: 0.5}\ntime_step: 1.0\nstages:\n"
               "  - {name: compaction, type: compaction, friction: 0.0, mean_stress: 5.0e-4,"
               " tolerance: 0.05, unbalanced: 2.0e-2, steps: 100000}\n");
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("blowup.yaml: stage 'compaction', step "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the integration blew up: a particle moved"), std::string::npos) << r.out;

  r = simulate("short",
               "particles: {count: 200, dimension: 2}\nmaterial: {kn: 1.0e4, local_damping: 0.7}\n"
               "stages:\n  - {name: compaction, type: compaction, steps: 10}\n");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("[warning] stage compaction did not reach its targets in 10 steps"),
            std::string::npos)
      << r.out;

  // Disks of one mass (min_mass 2.7 raises all 400) ring at 0.7 of the critical step without
  // blowing up: local damping holds them far out of balance. The run finishes and says so;
  // at 0.5 it is quiet.
  const auto ringing = [](double time_step) {
    return "particles: {count: 400, dimension: 2, seed: 3, solid_fraction: 0.4}\n"
           "material: {kn: 1.0e4, friction: 0.5, local_damping: 0.7, min_mass: 2.7}\n"
           "time_step: " +
           std::to_string(time_step) +
           "\nstages:\n"
           "  - {name: compaction, type: compaction, friction: 0.0, mean_stress: 1.0e-3,"
           " tolerance: 0.05, unbalanced: 1.0e-3, steps: 20000}\n"
           "  - {name: shear, strain: {yy: -0.002}, stress: {xx: initial}, steps: 4000}\n"
           "output: {thermo_every: 1000, frames_every: 4000, rate_interval: 10}\n";
  };
  r = simulate("ringing", ringing(0.7));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("[warning] stage shear ended at an unbalanced force ratio of "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("far from equilibrium: the time step may be unstable"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("density scaling (material.min_mass): 400 particle(s) given the mass"),
            std::string::npos)
      << r.out;
  r = simulate("quiet", ringing(0.5));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.find("[warning]"), std::string::npos) << r.out;
}

// The mean field is an input port like any other: by default the source's estimate (the
// deforming cell's L here), and a pipeline can wire another estimate in, which the DAG then
// runs first (it was read from FrameInfo, so the mean_field node fed nothing).
TEST(RunIntegrity, TheMeanFieldIsAnInputAPipelineCanReplace) {
  const fs::path d = granpipe::test::scratch("run_integrity", "mean_field_port");
  const fs::path traj = trajectory(d / "t.h5");
  auto run = [&](const std::string& name, const std::string& wiring) {
    const fs::path p = d / (name + ".yaml");
    std::ofstream(p) << "source: {format: h5md, path: " << traj.string() << "}\n"
                     << "plugin_path: [" << TESTKIT_DIR << "]\nnodes:\n"
                     << "  spin: {plugin: constant_field, params: {w: 0.125}}\n"
                     << "  mf: {plugin: mean_field" << wiring << "}\n"
                     << "output: {dir: " << (d / name).string() << ", want: [mf]}\n";
    const auto r = sh(kBin + " run -v -j 1 " + p.string());
    EXPECT_EQ(r.code, 0) << r.out;
    return sh("/usr/bin/python3 -c \"import h5py; f = h5py.File('" +
              (d / name / "results.h5").string() +
              "'); L = f['nodes/mf/scalars/L'][:]; print(L.shape[0], L[1].tolist())\"")
               .out +
           (r.out.find("node 'spin' is not needed") != std::string::npos ? "spin pruned" : "");
  };
  // Default: the cell's L of the 200-disk pack's second frame (a biaxial rate, no spin).
  const std::string by_default = run("default", "");
  EXPECT_NE(by_default.find("7 [0.00166"), std::string::npos) << by_default;  // L_xx = -L_yy
  EXPECT_EQ(by_default.find("0.125"), std::string::npos) << by_default;
  EXPECT_NE(by_default.find("spin pruned"), std::string::npos) << by_default;
  const std::string wired = run("wired", ", inputs: {mean_field: spin.field}");
  EXPECT_EQ(wired, "7 [0.0, -0.125, 0.125, 0.0]\n") << wired;  // row-major, not pruned
}
