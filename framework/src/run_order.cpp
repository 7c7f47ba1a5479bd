#include "run_order.hpp"

#include <algorithm>
#include <functional>
#include <queue>
#include <utility>

namespace granpipe {

std::vector<std::size_t> run_order(const Dag& dag) {
  const std::size_t n = dag.nodes.size();
  std::vector<std::size_t> pending(n, 0);  // inputs from nodes not yet run
  std::vector<std::vector<std::size_t>> readers(n);
  for (std::size_t k = 0; k < n; ++k)
    for (const auto& in : dag.nodes[k].inputs)
      if (in.producer >= 0) {
        const auto p = static_cast<std::size_t>(in.producer);
        // A node reading two outputs of one producer waits for it once per input: counted the
        // same way on both sides.
        ++pending[k];
        readers[p].push_back(k);
      }
  // (read by others, file index): nodes nobody reads first, then file order.
  using Key = std::pair<bool, std::size_t>;
  std::priority_queue<Key, std::vector<Key>, std::greater<>> ready;
  for (std::size_t k = 0; k < n; ++k)
    if (pending[k] == 0) ready.push({!readers[k].empty(), k});
  std::vector<std::size_t> order;
  order.reserve(n);
  while (!ready.empty()) {
    const std::size_t v = ready.top().second;
    ready.pop();
    order.push_back(v);
    for (const std::size_t u : readers[v])
      if (--pending[u] == 0) ready.push({!readers[u].empty(), u});
  }
  return order;  // every node: dag.nodes is acyclic (build_dag)
}

std::vector<std::vector<std::size_t>> freed_after(const Dag& dag,
                                                  const std::vector<std::size_t>& order) {
  const std::size_t n = dag.nodes.size();
  std::vector<std::size_t> position(n);
  for (std::size_t q = 0; q < order.size(); ++q) position[order[q]] = q;
  std::vector<std::size_t> last(n);  // the position after which nothing reads node u's outputs
  for (std::size_t k = 0; k < n; ++k) last[k] = position[k];
  for (std::size_t k = 0; k < n; ++k)
    for (const auto& in : dag.nodes[k].inputs)
      if (in.producer >= 0) {
        const auto p = static_cast<std::size_t>(in.producer);
        last[p] = std::max(last[p], position[k]);
      }
  std::vector<std::vector<std::size_t>> freed(n);
  for (std::size_t u = 0; u < n; ++u) freed[order[last[u]]].push_back(u);
  return freed;
}

}  // namespace granpipe
