// The plugin loader refuses each broken fixture with its own code, naming file and fix.
#include <gtest/gtest.h>

#include "granpipe/abi_layout.hpp"
#include "granpipe/version.hpp"
#include "measure_instance.hpp"
#include "plugin_loader.hpp"

using namespace granpipe;
using Code = PluginLoadError::Code;

namespace {
std::string faults(const std::string& dir) {
  return std::string(FAULTS_DIR) + "/" + dir;
}

/// The one refusal of loading `dirs`; asking for the fixture's id then throws it, with its code.
PluginLoadError refusal(const std::vector<std::filesystem::path>& dirs) {
  PluginRegistry r;
  r.load_directories(dirs);
  if (r.refused().size() != 1) {
    ADD_FAILURE() << "the loader accepted what it should refuse";
    return PluginLoadError(Code::kNotFound, "");
  }
  try {
    r.get("fault_dummy");
  } catch (const PluginLoadError& e) {
    EXPECT_EQ(e.code(), r.refused().front().code);
    EXPECT_NE(std::string(e.what()).find(r.refused().front().message), std::string::npos);
  }
  return PluginLoadError(r.refused().front().code, r.refused().front().message);
}
}  // namespace

TEST(LoaderTest, LoadsAGoodFixtureAndListsItsMeasure) {
  PluginRegistry r;
  r.load_directories({faults("good")});
  ASSERT_NE(r.find("fault_good"), nullptr);
  EXPECT_EQ(r.find("fault_good")->spec.version, "0.0.1");
}

TEST(LoaderTest, RefusesALibraryWithoutTheEntrySymbol) {
  const auto e = refusal({faults("missing_symbol")});
  EXPECT_EQ(e.code(), Code::kMissingSymbol);
  EXPECT_NE(std::string(e.what()).find("granpipe_fault_missing_symbol.so"), std::string::npos)
      << e.what();
  EXPECT_NE(std::string(e.what()).find("granpipe_plugin_entry_v1"), std::string::npos) << e.what();
}

TEST(LoaderTest, RefusesAnotherAbiMajorBySymbolAndByDescriptor) {
  auto e = refusal({faults("wrong_major_symbol")});
  EXPECT_EQ(e.code(), Code::kAbiMajorMismatch);
  EXPECT_NE(std::string(e.what()).find("ABI major 2"), std::string::npos) << e.what();
  e = refusal({faults("abi_major")});
  EXPECT_EQ(e.code(), Code::kAbiMajorMismatch);
  const std::string minor = std::to_string(GP_ABI_MINOR);
  EXPECT_NE(std::string(e.what()).find("plugin ABI 2." + minor + ", host ABI 1." + minor),
            std::string::npos)
      << e.what();
  EXPECT_NE(std::string(e.what()).find("fix: rebuild the plugin"), std::string::npos) << e.what();
}

TEST(LoaderTest, RefusesANewerMinor) {
  const auto e = refusal({faults("abi_minor_newer")});
  EXPECT_EQ(e.code(), Code::kAbiMinorNewer);
  const std::string newer = "plugin ABI 1." + std::to_string(GP_ABI_MINOR + 1) +
                            " is newer than host ABI 1." + std::to_string(GP_ABI_MINOR);
  EXPECT_NE(std::string(e.what()).find(newer), std::string::npos) << e.what();
}

TEST(LoaderTest, RefusesAStructLargerThanItKnows) {
  const auto e = refusal({faults("struct_too_large")});
  EXPECT_EQ(e.code(), Code::kStructTooLarge);
}

// A figure naming a column its table does not have would be drawn from nothing.
TEST(LoaderTest, RefusesAFigureOfAColumnTheMeasureDoesNotProduce) {
  const auto e = refusal({faults("bad_figure")});
  EXPECT_EQ(e.code(), Code::kBadDescriptor);
  const std::string what = e.what();
  EXPECT_NE(what.find("granpipe_fault_bad_figure.so"), std::string::npos) << what;
  EXPECT_NE(what.find("measure 'fault_dummy' declares a figure the report cannot draw: figure "
                      "'x_series' (series): column 'y' is not in output 'scalars'"),
            std::string::npos)
      << what;
}

