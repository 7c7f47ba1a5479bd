// The order in which a frame runs its DAG's nodes. Dag::nodes stay in the pipeline file's
// topological order (what the logs' tables, the report and results.h5 list); a frame runs
// them in an order that frees outputs sooner.
#pragma once

#include <cstddef>
#include <vector>

#include "pipeline_graph.hpp"

namespace granpipe {

/// A topological order of dag.nodes (indices) that, among the nodes ready to run, takes first
/// those no other node reads (their outputs are written and freed as soon as they finish),
/// then those whose outputs others read, each group in file order. So a node whose outputs
/// must be kept runs as late as its readers allow, and the outputs live beside fewer other
/// nodes' peaks: at 10⁶ disks the paper's nine measures peak 116-174 MB lower than in file
/// order (bench/README.md, "The order a frame runs its nodes"). O(n log n).
std::vector<std::size_t> run_order(const Dag& dag);

/// Per node, the nodes whose outputs nothing reads after it when a frame runs in `order`:
/// its own when no node reads them, and each producer it is the last reader of.
std::vector<std::vector<std::size_t>> freed_after(const Dag& dag,
                                                  const std::vector<std::size_t>& order);

}  // namespace granpipe
