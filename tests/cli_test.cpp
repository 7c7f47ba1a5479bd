// The granpipe binary end to end: exit codes, results, determinism, kill and resume.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "granpipe_io/h5md_reader.hpp"
#include "granpipe_io/hdf5_util.hpp"
#include "shell.hpp"

namespace fs = std::filesystem;
using namespace granpipe;

namespace {

const std::string kBin = std::string(GRANPIPE_BINARY_DIR) + "/granpipe";

using test::sh;
using test::spawn;

fs::path workdir(const std::string& name) {
  return test::scratch("granpipe_cli", name);
}

/// A small real trajectory (200 disks, 7 frames), made once by granpipe-pack.
const fs::path& trajectory() {
  static const fs::path p = [] {
    const fs::path t = workdir("traj") / "t.h5";
    const auto r = sh(std::string(GRANPIPE_BINARY_DIR) + "/granpipe-pack -o " + t.string() +
                      " -n 200 --frames 6 --seed 5");
    EXPECT_EQ(r.code, 0) << r.out;
    return t;
  }();
  return p;
}

fs::path write_pipeline(const fs::path& dir, const std::string& nodes, const std::string& want,
                        const std::string& extra = "") {
  const fs::path p = dir / "pipeline.yaml";
  std::ofstream(p) << "source: {format: h5md, path: " << trajectory().string() << "}\n"
                   << "plugin_path: [" << TESTKIT_DIR << "]\n"
                   << extra << "nodes:\n"
                   << nodes << "output: {dir: " << (dir / "out").string() << ", want: [" << want
                   << "]}\n";
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A CSV as text cells: its header and its rows (blank lines left out).
struct Csv {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  std::size_t col(const std::string& name) const {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
  }
  double at(std::size_t row, const std::string& name) const {
    return std::stod(rows.at(row).at(col(name)));
  }
};
Csv read_csv(const fs::path& p) {
  std::istringstream in(slurp(p));
  Csv csv;
  auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::istringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) out.push_back(c);
    return out;
  };
  std::string line;
  if (std::getline(in, line)) csv.head = cells(line);
  while (std::getline(in, line))
    if (!line.empty()) csv.rows.push_back(cells(line));
  return csv;
}

/// Every dataset under the given groups: path -> raw bytes.
std::map<std::string, std::string> datasets(const fs::path& file,
                                            const std::vector<std::string>& roots) {
  std::map<std::string, std::string> out;
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  for (const auto& root : roots) {
    if (H5Lexists(f, root.c_str(), H5P_DEFAULT) <= 0) continue;
    struct Ctx {
      hid_t f;
      std::string root;
      std::map<std::string, std::string>* out;
    } ctx{f, root, &out};
    H5Ovisit_by_name2(
        f, root.c_str(), H5_INDEX_NAME, H5_ITER_INC,
        [](hid_t, const char* name, const H5O_info_t* info, void* data) -> herr_t {
          auto* c = static_cast<Ctx*>(data);
          if (info->type != H5O_TYPE_DATASET) return 0;
          const std::string path = c->root + "/" + name;
          hid_t ds = H5Dopen2(c->f, path.c_str(), H5P_DEFAULT);
          hid_t type = H5Dget_type(ds);
          const hsize_t bytes = H5Dget_storage_size(ds);
          std::string buf(static_cast<size_t>(H5Sget_simple_extent_npoints(H5Dget_space(ds))) *
                              H5Tget_size(type),
                          '\0');
          // Variable-length strings (/failures' names) are read as pointers HDF5 allocates:
          // their text is not compared here, so they are not read (nothing to reclaim).
          if (!buf.empty() && H5Tis_variable_str(type) <= 0)
            H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
          (*c->out)[path] = buf;
          (void)bytes;
          H5Tclose(type);
          H5Dclose(ds);
          return 0;
        },
        &ctx, H5O_INFO_BASIC, H5P_DEFAULT);
  }
  H5Fclose(f);
  return out;
}

const char* kCoordination = "  coordination: {plugin: coordination}\n";

/// A dataset of `datasets(...)` as values of T.
template <class T>
std::vector<T> values(const std::map<std::string, std::string>& ds, const std::string& path) {
  const std::string& raw = ds.at(path);
  std::vector<T> v(raw.size() / sizeof(T));
  std::memcpy(v.data(), raw.data(), raw.size());
  return v;
}

}  // namespace

TEST(CliTest, RunsCoordinationAndItsNumbersMatchTheTrajectory) {
  const fs::path d = workdir("basic");
  const auto r = sh(kBin + " run " + write_pipeline(d, kCoordination, "coordination").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find((d / "out" / "results.h5").string()), std::string::npos)
      << r.out;  // where the results are
  ASSERT_TRUE(fs::exists(d / "out" / "results.h5"));
  EXPECT_FALSE(fs::exists(d / "out" / ".partial"));
  const std::string csv = slurp(d / "out" / "series" / "coordination.csv");
  std::istringstream lines(csv);
  std::string header;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("frame,step,time,n_mean,n_eff_mean,", 0), 0u) << header;
  // n_mean = 2 N_c / N, recomputed here from the trajectory itself.
  io::H5mdReader traj(trajectory().string());
  std::string line;
  int rows = 0;
  while (std::getline(lines, line)) {
    const Frame f = traj.read(rows, {});
    std::istringstream cells(line);
    std::string frame, step, time, n_mean;
    std::getline(cells, frame, ',');
    std::getline(cells, step, ',');
    std::getline(cells, time, ',');
    std::getline(cells, n_mean, ',');
    EXPECT_EQ(std::stoll(step), f.info.step);
    EXPECT_DOUBLE_EQ(std::stod(n_mean), 2.0 * f.contacts->rows() / f.particles.rows());
    ++rows;
  }
  EXPECT_EQ(rows, 7);
  const auto ds = datasets(d / "out" / "results.h5", {"/nodes", "/frames", "/provenance"});
  EXPECT_TRUE(ds.count("/nodes/coordination/particles/frame_00000000/n"));
  EXPECT_TRUE(ds.count("/nodes/coordination/scalars/n_eff_mean"));
  EXPECT_TRUE(ds.count("/provenance/pipeline"));
}

TEST(CliTest, TheSameBytesWhateverTheNumberOfJobs) {
  const fs::path d1 = workdir("j1"), d2 = workdir("j2");
  const std::string nodes = std::string(kCoordination) + "  probe: {plugin: probe}\n";
  ASSERT_EQ(
      sh(kBin + " run -q -j 1 " + write_pipeline(d1, nodes, "coordination, probe").string()).code,
      0);
  ASSERT_EQ(
      sh(kBin + " run -q -j 2 " + write_pipeline(d2, nodes, "coordination, probe").string()).code,
      0);
  EXPECT_EQ(slurp(d1 / "out/series/coordination.csv"), slurp(d2 / "out/series/coordination.csv"));
  const auto a = datasets(d1 / "out/results.h5", {"/nodes", "/frames"});
  const auto b = datasets(d2 / "out/results.h5", {"/nodes", "/frames"});
  EXPECT_GT(a.size(), 20u);
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(a.count("/nodes/probe/summary/total/particles"));
}

