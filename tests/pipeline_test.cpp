// Pipeline files: every validation error names file, line and column, before any frame.
#include <gtest/gtest.h>

#include "pipeline_graph.hpp"

using namespace granpipe;

namespace {

const PluginRegistry& registry() {
  static PluginRegistry r = [] {
    PluginRegistry reg;
    reg.load_directories({std::string(GRANPIPE_BINARY_DIR) + "/plugins", TESTKIT_DIR});
    return reg;
  }();
  return r;
}

std::string error_of(const std::string& yaml, const io::SourceInfo* source = nullptr) {
  try {
    build_dag(parse_pipeline_text(yaml, "p.yaml"), registry(), source);
  } catch (const PipelineError& e) {
    return e.what();
  }
  return "";
}

const char* kHeader = "source: {format: h5md, path: t.h5}\n";

}  // namespace

TEST(PipelineTest, AValidPipelineBuildsInTopologicalOrderAndPrunes) {
  const std::string y = std::string(kHeader) +
                        "nodes:\n"
                        "  edges: {plugin: edge_count, inputs: {graph: coord}}\n"
                        "  coord: {plugin: coordination, params: {min_contacts: 3}}\n"
                        "  unused: {plugin: probe}\n"
                        "output: {dir: out, want: [edges]}\n";
  const Dag d = build_dag(parse_pipeline_text(y, "p.yaml"), registry(), nullptr);
  ASSERT_EQ(d.nodes.size(), 2u);
  EXPECT_EQ(d.nodes[0].name, "coord");
  EXPECT_EQ(d.nodes[1].name, "edges");
  EXPECT_EQ(d.nodes[1].inputs[0].output, "graph");  // the one output that fits an edge table
  EXPECT_EQ(d.pruned, (std::vector<std::string>{"unused"}));
  EXPECT_EQ(d.nodes[0].params.get_int("min_contacts"), 3);
  // Only the columns a needed node declares are read (coordination: ids, and positions for
  // its bootstrap's blocks).
  EXPECT_EQ(d.columns.particle_columns, (std::set<std::string>{"id", "position"}));
  EXPECT_TRUE(d.columns.contacts);
  EXPECT_FALSE(d.columns.all);
  EXPECT_TRUE(d.nodes[0].written_outputs.empty());
  EXPECT_EQ(d.nodes[1].written_outputs, (std::vector<std::string>{"scalars"}));
}

TEST(PipelineTest, DefaultsFillUndeclaredParameters) {
  const Dag d =
      build_dag(parse_pipeline_text(std::string(kHeader) +
                                        "nodes: {p: {plugin: probe}}\noutput: {dir: o, want: p}\n",
                                    "p.yaml"),
                registry(), nullptr);
  EXPECT_EQ(d.nodes[0].params.get_int("fail_at"), -1);
  EXPECT_DOUBLE_EQ(d.nodes[0].params.get_float("scale"), 1.0);
  EXPECT_EQ(d.nodes[0].params.get_string("label"), "a");
}

TEST(PipelineTest, SyntaxAndUnknownKeys) {
  EXPECT_NE(error_of("source: [unclosed\n").find("p.yaml:"), std::string::npos);
  EXPECT_NE(error_of("source: [unclosed\n").find("YAML syntax error"), std::string::npos);
  const std::string e = error_of(std::string(kHeader) + "nodes: {}\noutpt: {dir: o, want: x}\n");
  EXPECT_NE(e.find("p.yaml:3:1: unknown key 'outpt'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'output'"), std::string::npos) << e;
  const std::string n =
      error_of(std::string(kHeader) +
               "nodes:\n  c: {plugin: coordination, parms: {}}\noutput: {dir: o, want: c}\n");
  EXPECT_NE(n.find("p.yaml:3:29: unknown key 'parms' in node 'c'"), std::string::npos) << n;
  EXPECT_NE(
      error_of("nodes: {}\noutput: {dir: o, want: x}\n").find("missing required key 'source'"),
      std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader) +
                     "nodes: {c: {plugin: coordination}}\noutput: {dir: o, want: []}\n")
                .find("output.want is empty"),
            std::string::npos);
}

