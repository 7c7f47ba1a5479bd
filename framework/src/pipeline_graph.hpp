// The validated DAG of a pipeline: plugins resolved, parameters typed and range-checked,
// inputs wired and schema-checked, nodes in topological order, unneeded nodes pruned.
#pragma once

#include <string>
#include <vector>

#include "granpipe/param.hpp"
#include "granpipe_io/source.hpp"
#include "pipeline_file.hpp"
#include "plugin_loader.hpp"

namespace granpipe {

struct ResolvedInput {
  std::string port;
  int producer = -1;   ///< index into Dag::nodes, or -1 for the frame
  std::string output;  ///< producer's output port ("particles"/"contacts" for the frame)
};

struct DagNode {
  std::string name;
  const PluginMeasure* measure = nullptr;
  ParamValues params;
  std::vector<ResolvedInput> inputs;
  std::vector<std::string> written_outputs;  ///< outputs the sinks write (empty: computed only)
};

struct Dag {
  std::vector<DagNode> nodes;       ///< needed nodes only, in topological order
  io::ColumnRequest columns;        ///< what the source must read
  std::vector<std::string> pruned;  ///< nodes no wanted output needs
};

/// Validates `spec` against the plugins and, when given, the source's columns.
/// @throws PipelineError "FILE:LINE:COL: ..." naming the node and the offending item.
Dag build_dag(const PipelineSpec& spec, const PluginRegistry& registry,
              const io::SourceInfo* source);

/// Converts one YAML parameter value to its declared type (errors name the node and key).
ParamValue param_from_yaml(const YAML::Node& value, const ParamSpec& spec,
                           const std::filesystem::path& file, const std::string& node);

}  // namespace granpipe