// A report profile is read before the first frame: a broken one costs no run.
TEST(CliTest, ABrokenReportProfileIsFoundBeforeTheRun) {
  const fs::path d = workdir("profile");
  std::ofstream(d / "profile.yaml")
      << "title: t\nfigures:\n  - {name: a, kind: pie, value: a.b.c}\n";
  const std::string p = d.string() + "/pipeline.yaml";
  write_pipeline(d, "  c: {plugin: coordination}\n", "c");
  std::string text = slurp(p);
  text.replace(text.rfind("]}"), 2, "], report: {profile: profile.yaml}}");
  std::ofstream(p) << text;
  const auto r = sh(kBin + " run " + p);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find((d / "profile.yaml").string() +
                       ":3:21: figures[0].kind: 'pie' is not one of series"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(d / "out"));
}

TEST(CliTest, ExitCodesScriptsCanRelyOn) {
  // 2: invalid pipeline, nothing run or written.
  const fs::path d = workdir("codes");
  auto r = sh(kBin + " run " + write_pipeline(d, "  c: {plugin: coordnation}\n", "c").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("did you mean 'coordination'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "out"));
  EXPECT_EQ(sh(kBin + " run").code, 2);
  EXPECT_EQ(sh(kBin + " frobnicate").code, 2);
  // 3: unreadable input.
  {
    const fs::path p = d / "missing.yaml";
    std::ofstream(p) << "source: {format: h5md, path: no_such_file.h5}\nnodes: {c: {plugin: "
                        "coordination}}\noutput: {dir: "
                     << (d / "o3").string() << ", want: c}\n";
    r = sh(kBin + " run " + p.string());
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("no_such_file.h5"), std::string::npos) << r.out;
  }
  // 4: the pipeline needs an id no loaded library has, and a library on the path was refused.
  // The same refused library costs a pipeline that does not need it only a warning.
  for (const std::string plugin : {"fault_dummy", "coordination"}) {
    const fs::path p = d / ("badplugin_" + plugin + ".yaml");
    std::ofstream(p) << "source: {format: h5md, path: " << trajectory().string()
                     << "}\nplugin_path: [" << FAULTS_DIR
                     << "/abi_major]\nnodes: {c: {plugin: " << plugin
                     << "}}\noutput: {dir: " << (d / ("o4" + plugin)).string() << ", want: c}\n";
    r = sh(kBin + " run " + p.string());
    EXPECT_EQ(r.code, plugin == "coordination" ? 0 : 4) << r.out;
    EXPECT_NE(r.out.find("abi-major-mismatch"), std::string::npos) << r.out;
    if (plugin != "coordination") {
      EXPECT_NE(r.out.find(p.string() + ":3:21: node 'c': plugin loader: no loaded library "
                                        "provides 'fault_dummy'"),
                std::string::npos)
          << r.out;
    }
  }
}

// The allocator policy (allocator_policy.hpp): set once, by one more exec of the same program,
// said under -v; a user's own hugetlb tunable is kept, GRANPIPE_ALLOCATOR=system turns it off.
TEST(CliTest, TheAllocatorPolicyIsSetOnceAndCanBeTurnedOff) {
  const std::string clean = "env -u GRANPIPE_ALLOCATOR -u GLIBC_TUNABLES ";
  const std::string run = " -v run /nonexistent/pipeline.yaml";  // logs the line, then fails
  auto said = [](const test::ShellResult& r) {
    const auto at = r.out.find("malloc: ");
    return at == std::string::npos ? std::string("(nothing)")
                                   : r.out.substr(at, r.out.find('\n', at) - at);
  };
  const auto tuned = sh(clean + kBin + run);
#if defined(__SANITIZE_ADDRESS__)
  // ASan's allocator answers mallopt with 0: the log says so rather than claim the thresholds.
  EXPECT_NE(said(tuned).find("refused the thresholds"), std::string::npos) << said(tuned);
#else
  EXPECT_NE(said(tuned).find("freed memory kept"), std::string::npos) << said(tuned);
#endif
  EXPECT_NE(said(tuned).find("GLIBC_TUNABLES=glibc.malloc.hugetlb=1"), std::string::npos)
      << said(tuned);
  // The exec keeps the exit code scripts rely on: the missing pipeline is still a usage error.
  EXPECT_EQ(tuned.code, sh("GRANPIPE_ALLOCATOR=system " + kBin + run).code);
  EXPECT_EQ(tuned.code, 2) << tuned.out;
  const auto theirs = sh(clean + "GLIBC_TUNABLES=glibc.malloc.arena_max=4 " + kBin + run);
  EXPECT_NE(said(theirs).find("GLIBC_TUNABLES=glibc.malloc.arena_max=4:glibc.malloc.hugetlb=1"),
            std::string::npos)
      << said(theirs);
  const auto kept = sh(clean + "GLIBC_TUNABLES=glibc.malloc.hugetlb=0 " + kBin + run);
  EXPECT_NE(said(kept).find("GLIBC_TUNABLES=glibc.malloc.hugetlb=0"), std::string::npos)
      << said(kept);
  const auto off = sh(clean + "GRANPIPE_ALLOCATOR=system " + kBin + run);
  EXPECT_EQ(said(off), "malloc: the system's defaults");
  // A mistyped opt-out is said once (not again after the exec) and is not taken for one.
  const auto typo = sh(clean + "GRANPIPE_ALLOCATOR=sytem " + kBin + run);
  const std::string warned = "GRANPIPE_ALLOCATOR=sytem: expected 'system'";
  ASSERT_NE(typo.out.find(warned), std::string::npos) << typo.out;
  EXPECT_EQ(typo.out.find(warned, typo.out.find(warned) + 1), std::string::npos) << typo.out;
  EXPECT_NE(said(typo).find("hugetlb=1"), std::string::npos) << said(typo);
  // Subcommands that read no frames do not start again: no tunable of ours.
  const auto quick = sh(clean + kBin + " -v plugins");
  ASSERT_EQ(quick.code, 0) << quick.out;
  EXPECT_EQ(said(quick).find("hugetlb"), std::string::npos) << said(quick);
}

// Discovery is not all-or-nothing: `plugins` lists what it refused with the code; a plugin both
// in two folders resolves by path order with a warning; `run --plugin-path` searches a folder
// before the pipeline's plugin_path.
// What a user mistypes gets a plain answer: a subcommand by its nearest name, -j by what it
// expects; `granpipe help run` is `granpipe run --help`.
TEST(CliTest, MistypedCommandsAreAnsweredPlainly) {
  auto r = sh(kBin + " runn x.yaml");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("unknown subcommand 'runn'; did you mean 'run'?"), std::string::npos)
      << r.out;
  r = sh(kBin + " frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("unknown subcommand 'frobnicate'"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("did you mean"), std::string::npos) << r.out;
  r = sh(kBin + " help run");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, sh(kBin + " run --help").out);
  r = sh(kBin + " help nope");
  EXPECT_EQ(r.code, 2);
  for (const char* j : {"abc", "99999999999999999999", "-3", "1025"}) {
    r = sh(kBin + " run x.yaml -j " + j);
    EXPECT_EQ(r.code, 2) << j;
    EXPECT_NE(r.out.find("expected a whole number from 0 to 1024, got '" + std::string(j) + "'"),
              std::string::npos)
        << r.out;
  }
  r = sh(kBin + " simulate x.yaml -j 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("expected a whole number from 1 to 256, got '0'"), std::string::npos)
      << r.out;
}

TEST(CliTest, PluginDiscoveryListsRefusalsAndResolvesDuplicatesByPathOrder) {
  auto r = sh(kBin + " plugins --plugin-path " + FAULTS_DIR + "/abi_major --plugin-path " +
              FAULTS_DIR + "/init_fails");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("coordination\t1.0.0\t"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("refused\tabi-major-mismatch\t" + std::string(FAULTS_DIR) +
                       "/abi_major/granpipe_fault_abi_major.so\t"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("refused\tinit-failed\t"), std::string::npos) << r.out;

  const fs::path d = workdir("duplicates");
  fs::create_directories(d / "first");
  fs::create_directories(d / "second");
  fs::copy_file(fs::path(TESTKIT_DIR) / "granpipe_testkit.so", d / "first/granpipe_testkit.so");
  fs::copy_file(fs::path(TESTKIT_V2_DIR) / "granpipe_testkit.so", d / "second/granpipe_testkit.so");
  r = sh(kBin + " describe probe --plugin-path " + (d / "second").string() + " --plugin-path " +
         (d / "first").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("probe 0.2.0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("measure 'probe' 0.1.0 of " + (d / "first/granpipe_testkit.so").string() +
                       " is shadowed by 0.2.0"),
            std::string::npos)
      << r.out;

  // run --plugin-path: the pipeline names no plugin_path; the folder comes from the flag.
  const fs::path p = d / "pipeline.yaml";
  std::ofstream(p) << "source: {format: h5md, path: " << trajectory().string()
                   << "}\nnodes: {probe: {plugin: probe}}\noutput: {dir: " << (d / "out").string()
                   << ", want: probe}\n";
  EXPECT_EQ(sh(kBin + " run -q " + p.string()).code, 2);
  r = sh(kBin + " run -q --plugin-path " + (d / "second").string() + " " + p.string());
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST(CliTest, ANodeFailingOnAFrameLosesOnlyThatResult) {
  const fs::path d = workdir("fail");
  const auto r =
      sh(kBin + " run -j 1 " +
         write_pipeline(d, "  probe: {plugin: probe, params: {fail_at: 4}}\n", "probe").string());
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("node 'probe' (plugin 'probe') failed on frame 4"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("failing on purpose at frame 4"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(d / "out/results.h5"));
  const auto ds = datasets(d / "out/results.h5", {"/frames", "/failures", "/nodes"});
  // Every frame is kept, the failed one too (its probe value is NaN), and /failures names it.
  EXPECT_EQ(values<std::int64_t>(ds, "/frames/index"),
            (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(values<std::int64_t>(ds, "/failures/index"), (std::vector<std::int64_t>{4}));
  const auto frame = values<double>(ds, "/nodes/probe/scalars/frame");
  ASSERT_EQ(frame.size(), 7u);
  EXPECT_TRUE(std::isnan(frame[4]));
  EXPECT_EQ(frame[5], 5.0);
  // The run's costs: in the log, and per frame in provenance/timings, the failed frame too.
  EXPECT_NE(r.out.find("time per frame (median of 7 frames): read "), std::string::npos) << r.out;
  const auto prov = datasets(d / "out/results.h5", {"/provenance/timings"});
  for (double t : values<double>(prov, "/provenance/timings/read_seconds")) EXPECT_GT(t, 0);
  const auto wrote = values<double>(prov, "/provenance/timings/write_seconds");
  ASSERT_EQ(wrote.size(), 7u);
  for (double t : wrote) EXPECT_TRUE(t > 0 && t < 60) << t;
  EXPECT_NE(r.out.find("frame records written in "), std::string::npos) << r.out;
  const auto seconds = values<double>(prov, "/provenance/timings/nodes/probe/seconds");
  ASSERT_EQ(seconds.size(), 7u);
  for (double t : seconds) EXPECT_TRUE(t > 0 && t < 60) << t;
  for (auto b : values<std::int64_t>(prov, "/provenance/timings/nodes/probe/peak_bytes"))
    EXPECT_GE(b, 0) << "-j 1 measures each node's peak";
  // --resume computes the failed result again; the fault is in the pipeline, so it fails again.
  const auto again =
      sh(kBin + " run -j 1 --resume " +
         write_pipeline(d, "  probe: {plugin: probe, params: {fail_at: 4}}\n", "probe").string());
  EXPECT_EQ(again.code, 5) << "same pipeline, same failure";
}

// With -j 1 each node's peak is measured by resetting the kernel's, which also resets what
// getrusage and /usr/bin/time report: the run keeps the process's own peak across the resets.
TEST(CliTest, TheProcessPeakSurvivesThePerNodeMeasurements) {
  const fs::path d = workdir("peak");
  // probe touches 256 MB and gives it back; echo, after it, resets the peak again.
  const auto r = sh(kBin + " run -j 1 " +
                    write_pipeline(d,
                                   "  probe: {plugin: probe, params: {hold_mb: 256}}\n"
                                   "  echo: {plugin: echo, inputs: {in: probe.scalars}}\n",
                                   "echo")
                        .string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto prov = datasets(d / "out/results.h5", {"/provenance/timings"});
  const auto probe = values<std::int64_t>(prov, "/provenance/timings/nodes/probe/peak_bytes");
  ASSERT_FALSE(probe.empty());
  for (auto b : probe) EXPECT_GE(b, 250ll << 20) << "the probe's own rise";
  io::H5Id f(H5Fopen((d / "out/results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  ASSERT_TRUE(f.valid());
  io::H5Id g(H5Oopen(f, "provenance", H5P_DEFAULT));
  ASSERT_TRUE(g.valid());
  const std::string peak = io::read_attr_string(g, "peak_resident_bytes");
  ASSERT_FALSE(peak.empty());
  EXPECT_GE(std::stoll(peak), 256ll << 20) << "the reset before echo must not hide the probe's";
  const auto at = r.out.find("peak resident memory of the process: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_GE(std::stod(r.out.substr(at + 37)), 256.0 * 1.048576) << r.out.substr(at, 80);
}

// The reader keeps one frame ahead of the workers, not more: with -j 1, frame 3 is read only
// once frame 2 is taken, i.e. after frame 1's result (a frame of 10⁶ disks is 350 MB).
TEST(CliTest, TheReaderReadsOneFrameAheadOfEachWorker) {
  const fs::path d = workdir("ahead");
  const auto r = sh(
      kBin + " -v run -j 1 " +
      write_pipeline(d, "  probe: {plugin: probe, params: {sleep_ms: 150}}\n", "probe").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto read3 = r.out.find("frame 3: read in "), done1 = r.out.find("frame 1 (step ");
  ASSERT_NE(read3, std::string::npos) << r.out;
  ASSERT_NE(done1, std::string::npos) << r.out;
  EXPECT_GT(read3, done1) << r.out;
}

// A frame runs the nodes nobody reads first and a node others read just before them
// (run_order.hpp), so that its outputs live beside fewer peaks: here `kept`, read by `echo`,
// runs after `alone` although the file names it first. -v lists the nodes as they ran.
TEST(CliTest, AFrameRunsTheNodesNobodyReadsFirst) {
  const fs::path d = workdir("order");
  const auto r = sh(kBin + " -v run -j 1 " +
                    write_pipeline(d,
                                   "  kept: {plugin: probe}\n"
                                   "  alone: {plugin: probe}\n"
                                   "  echo: {plugin: echo, inputs: {in: kept.scalars}}\n",
                                   "alone, echo")
                        .string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto line = r.out.find("frame 0 (step ");
  ASSERT_NE(line, std::string::npos) << r.out;
  const std::string frame0 = r.out.substr(line, r.out.find('\n', line) - line);
  const auto alone = frame0.find("; alone "), kept = frame0.find("; kept "),
             echo = frame0.find("; echo ");
  ASSERT_NE(alone, std::string::npos) << frame0;
  ASSERT_NE(kept, std::string::npos) << frame0;
  ASSERT_NE(echo, std::string::npos) << frame0;
  EXPECT_LT(alone, kept) << frame0;
  EXPECT_LT(kept, echo) << frame0;
  // The results are the file's nodes, whatever the order they ran in.
  const auto got = datasets(d / "out/results.h5", {"/nodes"});
  EXPECT_FALSE(values<double>(got, "/nodes/echo/out/value").empty());
  EXPECT_FALSE(values<double>(got, "/nodes/alone/scalars/frame").empty());
}

TEST(CliTest, AKilledRunResumesToTheSameResults) {
  const fs::path ref = workdir("ref"), d = workdir("kill");
  const std::string nodes =
      std::string(kCoordination) + "  probe: {plugin: probe, params: {sleep_ms: 300}}\n";
  ASSERT_EQ(
      sh(kBin + " run -q -j 1 " + write_pipeline(ref, nodes, "coordination, probe").string()).code,
      0);

  const std::string pipeline = write_pipeline(d, nodes, "coordination, probe").string();
  const pid_t pid = spawn({kBin, "run", "-q", "-j", "1", pipeline});
  ASSERT_GT(pid, 0);
  const fs::path partial = d / "out/.partial";
  auto finished = [&] {
    int n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(partial, ec)) n += e.path().extension() == ".gpf";
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (finished() < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "the run finished before it could be killed";
  const int kept = finished();
  EXPECT_GE(kept, 3);
  EXPECT_LT(kept, 7);
  EXPECT_FALSE(fs::exists(d / "out/results.h5")) << "no half-written results";

  const auto r = sh(kBin + " run -j 2 -v --resume " + pipeline);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("already finished"), std::string::npos) << r.out;
  // -v: each frame computed here, with each node's time (no peak: two workers share memory).
  EXPECT_NE(r.out.find("(step "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("; probe 3"), std::string::npos) << r.out;
  // The costs of the frames kept from the killed run (-j 1: with peaks) stay in results.h5
  // beside those computed on resume (-j 2: peak -1); the probe sleeps 300 ms on each.
  {
    const auto prov = datasets(d / "out/results.h5", {"/provenance/timings"});
    const auto seconds = values<double>(prov, "/provenance/timings/nodes/probe/seconds");
    const auto peaks = values<std::int64_t>(prov, "/provenance/timings/nodes/probe/peak_bytes");
    ASSERT_EQ(seconds.size(), 7u);
    int measured = 0;
    for (std::size_t k = 0; k < 7; ++k) {
      EXPECT_GE(seconds[k], 0.3) << k;
      measured += peaks[k] >= 0;
    }
    EXPECT_EQ(measured, kept);
  }
  EXPECT_EQ(slurp(ref / "out/series/coordination.csv"), slurp(d / "out/series/coordination.csv"));
  EXPECT_EQ(slurp(ref / "out/series/probe.csv"), slurp(d / "out/series/probe.csv"));
  EXPECT_TRUE(datasets(ref / "out/results.h5", {"/nodes", "/frames"}) ==
              datasets(d / "out/results.h5", {"/nodes", "/frames"}));

  // A resume after the pipeline changed is refused rather than mixing two runs.
  const fs::path d3 = workdir("changed");
  fs::create_directories(d3 / "out/.partial");
  std::ofstream(d3 / "out/.partial/run.id") << "something else\n";
  const auto c =
      sh(kBin + " run --resume " + write_pipeline(d3, kCoordination, "coordination").string());
  EXPECT_EQ(c.code, 2) << c.out;
  EXPECT_NE(c.out.find("belongs to another run"), std::string::npos) << c.out;
}

TEST(CliTest, PluginsDescribeInspectAndVersion) {
  auto r = sh(kBin + " plugins");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("coordination\t1.0.0\t"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("granpipe_coordination.so"), std::string::npos) << r.out;
  r = sh(kBin + " describe coordination");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("min_contacts  int, default 0 [contacts], range [0, 1000]"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("graph (edge table)"), std::string::npos) << r.out;
  r = sh(kBin + " describe probe --plugin-path " + TESTKIT_DIR);
  EXPECT_NE(r.out.find("summary outputs"), std::string::npos) << r.out;
  EXPECT_EQ(sh(kBin + " describe nosuch").code, 4);  // README: a plugin not found is 4
  // A library beside the plugins that is not one (not granpipe_*.so) is left alone.
  const fs::path with_helper = workdir("helper");
  fs::copy_file(fs::path(TESTKIT_DIR) / "granpipe_testkit.so", with_helper / "granpipe_testkit.so");
  std::ofstream(with_helper / "libhelper.so") << "not a plugin";
  r = sh(kBin + " describe probe --plugin-path " + with_helper.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(sh(kBin + " plugins --plugin-path " + with_helper.string()).code, 0);
  r = sh(kBin + " inspect " + trajectory().string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("frames: 7"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dimension: 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\t200\t"), std::string::npos) << r.out;
  r = sh(kBin + " --version");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("granpipe 0.1.0"), std::string::npos);
  EXPECT_EQ(sh(kBin + " run --help").code, 0);
}

// granpipe simulate writes a trajectory granpipe analyses: the DEM's own contacts and forces
// through the coordination plugin; a bad scene is a usage error naming its line.
TEST(CliTest, SimulateWritesATrajectoryThatRunAnalyses) {
  const fs::path d = workdir("simulate");
  std::ofstream(d / "scene.yaml")
      << "particles: {count: 80, dimension: 2, seed: 4, solid_fraction: 0.4}\n"
      << "material: {kn: 1.0e4, friction: 0.5, local_damping: 0.7}\n"
      << "stages:\n"
      << "  - {name: compaction, type: compaction, friction: 0.0, mean_stress: 5.0e-4,"
      << " tolerance: 0.05, unbalanced: 2.0e-2, steps: 300000}\n"
      << "  - {name: shear, strain: {yy: -0.005}, stress: {xx: initial}, steps: 1000}\n"
      << "output: {trajectory: t.h5, thermo: t.csv, frames_every: 500, rate_interval: 50}\n";
  auto r =
      sh(kBin + " -q simulate " + (d / "scene.yaml").string() + " --out " + (d / "o").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(d / "o/t.h5"));
  EXPECT_FALSE(fs::exists(d / "o/t.h5.partial"));
  EXPECT_EQ(slurp(d / "o/t.csv").rfind("step,stage,time,strain_xx,strain_yy,stress_xx", 0), 0u);
  io::H5mdReader h5((d / "o/t.h5").string());
  EXPECT_EQ(h5.info().frames, 7);  // compaction + pair, its pair, 500 + pair, 1000 + pair
  EXPECT_TRUE(h5.info().has_cell_velocity_gradient);
  std::ofstream(d / "p.yaml")
      << "source: {format: h5md, path: o/t.h5}\n"
      << "nodes: {coordination: {plugin: coordination}}\n"
      << "output: {dir: " << (d / "out").string()
      << ", want: [coordination], figures: [svg], report: {profile: "
      << (fs::path(GRANPIPE_SOURCE_DIR) / "examples/paper/report_profile.yaml").string() << "}}\n";
  r = sh(kBin + " run " + (d / "p.yaml").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string csv = slurp(d / "out/series/coordination.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 8);  // header + 7 frames
  // Figures from a pipeline of one measure with the paper's profile: the measure's own and
  // the one figure of the profile it allows, in the one format asked for; the others are
  // skipped, and the log and the report say why.
  EXPECT_TRUE(fs::exists(d / "out/figures/coordination_topology.svg"));
  EXPECT_TRUE(fs::exists(d / "out/figures/fig03_topology.svg"));
  EXPECT_FALSE(fs::exists(d / "out/figures/fig03_topology.png"));
  EXPECT_FALSE(fs::exists(d / "out/figures/fig01_stress_strain.svg"));
  EXPECT_NE(r.out.find("figure not drawn: Fig. 1: needs a node 'stress' (for "
                       "stress.scalars.contact_stress.yy)"),
            std::string::npos)
      << r.out;
  const std::string report = slurp(d / "out/report.html");
  EXPECT_NE(report.find("Not drawn: Fig. 9: needs a node 'deformation' (for "
                        "deformation.cells.filter_norm)"),
            std::string::npos);
  EXPECT_NE(report.find("<td>void cells</td><td>more than 7,500</td><td>—</td>"), std::string::npos)
      << "a number the run lacks is shown as missing, not as 0";
  // The Timings: the reading, the records' writing (7 frames each, no share of the nodes'
  // time) and the node.
  EXPECT_NE(report.find("<tr><td>(reading the frame)</td><td>7</td>"), std::string::npos);
  EXPECT_NE(report.find("<tr><td>(writing its record)</td><td>7</td>"), std::string::npos);
  EXPECT_NE(report.find("<tr><td>coordination</td><td>7</td>"), std::string::npos);

  // rates: finite_difference pairs each frame with its state 50 steps later: 4 of the 7
  // frames have one. The mean field is the cell's change over the pair: zero for the
  // compaction's held cell, the same constant compression for the three shear frames.
  std::ofstream(d / "fd.yaml") << "source: {format: h5md, path: o/t.h5, rates: finite_difference,"
                               << " rate_interval: 50}\n"
                               << "nodes: {mean_field: {plugin: mean_field}}\n"
                               << "output: {dir: " << (d / "fd").string()
                               << ", want: [mean_field]}\n";
  r = sh(kBin + " run -q " + (d / "fd.yaml").string());
  ASSERT_EQ(r.code, 0) << r.out;
  {
    const Csv fd = read_csv(d / "fd/series/mean_field.csv");
    const auto& table = fd.rows;
    const auto col = [&](const std::string& n) { return fd.col(n); };
    ASSERT_EQ(table.size(), 4u);
    for (const auto& row : table) {
      EXPECT_EQ(row.at(col("rates")), "finite_difference");  // an enumeration, by its label
      EXPECT_EQ(row.at(col("rate_steps")), "50");
    }
    EXPECT_NEAR(std::stod(table[0].at(col("L_yy"))), 0.0, 1e-12);  // h' h^-1 - I, rounded
    const double l22 = std::stod(table[1].at(col("L_yy")));
    EXPECT_LT(l22, 0.0);
    for (std::size_t k = 2; k < 4; ++k)
      EXPECT_NEAR(std::stod(table[k].at(col("L_yy"))), l22, 1e-9 * std::abs(l22));
  }

  // The quickstart's pipeline (every measure) on this trajectory: it must stay valid and run.
  std::string qs = slurp(fs::path(GRANPIPE_SOURCE_DIR) / "examples/quickstart/pipeline.yaml");
  const auto at = qs.find("path: trajectory.h5");
  ASSERT_NE(at, std::string::npos);
  qs.replace(at, std::string("path: trajectory.h5").size(), "path: o/t.h5");
  const auto dir = qs.find("dir: results/quickstart");
  ASSERT_NE(dir, std::string::npos);
  qs.replace(dir, std::string("dir: results/quickstart").size(), "dir: " + (d / "qs").string());
  // This trajectory's rate pairs are 50 steps apart, the quickstart's 100: its velocities
  // stand in for the finite differences here.
  const std::string rates = "  rates: finite_difference";
  const auto ra = qs.find(rates);
  ASSERT_NE(ra, std::string::npos);
  qs.replace(ra, rates.size(), "  rates: velocity         ");
  const std::string interval = "  rate_interval: 100";
  qs.replace(qs.find(interval), interval.size(), "  # rate_interval: 100");
  const std::string profile = "profile: ../paper/report_profile.yaml";
  const auto pr = qs.find(profile);
  ASSERT_NE(pr, std::string::npos);
  qs.replace(pr, profile.size(),
             "profile: " +
                 (fs::path(GRANPIPE_SOURCE_DIR) / "examples/paper/report_profile.yaml").string());
  // Without its third-party node: run.sh builds the template out of tree first, and
  // tests/out_of_tree_plugin.sh tests that node and its figures.
  for (const std::string cut : {"  forces: {plugin: contact_forces}\n", ", forces]"}) {
    const auto f = qs.find(cut);
    ASSERT_NE(f, std::string::npos) << cut;
    qs.replace(f, cut.size(), cut == ", forces]" ? "]" : "");
  }
  std::ofstream(d / "quickstart.yaml") << qs;
  r = sh(kBin + " run -q " + (d / "quickstart.yaml").string());
  ASSERT_EQ(r.code, 0) << r.out;
  // The first frame is isotropic (the compaction's held cell): every ratio to the mean field
  // is NaN there by definition. That is a line per node, not one per column (it was 185
  // lines on the quickstart).
  std::size_t nan_lines = 0;
  for (std::size_t at = r.out.find("NaN or inf in"); at != std::string::npos;
       at = r.out.find("NaN or inf in", at + 1))
    ++nan_lines;
  EXPECT_GE(nan_lines, 1u) << r.out;
  EXPECT_LE(nan_lines, 9u) << r.out;
  EXPECT_NE(r.out.find("more (-v lists each)"), std::string::npos) << r.out;
  for (const char* node : {"coordination", "mean_field", "fabric", "stress", "rotation",
                           "void_cells", "space_cells", "deformation", "motion"})
    EXPECT_TRUE(fs::exists(d / "qs/series" / (std::string(node) + ".csv"))) << node;
  // results.h5 describes itself: each dataset's declared unit and description, the names of
  // a vector's or tensor's components, and the frames' cell and strain.
  {
    io::H5Id f(H5Fopen((d / "qs/results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    ASSERT_TRUE(f.valid());
    auto attr = [&](const std::string& path, const std::string& name) {
      io::H5Id o(H5Oopen(f, path.c_str(), H5P_DEFAULT));
      return o.valid() ? io::read_attr_string(o, name) : std::string("(no " + path + ")");
    };
    EXPECT_EQ(attr("nodes/mean_field/scalars/L", "components"), "xx xy yx yy");
    EXPECT_EQ(attr("nodes/mean_field/scalars/L", "unit"), "1/time");
    // An enumeration is stored as its labels, with the codes they stand for.
    EXPECT_EQ(attr("nodes/mean_field/scalars/rates", "codes"),
              "0 none, 1 velocity, 2 finite_difference");
    EXPECT_EQ(attr("nodes/coordination/particles/frame_00000000/n", "unit"), "contacts");
    EXPECT_FALSE(attr("nodes/coordination/particles/frame_00000000/n", "description").empty());
    EXPECT_EQ(attr("frames/strain", "components").rfind("xx xy yx yy", 0), 0u);
    EXPECT_NE(attr("frames/cell", "description").find("edge vectors"), std::string::npos);
    // Every per-particle table has the particles' ids beside its columns.
    for (const char* t : {"coordination/particles", "fabric/particles", "stress/particles"})
      EXPECT_EQ(attr("nodes/" + std::string(t) + "/frame_00000003/id", "description"),
                "the particle's id in the trajectory")
          << t;
  }
  {
    const std::string csv = slurp(d / "qs/series/mean_field.csv");
    const std::string head = csv.substr(0, csv.find('\n'));
    EXPECT_NE(head.find(",L_xx,L_xy,L_yx,L_yy,"), std::string::npos) << head;
    EXPECT_NE(head.find(",area,strain_xx,strain_yy,strain_xy,log_strain_xx,"), std::string::npos)
        << head;
    EXPECT_EQ(head.find('['), std::string::npos) << "components by name, not [0..3]: " << head;
  }
  // Its output.figures: every figure type of the paper, as PNG and SVG, with its script.
  for (const char* fig :
       {"fig01_stress_strain", "fig03_topology", "fig04_fabric", "fig05_motion_strain",
        "fig06_motion_rho", "fig07_motion_theta", "fig08_ranked_cells", "fig09_microbands",
        "fig10_spins", "fig11_stress_strain_stats", "fig12_stress_histograms"}) {
    const fs::path base = d / "qs/figures" / fig;
    const std::string png = slurp(base.string() + ".png"), svg = slurp(base.string() + ".svg");
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << fig;
    EXPECT_GT(png.size(), 5000u) << fig;
    EXPECT_NE(svg.find("<svg"), std::string::npos) << fig;
    EXPECT_NE(svg.find("</svg>"), std::string::npos) << fig;
    EXPECT_TRUE(fs::exists(base.string() + ".gp")) << fig;
  }
  EXPECT_FALSE(fs::exists(d / "qs/figures.partial"));
  // The measures' declared figures, drawn by the one generic engine: each kind, the cell maps
  // both from the polygons' own node (void_cells) and through the pipeline's wiring
  // (deformation's cells are void_cells' cells).
  for (const char* fig :
       {"coordination_topology", "coordination_histogram", "coordination_map", "fabric_anisotropy",
        "fabric_alpha", "stress_conformity", "stress_p_par", "rotation_map", "void_cells_map",
        "void_cells_valence_hist", "deformation_filter_map", "deformation_ranked", "motion_rho",
        "motion_theta", "space_cells_laguerre", "mean_field_volumetric"}) {
    const fs::path base = d / "qs/figures" / fig;
    EXPECT_EQ(slurp(base.string() + ".png").substr(0, 4), std::string("\x89PNG", 4)) << fig;
    EXPECT_NE(slurp(base.string() + ".svg").find("</svg>"), std::string::npos) << fig;
  }
  {
    // A series' data are the node's column against the strain component that moved most:
    // coordination_topology's rows against coordination.csv's n_mean and strain columns.
    const Csv csv = read_csv(d / "qs/series/coordination.csv");
    ASSERT_FALSE(csv.rows.empty());
    const std::size_t last = csv.rows.size() - 1;
    const bool xx = std::abs(csv.at(last, "strain_xx")) > std::abs(csv.at(last, "strain_yy"));
    std::string line;
    std::istringstream gp(slurp(d / "qs/figures/coordination_topology.gp"));
    std::vector<std::pair<double, double>> data;
    bool in = false;
    while (std::getline(gp, line)) {
      if (line == "$p0 << EOD") {
        in = true;
      } else if (line == "EOD") {
        in = false;
      } else if (in) {
        std::istringstream xy(line);
        double x = 0, y = 0;
        xy >> x >> y;
        data.emplace_back(x, y);
      }
    }
    ASSERT_EQ(data.size(), csv.rows.size());
    for (std::size_t k = 0; k < csv.rows.size(); ++k) {
      EXPECT_DOUBLE_EQ(data[k].first, csv.at(k, xx ? "strain_xx" : "strain_yy")) << k;
      EXPECT_DOUBLE_EQ(data[k].second, csv.at(k, "n_mean")) << k;
    }
    EXPECT_NE(slurp(d / "qs/figures/coordination_topology.gp")
                  .find(xx ? "strain ε_{xx} since the first frame" : "strain ε_{yy} since"),
              std::string::npos);
  }
  {
    // A saved script redraws its figure from wherever its folder is, in either format.
    const fs::path moved = d / "moved_figures";
    fs::create_directories(moved);
    for (const char* stem : {"void_cells_map", "fig04_fabric"}) {
      fs::copy_file(d / "qs/figures" / (std::string(stem) + ".gp"),
                    moved / (std::string(stem) + ".gp"));
      for (const char* fmt : {"png", "svg"}) {
        const auto g = sh("cd " + moved.string() + " && gnuplot -e \"fmt='" + fmt + "'\" " + stem +
                          ".gp 2>&1");
        EXPECT_EQ(g.code, 0) << stem << " " << fmt << ": " << g.out;
        EXPECT_GT(fs::file_size(moved / (std::string(stem) + "." + fmt)), 1000u) << stem << fmt;
      }
    }
  }
  {
    // Fig. 1's numbers are Δσ22 / p0 from the stress node's assembly stress: the last row of
    // its data block against stress.csv (2D tensors flattened: [0] = σ11, [3] = σ22).
    std::istringstream rows(slurp(d / "qs/series/stress.csv"));
    std::string line;
    std::getline(rows, line);
    std::vector<std::string> head;
    std::istringstream hs(line);
    for (std::string c; std::getline(hs, c, ',');) head.push_back(c);
    const auto at = [&](const std::string& row, const std::string& name) {
      std::istringstream cs(row);
      std::string c;
      const auto k = std::find(head.begin(), head.end(), name) - head.begin();
      for (long q = 0; q <= k; ++q) std::getline(cs, c, ',');
      return std::stod(c);
    };
    std::string first, last;
    std::getline(rows, first);
    while (std::getline(rows, line))
      if (!line.empty()) last = line;
    const double p0 = (at(first, "contact_stress_xx") + at(first, "contact_stress_yy")) / 2;
    const double want = (at(last, "contact_stress_yy") - at(first, "contact_stress_yy")) / p0;
    std::istringstream gp(slurp(d / "qs/figures/fig01_stress_strain.gp"));
    std::string data_last;
    bool in = false;
    while (std::getline(gp, line)) {
      if (line == "$p0 << EOD")
        in = true;
      else if (line == "EOD")
        in = false;
      else if (in)
        data_last = line;
    }
    std::istringstream xy(data_last);
    double x = 0, y = 0;
    xy >> x >> y;
    EXPECT_NEAR(y, want, 1e-9 * std::abs(want)) << data_last;
    // The last frame is the final frame's rate pair, 50 steps after the 1,000 loading steps,
    // at the same rate: eps_yy = 0.995^(1050/1000) - 1 (the cell is held during the
    // compaction's pair, and (I + L dt)^n matches exp to O(L^2 dt) per step).
    EXPECT_NEAR(x, 1 - std::pow(0.995, 1.05), 1e-7) << data_last;
  }
  // output.vtu, read back by VTK's own reader (Debian's python3-vtk9): the last frame's
  // particles with their fields, its contacts as lines and its void cells as polygons.
  {
    std::ofstream(d / "read_vtu.py")
        << "import sys, vtk\n"
           "def grid(f):\n"
           "    r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(f); r.Update()\n"
           "    return r.GetOutput()\n"
           "p = grid(sys.argv[1]); c = grid(sys.argv[2]); v = grid(sys.argv[3])\n"
           "n = p.GetPointData().GetArray('coordination.n')\n"
           "rad = p.GetPointData().GetArray('radius')\n"
           "print(p.GetNumberOfPoints(), p.GetNumberOfCells(), c.GetNumberOfCells(),\n"
           "      v.GetNumberOfCells(), int(sum(n.GetValue(k) for k in "
           "range(n.GetNumberOfTuples()))),\n"
           "      repr(rad.GetValue(0)), v.GetCell(0).GetNumberOfPoints(),\n"
           "      v.GetCellData().GetArray('deformation.par') is not None,\n"
           "      p.GetPointData().GetArray('id').GetDataTypeAsString().replace(' ', '_'),\n"
           "      repr(p.GetFieldData().GetArray('cell').GetComponent(0, 0)),\n"
           "      repr(p.GetFieldData().GetArray('cell').GetComponent(0, 4)))\n";
    const std::int64_t last = 6;  // the 7 frames of o/t.h5
    char name[64];
    std::snprintf(name, sizeof name, "%08lld.vtu", static_cast<long long>(last));
    const fs::path vtu = d / "qs/vtu";
    r = sh("/usr/bin/python3 " + (d / "read_vtu.py").string() + " " +
           (vtu / ("particles_" + std::string(name))).string() + " " +
           (vtu / ("contacts_" + std::string(name))).string() + " " +
           (vtu / ("cells_void_cells_" + std::string(name))).string());
    ASSERT_EQ(r.code, 0) << r.out;
    const Frame f = h5.read(last, {});
    std::istringstream got(r.out);
    std::size_t points = 0, vertices = 0, lines = 0, polygons = 0, first_valence = 0;
    long n_sum = 0;
    std::string radius, has_par, id_type, h00, h11;
    got >> points >> vertices >> lines >> polygons >> n_sum >> radius >> first_valence >> has_par >>
        id_type >> h00 >> h11;
    // Binary (zlib-compressed appended data), ids as integers, the cell as field data.
    EXPECT_EQ(id_type, "long_long") << r.out;
    EXPECT_EQ(std::stod(h00), f.info.cell.h()(0, 0));
    EXPECT_EQ(std::stod(h11), f.info.cell.h()(1, 1));
    const std::string head = slurp(vtu / ("particles_" + std::string(name))).substr(0, 400);
    EXPECT_NE(head.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos) << head;
    EXPECT_NE(head.find("format=\"appended\""), std::string::npos) << head;
    EXPECT_EQ(points, 80u) << r.out;
    EXPECT_EQ(vertices, 80u);
    EXPECT_EQ(lines, f.contacts->rows());
    EXPECT_EQ(n_sum, 2 * static_cast<long>(f.contacts->rows()));  // every contact, both ends
    EXPECT_EQ(std::stod(radius), f.particles.column("radius").values<double>()[0]);
    // void_cells.csv: frame,step,time,cells,...; the last row is frame 6.
    std::istringstream vc(slurp(d / "qs/series/void_cells.csv"));
    std::string row, lastrow;
    while (std::getline(vc, row))
      if (!row.empty()) lastrow = row;
    std::istringstream cs(lastrow);
    std::string cell;
    for (int k = 0; k < 4; ++k) std::getline(cs, cell, ',');
    EXPECT_EQ(polygons, static_cast<std::size_t>(std::stod(cell))) << lastrow;
    EXPECT_GT(polygons, 0u);
    EXPECT_GE(first_valence, 3u);
    EXPECT_EQ(has_par, "True");
  }
  // report.html, opened in headless Chromium: every figure loads, and the comparison with the
  // paper is there.
  ASSERT_TRUE(fs::exists("/usr/bin/chromium")) << "Debian's chromium is needed (setup.sh)";
  r =
      sh("/usr/bin/chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
         "--disable-background-networking --disable-component-update --disable-sync "
         "--user-data-dir=" +
         (d / "chromium").string() + " --virtual-time-budget=10000 --dump-dom file://" +
         fs::absolute(d / "qs/report.html").string() + " 2>/dev/null");
  ASSERT_EQ(r.code, 0) << r.out;
  {
    // Every figure of the page loads: the paper's 11 and each measure's own.
    const std::string page = slurp(d / "qs/report.html");
    std::size_t images = 0;
    for (auto at = page.find("<img class=\"figure\""); at != std::string::npos;
         at = page.find("<img class=\"figure\"", at + 1))
      ++images;
    EXPECT_GE(images, 11u + 16u);
    const std::string loaded =
        "figures loaded: " + std::to_string(images) + " of " + std::to_string(images);
    EXPECT_NE(r.out.find(loaded), std::string::npos) << loaded << "\n" << r.out.substr(0, 2000);
  }
  EXPECT_NE(r.out.find("id=\"comparison\""), std::string::npos);
  EXPECT_NE(r.out.find("n̄_eff, attached particles"), std::string::npos);
  EXPECT_NE(r.out.find("0.7071 (1/√2)"), std::string::npos) << "the paper's Table 4, recomputed";

  std::ofstream(d / "bad.yaml")
      << "particles: {count: 10}\ntime_step: 2\nstages: [{type: compaction}]\n";
  r = sh(kBin + " simulate " + (d / "bad.yaml").string() + " --out " + (d / "o2").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("bad.yaml:2:12: time_step (a fraction of the critical step) must be a "
                       "finite number in (0, 1]"),
            std::string::npos)
      << r.out;
}

// granpipe simulate killed at a random moment resumes from its last checkpoint, and the
// trajectory and thermo equal an uninterrupted run's bit for bit (2 threads, as a real run).
TEST(CliTest, AKilledSimulationResumesBitForBit) {
  const fs::path d = workdir("simulate_kill");
  const std::string scene =
      "particles: {count: 120, dimension: 2, seed: 5, solid_fraction: 0.5}\n"
      "material: {kn: 1.0e4, friction: 0.5, local_damping: 0.7}\n"
      "threads: 2\n"
      "stages:\n"
      "  - {name: compaction, type: compaction, friction: 0.0, mean_stress: 5.0e-4,"
      " tolerance: 0.05, unbalanced: 2.0e-2, steps: 300000}\n"
      "  - {name: shear, strain: {yy: -0.005}, stress: {xx: initial}, steps: 4000}\n"
      "output: {trajectory: t.h5, thermo: t.csv, thermo_every: 100, frames_every: 500,"
      " rate_interval: 50, checkpoint_every: 300}\n";
  std::ofstream(d / "scene.yaml") << scene;
  const std::string yaml = (d / "scene.yaml").string();
  auto r = sh(kBin + " -q simulate " + yaml + " --out " + (d / "ref").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(d / "ref/t.h5.checkpoint")) << "a finished run leaves no checkpoint";
  EXPECT_FALSE(fs::exists(d / "ref/t.h5.parts"));

  // Killed once the shear stage has sealed a few segments (frames behind a checkpoint).
  const pid_t pid = spawn({kBin, "-q", "simulate", yaml, "--out", (d / "k").string()});
  ASSERT_GT(pid, 0);
  auto sealed = [&] {
    int n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d / "k/t.h5.parts", ec))
      n += e.path().extension() == ".h5";
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (sealed() < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "the run finished before it could be killed";
  EXPECT_FALSE(fs::exists(d / "k/t.h5")) << "no trajectory before the run is complete";
  ASSERT_TRUE(fs::exists(d / "k/t.h5.checkpoint"));

  r = sh(kBin + " simulate " + yaml + " --out " + (d / "k").string() + " --resume");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("resuming"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(d / "ref/t.csv"), slurp(d / "k/t.csv"));
  const std::vector<std::string> roots = {"/particles", "/connectivity", "/observables"};
  const auto ref = datasets(d / "ref/t.h5", roots), got = datasets(d / "k/t.h5", roots);
  EXPECT_GT(ref.size(), 20u);
  EXPECT_TRUE(ref == got) << "the resumed trajectory differs from the uninterrupted one";
  // The compaction's end and its pair (where the shear starts), that start's pair, and every
  // 500 of the 4,000 shear steps with its pair.
  EXPECT_EQ(io::H5mdReader((d / "k/t.h5").string()).info().frames, 2 + 1 + 2 * (4000 / 500));

  // Nothing left to resume; a checkpoint of another scene is refused.
  r = sh(kBin + " simulate " + yaml + " --out " + (d / "k").string() + " --resume");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no checkpoint to resume from"), std::string::npos) << r.out;
  std::ofstream(d / "k/t.h5.checkpoint") << "not a checkpoint";
  r = sh(kBin + " simulate " + yaml + " --out " + (d / "k").string() + " --resume");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("t.h5.checkpoint: byte 8 (header): a length of"), std::string::npos)
      << r.out;
}
