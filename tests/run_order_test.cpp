// The order a frame runs its nodes in (run_order.hpp): topological, nodes nobody reads
// first, and each node's outputs freed after the last of its readers in that order.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "run_order.hpp"

using namespace granpipe;

namespace {

/// A DAG of named nodes, inputs[k] the producers node k reads (one input per entry).
Dag dag_of(const std::vector<std::string>& names, const std::vector<std::vector<int>>& inputs) {
  Dag d;
  for (std::size_t k = 0; k < names.size(); ++k) {
    DagNode n;
    n.name = names[k];
    for (const int p : inputs[k]) n.inputs.push_back({"in", p, "out"});
    d.nodes.push_back(n);
  }
  return d;
}

std::vector<std::string> names_in(const Dag& d, const std::vector<std::size_t>& order) {
  std::vector<std::string> out;
  for (const std::size_t k : order) out.push_back(d.nodes[k].name);
  return out;
}

// The paper's nine measures in the order of its pipeline file: coordination's graph feeds
// seven nodes, void_cells' cells feed deformation (cell_gradient) alone.
Dag paper_dag() {
  return dag_of({"coordination", "mean_field", "fabric", "stress", "rotation", "void_cells",
                 "space_cells", "deformation", "motion"},
                {{}, {}, {0}, {0}, {0}, {0}, {0}, {5}, {0}});
}

/// Every node's outputs freed exactly once, after the node itself and all its readers.
void expect_each_freed_once_after_its_readers(const Dag& d, const std::vector<std::size_t>& order) {
  const auto freed = freed_after(d, order);
  std::vector<int> times(d.nodes.size(), 0);
  std::vector<std::size_t> position(d.nodes.size());
  for (std::size_t q = 0; q < order.size(); ++q) position[order[q]] = q;
  for (std::size_t k = 0; k < d.nodes.size(); ++k)
    for (const std::size_t u : freed[k]) {
      ++times[u];
      EXPECT_GE(position[k], position[u]);
      for (std::size_t r = 0; r < d.nodes.size(); ++r)
        for (const auto& in : d.nodes[r].inputs) {
          if (in.producer == static_cast<int>(u)) {
            EXPECT_GE(position[k], position[r]) << d.nodes[u].name << " freed before a reader";
          }
        }
    }
  EXPECT_EQ(times, std::vector<int>(d.nodes.size(), 1));
}

}  // namespace

TEST(RunOrder, NodesNobodyReadsRunFirstAndAProducerJustBeforeItsReaders) {
  const Dag d = paper_dag();
  const auto order = run_order(d);
  // void_cells' cells (about 200 MB at 10⁶ disks) no longer wait through space_cells' and
  // motion's peaks for deformation.
  EXPECT_EQ(names_in(d, order),
            (std::vector<std::string>{"mean_field", "coordination", "fabric", "stress", "rotation",
                                      "space_cells", "motion", "void_cells", "deformation"}));
  const auto freed = freed_after(d, order);
  EXPECT_EQ(freed[0], std::vector<std::size_t>{}) << "coordination's outputs outlive it";
  // void_cells is now coordination's last reader (motion was); its own cells live on
  // until deformation has read them.
  EXPECT_EQ(freed[5], std::vector<std::size_t>{0});
  EXPECT_EQ(freed[7], (std::vector<std::size_t>{5, 7}));
  EXPECT_EQ(freed[8], std::vector<std::size_t>{8});
  EXPECT_EQ(freed[6], std::vector<std::size_t>{6}) << "space_cells' outputs: once written";
  expect_each_freed_once_after_its_readers(d, order);
}

TEST(RunOrder, IsTopologicalAndFreesAfterTheLastReaderOnRandomDagsAndALongChain) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 40);
    std::vector<std::string> names;
    std::vector<std::vector<int>> inputs(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      names.push_back("n" + std::to_string(k));
      for (int p = 0; p < k; ++p)
        if (rng() % 5 == 0) inputs[static_cast<std::size_t>(k)].push_back(p);
      if (k > 0 && rng() % 7 == 0) {  // two inputs from one producer
        inputs[static_cast<std::size_t>(k)].push_back(k - 1);
        inputs[static_cast<std::size_t>(k)].push_back(k - 1);
      }
    }
    const Dag d = dag_of(names, inputs);
    const auto order = run_order(d);
    ASSERT_EQ(order.size(), d.nodes.size());
    std::vector<std::size_t> position(d.nodes.size(), d.nodes.size());
    for (std::size_t q = 0; q < order.size(); ++q) {
      ASSERT_EQ(position[order[q]], d.nodes.size()) << "node run twice";
      position[order[q]] = q;
    }
    for (std::size_t k = 0; k < d.nodes.size(); ++k)
      for (const auto& in : d.nodes[k].inputs)
        EXPECT_LT(position[static_cast<std::size_t>(in.producer)], position[k]);
    expect_each_freed_once_after_its_readers(d, order);
  }
  // A chain of 10⁵ nodes (build_dag takes files that long): in order, without recursion.
  const int n = 100000;
  std::vector<std::string> names(n, "c");
  std::vector<std::vector<int>> inputs(n);
  for (int k = 1; k < n; ++k) inputs[static_cast<std::size_t>(k)] = {k - 1};
  const Dag chain = dag_of(names, inputs);
  const auto order = run_order(chain);
  ASSERT_EQ(order.size(), static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k)
    EXPECT_EQ(order[static_cast<std::size_t>(k)], static_cast<std::size_t>(k));
  const auto freed = freed_after(chain, order);
  EXPECT_EQ(freed[1], std::vector<std::size_t>{0});
  EXPECT_EQ(freed[n - 1], (std::vector<std::size_t>{static_cast<std::size_t>(n - 2),
                                                    static_cast<std::size_t>(n - 1)}));
}