TEST(LoaderTest, RefusesFigureDeclarationsThatDoNotParse) {
  const auto e = refusal({faults("bad_figure_text")});
  EXPECT_EQ(e.code(), Code::kBadDescriptor);
  EXPECT_NE(std::string(e.what()).find("measure 'fault_dummy': figure declarations, line 1: a "
                                       "figure has 7 tab-separated fields, this line has 4"),
            std::string::npos)
      << e.what();
}

// A plugin built for ABI 1.2 has a shorter measure entry: it loads, with no figures, and the
// host reads nothing past the entry's end.
TEST(LoaderTest, LoadsAMinorTwoEntryWithoutFigures) {
  PluginRegistry r;
  r.load_file(faults("minor2_entry") + "/granpipe_fault_minor2_entry.so");
  const PluginMeasure* m = r.find("fault_dummy");
  ASSERT_NE(m, nullptr);
  EXPECT_TRUE(m->spec.figures.empty());
}

// The declarations cross the ABI as text: what the host reads is what the measure declared.
TEST(LoaderTest, FigureDeclarationsRoundTripThroughTheirText) {
  std::vector<FigureSpec> f;
  std::vector<PolygonSpec> p;
  const std::vector<FigureSpec> in = {
      {"a", FigureKind::kCurve, "rho", {"par_mean", "neg_frac"}, "rho", "tab\there"},
      {"b", FigureKind::kCellMap, "cells", {"valence"}, "", ""}};
  std::vector<LabelSpec> l;
  parse_figure_text(
      figure_text(in, {{"cells", "vertices"}}, {{"scalars", "source", {"unknown", "a,b", "fit"}}}),
      f, p, &l);
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0].column, "source");
  EXPECT_EQ(l[0].labels, (std::vector<std::string>{"unknown", "a;b", "fit"}));
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].kind, FigureKind::kCurve);
  EXPECT_EQ(f[0].columns, (std::vector<std::string>{"par_mean", "neg_frac"}));
  EXPECT_EQ(f[0].x, "rho");
  EXPECT_EQ(f[0].title, "tab here");
  EXPECT_EQ(f[1].kind, FigureKind::kCellMap);
  EXPECT_TRUE(f[1].x.empty());
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].vertices, "vertices");
}

TEST(LoaderTest, RefusesABuildTagMismatchShowingBothTags) {
  const auto e = refusal({faults("build_tag")});
  EXPECT_EQ(e.code(), Code::kBuildTagMismatch);
  EXPECT_NE(std::string(e.what()).find("plugin build tag 'itanium/libc++"), std::string::npos)
      << e.what();
  EXPECT_NE(std::string(e.what()).find("host build tag 'itanium/libstdc++"), std::string::npos)
      << e.what();
}

// Built against SDK headers whose Table has one member more: it would load and crash the run.
TEST(LoaderTest, RefusesALayoutOfTheSdkTypesOtherThanTheHosts) {
  const auto e = refusal({faults("table_member")});
  EXPECT_EQ(e.code(), Code::kLayoutMismatch);
  const std::string what = e.what();
  EXPECT_NE(what.find("plugin Table " + std::to_string(sizeof(Table) + 8)), std::string::npos)
      << what;
  EXPECT_NE(what.find("; host Table " + std::to_string(sizeof(Table)) + "/"), std::string::npos)
      << what;
}

// Below 1.0 every minor release may change the SDK: a plugin tagged 0.9 is refused by 0.1.
TEST(LoaderTest, RefusesAnotherGranpipeMinorBelowOne) {
  const auto e = refusal({faults("granpipe_minor")});
  EXPECT_EQ(e.code(), Code::kBuildTagMismatch);
  const std::string want = "granpipe=" + std::to_string(GRANPIPE_VERSION_MAJOR) + "." +
                           std::to_string(GRANPIPE_VERSION_MINOR + 8) + "'";
  EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
}

TEST(LoaderTest, RefusesAFailingInitWithItsMessage) {
  const auto e = refusal({faults("init_fails")});
  EXPECT_EQ(e.code(), Code::kInitFailed);
  EXPECT_NE(std::string(e.what()).find("missing licence file"), std::string::npos) << e.what();
}

