// libFuzzer target for the pipeline file: the bytes are a pipeline YAML; parsing it and
// building its DAG against the shipped plugins (and a source with the usual columns) must
// either succeed or throw granpipe::Error, never crash, hang, blow the stack or let another
// exception (yaml-cpp's, std::out_of_range) escape.
//   build: see tests/fuzz/CMakeLists.txt (clang, -DGRANPIPE_FUZZ=ON)
#include <spdlog/spdlog.h>

#include <cstdint>
#include <string>

#include "granpipe/error.hpp"
#include "pipeline_file.hpp"
#include "pipeline_graph.hpp"
#include "plugin_loader.hpp"

namespace {

const granpipe::PluginRegistry& registry() {
  static const granpipe::PluginRegistry* r = [] {
    spdlog::set_level(spdlog::level::off);
    auto* reg = new granpipe::PluginRegistry;
    reg->load_directories({FUZZ_PLUGIN_DIR});
    return reg;
  }();
  return *r;
}

/// A 2D source with contacts and the columns a DEM dump has.
const granpipe::io::SourceInfo& source() {
  static const granpipe::io::SourceInfo info = [] {
    using namespace granpipe;
    io::SourceInfo s;
    s.path = "fuzz.h5";
    s.format = "h5md";
    s.frames = 5;
    s.dim = 2;
    s.particle_columns = {{"id", DType::kInt64, Shape::kScalar},
                          {"radius", DType::kFloat64, Shape::kScalar},
                          {"position", DType::kFloat64, Shape::kVector},
                          {"velocity", DType::kFloat64, Shape::kVector},
                          {"angular_velocity", DType::kFloat64, Shape::kScalar}};
    s.has_contacts = true;
    s.contact_columns = {{"i", DType::kInt64, Shape::kScalar},
                         {"j", DType::kInt64, Shape::kScalar},
                         {"shift", DType::kInt32, Shape::kVector},
                         {"force", DType::kFloat64, Shape::kVector}};
    return s;
  }();
  return info;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const granpipe::PipelineSpec spec = granpipe::parse_pipeline_text(text, "/fuzz/pipeline.yaml");
    granpipe::build_dag(spec, registry(), nullptr);
    granpipe::build_dag(spec, registry(), &source());
  } catch (const granpipe::Error&) {
  }
  return 0;
}
