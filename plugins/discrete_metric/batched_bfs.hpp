// Breadth-first search from up to 64 sources at once, one bit of a word per source (the
// multi-source BFS of Then et al., "The More the Merrier", PVLDB 8(4), 2014): a vertex's
// neighbours are read once per level for all the sources whose frontier holds it, not once
// per source. Sources that are near each other (consecutive along a Morton curve) share most
// of their balls, so a batch reads each adjacency a few times instead of 64.
//
// It yields depths only, not BFS tree paths: discrete_metric uses it where every path within
// rho_max has the same displacement (the ball cannot wrap round the cell), and Boost's
// breadth_first_visit with path sums elsewhere.
#pragma once

#include <granpipe/graph.hpp>

#include <bit>
#include <cstdint>
#include <vector>

namespace granpipe::plugins {

class BatchedBfs {
 public:
  static constexpr int kWidth = 64;

  /// Copies the graph's adjacency as 32-bit rows (half the bytes per neighbour read).
  explicit BatchedBfs(const GraphView& g) : BatchedBfs(g, identity(g.vertices())) {}
  /// The graph relabelled: vertex i here is row order[i] of g (order a permutation of its
  /// rows). Neighbours near each other along `order` then sit near each other in memory,
  /// as a frame's rows need not (a dump's atoms in id order).
  BatchedBfs(const GraphView& g, const std::vector<std::size_t>& order)
      : begin_(g.vertices() + 1),
        words_(g.vertices()),
        // One slot beyond the vertices: a list full to the last vertex is still written
        // (and not counted) at its end by the flag-grown appends.
        frontier_list_(g.vertices() + 1),
        next_list_(g.vertices() + 1),
        touched_(g.vertices() + 1) {
    LargeVector<std::uint32_t> label(g.vertices());
    for (std::size_t i = 0; i < order.size(); ++i) label[order[i]] = static_cast<std::uint32_t>(i);
    adjacency_.reserve(g.edges());
    for (std::size_t i = 0; i < order.size(); ++i) {
      begin_[i] = static_cast<std::uint32_t>(adjacency_.size());
      for (std::int64_t e = g.begin(order[i]); e < g.end(order[i]); ++e)
        adjacency_.push_back(label[static_cast<std::size_t>(g.dst(e))]);
    }
    begin_[g.vertices()] = static_cast<std::uint32_t>(adjacency_.size());
  }

  /// From sources[0 .. count) (count <= 64, distinct rows): calls reach(depth, vertex, bits)
  /// once for each vertex first reached at a depth in 1 .. rho_max, with bit b set for each
  /// source b that reaches it first at that depth. Vertices come level by level.
  template <class Reach>
  void run(const std::size_t* sources, int count, int rho_max, Reach&& reach) {
    std::size_t frontier = 0, touched = 0;
    for (int b = 0; b < count; ++b) {
      const auto s = static_cast<std::uint32_t>(sources[b]);
      touched_[touched++] = s;  // sources are distinct
      words_[s].seen = words_[s].frontier = std::uint64_t{1} << b;
      frontier_list_[frontier++] = s;
    }
    for (int depth = 1; depth <= rho_max && frontier > 0; ++depth) {
      // Without a branch per neighbour (whether it is new to a source is a coin toss for
      // the predictor): the lists grow by a flag.
      std::size_t next = 0;
      for (std::size_t i = 0; i < frontier; ++i) {
        const std::uint32_t v = frontier_list_[i];
        const std::uint64_t f = words_[v].frontier;
        for (std::uint32_t k = begin_[v]; k < begin_[v + 1]; ++k) {
          const std::uint32_t u = adjacency_[k];
          Words& w = words_[u];
          const std::uint64_t fresh = f & ~w.seen;
          touched_[touched] = u;
          touched += (w.seen == 0) & (fresh != 0);
          next_list_[next] = u;
          next += (w.next == 0) & (fresh != 0);
          w.seen |= fresh;
          w.next |= fresh;
        }
      }
      for (std::size_t i = 0; i < frontier; ++i) words_[frontier_list_[i]].frontier = 0;
      for (std::size_t i = 0; i < next; ++i) {
        Words& w = words_[next_list_[i]];
        reach(depth, static_cast<std::size_t>(next_list_[i]), w.next);
        w.frontier = w.next;
        w.next = 0;
      }
      frontier_list_.swap(next_list_);
      frontier = next;
    }
    for (std::size_t i = 0; i < frontier; ++i) words_[frontier_list_[i]].frontier = 0;
    for (std::size_t i = 0; i < touched; ++i) words_[touched_[i]].seen = 0;
  }

 private:
  static std::vector<std::size_t> identity(std::size_t n) {
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    return order;
  }
  /// A vertex's bits, together so that one cache line serves the three tests.
  struct Words {
    std::uint64_t seen = 0, frontier = 0, next = 0;
  };
  // LargeVectors: at 10⁶ disks these are 90 MB a thread, which the process's large-buffer
  // pool serves and takes back when the frame's BFS is done.
  LargeVector<std::uint32_t> begin_, adjacency_;
  LargeVector<Words> words_;
  // Each holds a vertex at most once (touched: once per run; the others once per level).
  LargeVector<std::uint32_t> frontier_list_, next_list_, touched_;
};

}  // namespace granpipe::plugins