TEST(PipelineTest, FiguresTakeTrueFalseOrAListOfFormats) {
  auto spec = [](const std::string& figures) {
    return parse_pipeline_text(std::string(kHeader) +
                                   "nodes: {c: {plugin: coordination}}\noutput: {dir: o, want: c,"
                                   " figures: " +
                                   figures + "}\n",
                               "p.yaml");
  };
  EXPECT_EQ(spec("true").output.figures, (std::vector<std::string>{"png", "svg"}));
  EXPECT_TRUE(spec("false").output.figures.empty());
  EXPECT_EQ(spec("[svg]").output.figures, (std::vector<std::string>{"svg"}));
  EXPECT_EQ(spec("png").output.figures, (std::vector<std::string>{"png"}));
  const std::string e = error_of(std::string(kHeader) +
                                 "nodes: {c: {plugin: coordination}}\noutput: {dir: o, want: c,"
                                 " figures: [png, jpg]}\n");
  EXPECT_NE(e.find("p.yaml:3:42: output.figures: unknown format 'jpg' (png or svg)"),
            std::string::npos)
      << e;
}

TEST(PipelineTest, UnknownPluginSuggestsTheNearestName) {
  const std::string e = error_of(
      std::string(kHeader) + "nodes:\n  c:\n    plugin: coordnation\noutput: {dir: o, want: c}\n");
  EXPECT_NE(
      e.find("p.yaml:4:13: node 'c': unknown plugin 'coordnation' (did you mean 'coordination'?)"),
      std::string::npos)
      << e;
}

TEST(PipelineTest, ParametersAreCheckedByNameTypeAndRange) {
  auto with = [](const std::string& params) {
    return error_of(std::string(kHeader) + "nodes:\n  c:\n    plugin: coordination\n    params: {" +
                    params + "}\noutput: {dir: o, want: c}\n");
  };
  std::string e = with("min_contact: 2");
  EXPECT_NE(e.find("p.yaml:5:14: node 'c': plugin 'coordination' has no parameter 'min_contact' "
                   "(did you mean 'min_contacts'?)"),
            std::string::npos)
      << e;
  e = with("min_contacts: 2.5");
  EXPECT_NE(e.find("parameter 'min_contacts' must be an integer (got '2.5')"), std::string::npos)
      << e;
  EXPECT_NE(e.find("p.yaml:5:28"), std::string::npos) << e;
  e = with("min_contacts: -1");
  EXPECT_NE(e.find("must be >= 0 (got -1)"), std::string::npos) << e;
  e = with("min_contacts: [2]");
  EXPECT_NE(e.find("must be a single int value"), std::string::npos) << e;
  e = error_of(std::string(kHeader) +
               "nodes: {p: {plugin: probe, params: {label: c}}}\noutput: {dir: o, want: p}\n");
  EXPECT_NE(e.find("must be one of a, b (got c)"), std::string::npos) << e;
  // Found by fuzz_pipeline_file: an integer beyond 64 bits escaped as std::out_of_range.
  e = with("min_contacts: 99999999999999999999");
  EXPECT_NE(e.find("must be an integer within 64 bits (got '99999999999999999999')"),
            std::string::npos)
      << e;
}

// Found by fuzz_pipeline_file: a mapping where a key belongs escaped as yaml-cpp's
// BadConversion (std::terminate in the fuzzer; exit 3 without a place in granpipe run).
TEST(PipelineTest, AMappingWhereAKeyBelongsIsAPipelineError) {
  std::string e =
      error_of(std::string(kHeader) + "nodes: {{a: b}: c}\noutput: {dir: o, want: c}\n");
  EXPECT_NE(e.find("p.yaml:2:9: a key in nodes must be a scalar"), std::string::npos) << e;
  e = error_of(
      std::string(kHeader) +
      "nodes:\n  c: {plugin: coordination, params: {{x: 1}: 2}}\noutput: {dir: o, want: c}\n");
  EXPECT_NE(e.find("p.yaml:3:"), std::string::npos) << e;
}