// One id in two libraries (a plugin in its build tree and installed): the first on the path
// wins, the other is shadowed (a warning), and nothing is refused.
TEST(LoaderTest, ADuplicateIdResolvesByPathOrder) {
  PluginRegistry r;
  r.load_directories({faults("duplicate")});
  EXPECT_TRUE(r.refused().empty());
  ASSERT_NE(r.find("dup_measure"), nullptr);
  EXPECT_EQ(r.find("dup_measure")->library->path.filename(), "granpipe_fault_duplicate_a.so");
  PluginRegistry later_first;
  later_first.load_directories({faults("good"), faults("duplicate")});
  EXPECT_EQ(later_first.find("dup_measure")->library->path.filename(),
            "granpipe_fault_duplicate_a.so");
}

// A refused library beside good ones costs nothing until an id no loaded library has is
// asked for: then the refusal is the error, with its code.
TEST(LoaderTest, ARefusalIsFatalOnlyToWhatNeedsIt) {
  PluginRegistry r;
  r.load_directories({faults("good"), faults("abi_major")});
  ASSERT_NE(r.find("fault_good"), nullptr);
  ASSERT_EQ(r.refused().size(), 1u);
  EXPECT_EQ(r.refused().front().code, Code::kAbiMajorMismatch);
  try {
    r.get("fault_dummy");
    FAIL();
  } catch (const PluginLoadError& e) {
    EXPECT_EQ(e.code(), Code::kAbiMajorMismatch);
    EXPECT_NE(std::string(e.what()).find("granpipe_fault_abi_major.so"), std::string::npos)
        << e.what();
  }
}

TEST(LoaderTest, MissingPluginNamesTheSearchPathAndTheNearestId) {
  PluginRegistry r;
  r.load_directories({std::string(GRANPIPE_BINARY_DIR) + "/plugins", "/nonexistent/dir"});
  try {
    r.get("coordinaton");
    FAIL();
  } catch (const PluginLoadError& e) {
    EXPECT_EQ(e.code(), Code::kNotFound);
    EXPECT_NE(std::string(e.what()).find("did you mean 'coordination'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir"), std::string::npos) << e.what();
  }
}

TEST(LoaderTest, ExceptionsInComputeBecomeStatusesNotCrashes) {
  PluginRegistry r;
  r.load_directories({TESTKIT_DIR});
  const PluginMeasure& probe = r.get("probe");
  ParamValues p;
  for (const auto& s : probe.spec.params) p.set(s.name, s.default_value);
  p.set("fail_at", std::int64_t{3});
  MeasureInstance inst(probe, p);
  Table particles(RowKind::kParticle, 2, 2);
  particles.add_values<std::int64_t>("id");
  InputTables in;
  in.set("particles", &particles);
  FrameInfo f;
  f.index = 3;
  OutputTables out;
  try {
    inst.compute(f, in, out);
    FAIL();
  } catch (const ComputeError& e) {
    EXPECT_NE(std::string(e.what()).find("failing on purpose at frame 3"), std::string::npos);
  }
  f.index = 4;
  inst.compute(f, in, out);
  EXPECT_DOUBLE_EQ(out.find("scalars")->column("particles").values<double>()[0], 2.0);
}

// A plugin's large buffers come from the host's one cache: the block of an output the host
// freed is the block the plugin's next output gets (with a cache per shared object, the host
// would keep it and the plugin map another: up to 512 MB kept per plugin).
TEST(LoaderTest, PluginsShareTheHostsCacheOfLargeBuffers) {
  PluginRegistry r;
  r.load_directories({TESTKIT_DIR});
  const PluginMeasure& filler = r.get("filler");
  ParamValues p;
  p.set("mb", std::int64_t{16});
  MeasureInstance inst(filler, p);
  const InputTables in;
  const FrameInfo f;
  OutputTables out;
  inst.compute(f, in, out);
  const void* first = out.find("bins")->column("value").values<double>().data();
  out = OutputTables();  // freed here, in the host
  inst.compute(f, in, out);
  EXPECT_EQ(out.find("bins")->column("value").values<double>().data(), first);
}