TEST(PipelineTest, InputsMustNameExistingNodesAndFittingOutputs) {
  std::string e = error_of(std::string(kHeader) +
                           "nodes:\n  e: {plugin: edge_count, inputs: {graph: cord}}\n"
                           "  coord: {plugin: coordination}\noutput: {dir: o, want: e}\n");
  EXPECT_NE(e.find("input 'graph' names node 'cord', which does not exist (did you mean 'coord'?)"),
            std::string::npos)
      << e;
  e = error_of(std::string(kHeader) +
               "nodes:\n  e: {plugin: edge_count, inputs: {graph: coord.grap}}\n"
               "  coord: {plugin: coordination}\noutput: {dir: o, want: e}\n");
  EXPECT_NE(e.find("node 'coord' has no output 'grap' (did you mean 'graph'?)"), std::string::npos)
      << e;
  e = error_of(std::string(kHeader) +
               "nodes:\n  e: {plugin: edge_count, inputs: {graph: coord.particles}}\n"
               "  coord: {plugin: coordination}\noutput: {dir: o, want: e}\n");
  EXPECT_NE(e.find("schema mismatch: expects a edge table, got a particle table"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("p.yaml:3:"), std::string::npos) << e;
  e = error_of(std::string(kHeader) +
               "nodes:\n  e: {plugin: edge_count}\noutput: {dir: o, want: e}\n");
  EXPECT_NE(e.find("input 'graph' of plugin 'edge_count' is not connected"), std::string::npos)
      << e;
  e = error_of(std::string(kHeader) +
               "nodes:\n  e: {plugin: edge_count, inputs: {grph: x}}\noutput: {dir: o, want: e}\n");
  EXPECT_NE(e.find("has no input 'grph' (did you mean 'graph'?)"), std::string::npos) << e;
  e = error_of(std::string(kHeader) +
               "nodes:\n  c: {plugin: coordination}\noutput: {dir: o, want: [c.graf]}\n");
  EXPECT_NE(e.find("output.want: node 'c' has no output 'graf'"), std::string::npos) << e;
  e = error_of(std::string(kHeader) +
               "nodes:\n  c: {plugin: coordination}\noutput: {dir: o, want: [d]}\n");
  EXPECT_NE(e.find("output.want names node 'd', which does not exist"), std::string::npos) << e;
}

TEST(PipelineTest, ACycleIsReportedAsItsNodes) {
  const std::string e =
      error_of(std::string(kHeader) +
               "nodes:\n  a: {plugin: echo, inputs: {in: b}}\n"
               "  b: {plugin: echo, inputs: {in: c}}\n"
               "  c: {plugin: echo, inputs: {in: a}}\noutput: {dir: o, want: a}\n");
  EXPECT_NE(e.find("the nodes form a cycle: "), std::string::npos) << e;
  for (const char* n : {"a", "b", "c"})
    EXPECT_NE(e.find(std::string(n) + " -> "), std::string::npos) << e;
}

TEST(PipelineTest, SourceColumnsAreCheckedBeforeFrameOne) {
  io::SourceInfo info;
  info.path = "t.h5";
  info.particle_columns = {{"id", DType::kInt64, Shape::kScalar},
                           {"position", DType::kFloat64, Shape::kVector}};
  info.has_contacts = false;
  const std::string e =
      error_of(std::string(kHeader) +
                   "nodes:\n  coord: {plugin: coordination}\noutput: {dir: o, want: coord}\n",
               &info);
  EXPECT_NE(e.find("node 'coord' (plugin 'coordination') needs the frame's contacts, but t.h5 has "
                   "no contact table"),
            std::string::npos)
      << e;
  info.particle_columns = {{"radius", DType::kFloat64, Shape::kScalar}};
  info.has_contacts = true;
  const std::string m = error_of(
      std::string(kHeader) + "nodes:\n  p: {plugin: probe}\noutput: {dir: o, want: p}\n", &info);
  EXPECT_NE(m.find("needs particle column 'id', which t.h5 lacks (it has: radius)"),
            std::string::npos)
      << m;
}
