#include "discrete_metric.hpp"

#include "batched_bfs.hpp"
#include "pair_columns.hpp"
#include "pair_kernel.hpp"
#include "theta_bins.hpp"

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/graph.hpp>
#include <granpipe/mean_field.hpp>
#include <granpipe/morton_order.hpp>
#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <boost/graph/breadth_first_search.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace granpipe::plugins {
namespace {

using Csr = boost::compressed_sparse_row_graph<boost::directedS>;
using Vertex = Csr::vertex_descriptor;

/// splitmix64: a seeded, order-free Bernoulli draw per source particle.
double unit_hash(std::uint64_t seed, std::uint64_t k) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + k + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

/// A colour map that is reset by bumping a stamp, not by rewriting N entries: a vertex whose
/// stamp is not the current source's is white.
struct StampedColors {
  std::vector<std::uint32_t>* stamp;
  std::vector<boost::default_color_type>* color;
  std::uint32_t current;
};
}  // namespace
}  // namespace granpipe::plugins

namespace boost {
template <>
struct property_traits<granpipe::plugins::StampedColors> {
  using value_type = default_color_type;
  using reference = default_color_type;
  using key_type = granpipe::plugins::Vertex;
  using category = read_write_property_map_tag;
};
}  // namespace boost

namespace granpipe::plugins {
namespace {
boost::default_color_type get(const StampedColors& m, Vertex v) {
  return (*m.stamp)[v] == m.current ? (*m.color)[v] : boost::white_color;
}
void put(const StampedColors& m, Vertex v, boost::default_color_type c) {
  (*m.stamp)[v] = m.current;
  (*m.color)[v] = c;
}

/// The BFS queue: vertices at depth rho_max are discovered but never expanded.
struct DepthLimitedQueue {
  std::vector<Vertex> items;
  std::size_t head = 0;
  const std::vector<std::int32_t>* depth;
  int rho_max;
  void push(Vertex v) {
    if ((*depth)[v] < rho_max) items.push_back(v);
  }
  void pop() { ++head; }
  Vertex& top() { return items[head]; }
  const Vertex& top() const { return items[head]; }
  bool empty() const { return head == items.size(); }
  void clear() {
    items.clear();
    head = 0;
  }
};

/// An interval column of the rho table flattened into the frame scalars: par_mean_lo at
/// rho = 3 is par_mean_rho3_lo, the interval of the series par_mean_rho3 (the report draws it
/// as that series' band).
std::string flattened_interval(const std::string& interval, int rho) {
  const std::size_t cut = interval.size() - 3;  // "_lo" or "_hi"
  return interval.substr(0, cut) + "_rho" + std::to_string(rho) + interval.substr(cut);
}

/// Per rho, the tree BFS's pairs of one chunk, evaluated as they are found and recorded when
/// the chunk ends, as the batched BFS's are.
struct EvaluatedPairs {
  PairResults values;
  std::vector<std::uint64_t> key;
  std::vector<std::uint32_t> source;
  std::size_t size = 0;
  void push(const PairValue& p, std::uint64_t k, std::size_t si) {
    if (size == key.size()) {
      const std::size_t c = std::max<std::size_t>(64, 2 * size);
      values.resize(c);
      key.resize(c);
      source.resize(c);
    }
    values.set(size, p);
    key[size] = k;
    source[size] = static_cast<std::uint32_t>(si);
    ++size;
  }
};

/// Statistics of one chunk of sources (merged in chunk order: thread-count independent).
struct Accumulator {
  std::vector<stats::RunningStats> par, perp, align, length;  // per rho
  std::vector<std::int64_t> negative;                         // per rho: v-hat . L-bar l < 0
  std::vector<std::int64_t> pairs;                            // per rho
  std::vector<std::int64_t> ill;                     // per rho: |L-bar l| < 0.1 |L-bar| |l|
  std::vector<double> n_sum, t_sum, mn_sum, mt_sum;  // per (rho, theta bin)
  std::vector<std::int64_t> bin_count;
  Accumulator(int rho_max, int bins)
      : par(rho_max + 1),
        perp(rho_max + 1),
        align(rho_max + 1),
        length(rho_max + 1),
        negative(rho_max + 1, 0),
        pairs(rho_max + 1, 0),
        ill(rho_max + 1, 0),
        n_sum((rho_max + 1) * bins, 0.0),
        t_sum(n_sum.size(), 0.0),
        mn_sum(n_sum.size(), 0.0),
        mt_sum(n_sum.size(), 0.0),
        bin_count(n_sum.size(), 0) {}
  void merge(const Accumulator& o) {
    for (std::size_t r = 0; r < par.size(); ++r) {
      par[r].merge(o.par[r]);
      perp[r].merge(o.perp[r]);
      align[r].merge(o.align[r]);
      length[r].merge(o.length[r]);
      negative[r] += o.negative[r];
      pairs[r] += o.pairs[r];
      ill[r] += o.ill[r];
    }
    for (std::size_t b = 0; b < n_sum.size(); ++b) {
      n_sum[b] += o.n_sum[b];
      t_sum[b] += o.t_sum[b];
      mn_sum[b] += o.mn_sum[b];
      mt_sum[b] += o.mt_sum[b];
      bin_count[b] += o.bin_count[b];
    }
  }
  double neg_frac(int r) const {
    return par[r].count() > 0
               ? static_cast<double>(negative[r]) / static_cast<double>(par[r].count())
               : stats::kNaN;
  }
};

/// True when a path of rho_max contacts could reach half across the cell along a periodic
/// axis (its displacement then depends on the path's winding): only there must the branch
/// vector be summed along the BFS tree. Elsewhere a pair's image is the rounding of a
/// difference of fractional coordinates, so the margin also covers their rounding, which
/// grows with the positions' distance from the origin (unwrapped coordinates far out).
template <int D>
bool ball_can_wrap(const GraphView& g, std::span<const double> x, const Cell& cell, int rho_max) {
  double longest = 0.0;
  for (std::size_t e = 0; e < g.edges(); ++e) {
    const double len = g.branch<D>(static_cast<std::int64_t>(e), x, cell).norm();
    if (!std::isfinite(len)) return true;  // a position that is not a number: the tree's sums
    longest = std::max(longest, len);
  }
  double far = 0.0;  // largest |coordinate - origin|
  for (std::size_t k = 0; k < x.size(); ++k)
    far = std::max(far, std::abs(x[k] - cell.origin()[static_cast<int>(k % D)]));
  for (int a = 0; a < D; ++a) {
    if (!cell.periodic(a)) continue;
    const double width = 1.0 / cell.h_inverse().row(a).head(D).norm();
    const double slack = 1e-9 + 8.0 * D * std::numeric_limits<double>::epsilon() * far / width;
    if (!(static_cast<double>(rho_max) * longest < width * (0.5 - slack))) return true;
  }
  return false;
}

constexpr std::size_t kChunk = 256;  // sources per chunk (BFS one source at a time)

/// Calls f on every BFS tree edge: the pair at its target is first reached through it. The
/// callable is held by reference (no std::function on the hot path, no copy per source).
template <class F>
struct TreeEdgeVisitor : boost::default_bfs_visitor {
  explicit TreeEdgeVisitor(F& f) : f_(&f) {}
  void tree_edge(Csr::edge_descriptor e, const Csr&) const { (*f_)(e); }
  F* f_;
};

}  // namespace

MeasureSpec DiscreteMetric::spec() {
  MeasureSpec s;
  s.id = "discrete_metric";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Relative motion of particle pairs at graph distance rho against the mean field";
  s.doc =
      "BFS on the attached particle graph from every attached particle up to rho_max: 64 "
      "sources at once (bit-parallel) where no path of rho_max contacts reaches half across "
      "the cell, l the pair's minimum-image separation; elsewhere Boost.Graph's BFS from each "
      "source with l summed along its tree path (right when rho exceeds half the cell). For "
      "each unordered pair at exactly rho, v-hat = v2 + L-bar h S - v1 (S the image of the "
      "second particle that l reaches: periodic images carry the mean field), against L-bar "
      "l: participation, non-conformity, alignment, the share against the mean field, and by "
      "pair angle (2D) the normal and tangential motion over l^rho L-bar22 beside the mean "
      "field's.";
  s.params = {
      {"rho_max",
       ParamType::kInt,
       std::int64_t{10},
       "contacts",
       1.0,
       1000.0,
       {},
       "largest discrete distance"},
      {"theta_bins",
       ParamType::kInt,
       std::int64_t{9},
       "",
       1.0,
       900.0,
       {},
       "bins of the pair angle folded into 0-90 degrees (2D)"},
      {"sample_sources",
       ParamType::kFloat,
       1.0,
       "1",
       1e-6,
       1.0,
       {},
       "fraction of attached particles used as BFS sources (seeded; 1 = exact)"},
      {"seed", ParamType::kInt, std::int64_t{1}, "", 0.0, 9.2e18, {}, "seed of the sampling"},
      {"quantile_sample",
       ParamType::kInt,
       std::int64_t{16384},
       "pairs",
       0.0,
       1e9,
       {},
       "pairs per rho whose values give the medians and quartiles: exact up to that many "
       "pairs, beyond them the pairs whose keys hash lowest (within about 0.5/sqrt(k) of "
       "their rank); 0 computes none (NaN) and saves their cost"},
      {"normalisation",
       ParamType::kString,
       std::string("mean_field"),
       "",
       {},
       {},
       {"mean_field", "magnitudes"},
       "mean_field: v-hat || L-bar l = v-hat . L-bar l / |L-bar l|^2 and v-hat ⊥ L-bar l over "
       "|L-bar l| (the paper; ill-posed for pairs nearly perpendicular to a rank-deficient "
       "L-bar); magnitudes: over (|L-bar| |l|)^2 and |L-bar| |l| instead, well-posed for "
       "every L-bar (alignment is the same)"},
      {"bfs",
       ParamType::kString,
       std::string("auto"),
       "",
       {},
       {},
       {"auto", "tree"},
       "auto: 64 sources at once (bit-parallel BFS, sources in Morton order) with l the "
       "minimum-image separation wherever no path of rho_max contacts reaches half across the "
       "cell, tree elsewhere; tree: Boost's BFS from each source with l summed along its tree "
       "path (the reference; auto differs from it by rounding only)"},
      {"threads",
       ParamType::kInt,
       std::int64_t{1},
       "",
       1.0,
       256.0,
       {},
       "threads over sources within a frame (results do not depend on it)"},
  };
  for (auto& p : stats::bootstrap_params()) s.params.push_back(std::move(p));
  s.inputs = {
      {"particles",
       RowKind::kParticle,
       {ports::position(), ports::velocity()},
       "the frame's particles"},
      ports::graph(),
      mean_field_port(),
  };
  const char* per_rho[] = {"pairs",       "par_mean",     "par_std",   "perp_mean",
                           "perp_std",    "align_mean",   "align_std", "neg_frac",
                           "length_mean", "par_median",   "par_iqr",   "perp_median",
                           "perp_iqr",    "align_median", "align_iqr", "ill_conditioned"};
  std::vector<ColumnSpec> rho_cols = {{"rho", DType::kInt32, Shape::kScalar, "contacts", "rho"}};
  for (const char* c : per_rho)
    rho_cols.push_back({c, DType::kFloat64, Shape::kScalar, "", "see README"});
  // The bootstrap's intervals (blocks by the pair's source particle), when asked.
  const std::vector<ColumnSpec> intervals =
      stats::interval_columns(stats::heterogeneity_interval_stats(""));
  for (const auto& c : intervals) rho_cols.push_back(c);
  std::vector<ColumnSpec> frame_cols = {
      {"sources", DType::kFloat64, Shape::kScalar, "", "BFS sources used"},
      {"sample_fraction", DType::kFloat64, Shape::kScalar, "1", "sources / attached"},
      {"L22", DType::kFloat64, Shape::kScalar, "1/time", "L-bar22, the normaliser"},
      {"batched", DType::kFloat64, Shape::kScalar, "",
       "1: the batched BFS ran (bfs: auto, no path of rho_max contacts wraps); 0: the tree"}};
  for (int r = 1; r <= 10; ++r)
    for (const char* c : per_rho)
      frame_cols.push_back({std::string(c) + "_rho" + std::to_string(r), DType::kFloat64,
                            Shape::kScalar, "", "the rho table's value, flattened", false});
  for (int r = 1; r <= 10; ++r)
    for (const auto& c : intervals) {
      frame_cols.push_back(c);
      frame_cols.back().name = flattened_interval(c.name, r);
    }
  s.outputs = {
      {"rho", RowKind::kBin, rho_cols, "per-rho statistics, rho = 1 .. rho_max"},
      {"theta",
       RowKind::kBin,
       {{"rho", DType::kInt32, Shape::kScalar, "contacts", "rho"},
        {"theta_lo", DType::kFloat64, Shape::kScalar, "degree", "bin low edge"},
        {"theta_hi", DType::kFloat64, Shape::kScalar, "degree", "bin high edge"},
        {"pairs", DType::kInt64, Shape::kScalar, "", "pairs in the bin"},
        {"normal", DType::kFloat64, Shape::kScalar, "1", "Mean(v-hat . eta) / (l^rho L22)"},
        {"tangential", DType::kFloat64, Shape::kScalar, "1", "Mean(v-hat . t) / (l^rho L22)"},
        {"normal_mean_field", DType::kFloat64, Shape::kScalar, "1",
         "Mean(L-bar l . eta) / (l^rho L22)"},
        {"tangential_mean_field", DType::kFloat64, Shape::kScalar, "1",
         "Mean(L-bar l . t) / (l^rho L22)"}},
       "2D: motion by pair angle theta (folded into 0-90 degrees); empty in 3D"},
      {"scalars", RowKind::kFrame, frame_cols,
       "per-frame: the rho table flattened as <stat>_rho<k> (series across frames)"},
  };
  s.figures = {
      {"rho",
       FigureKind::kCurve,
       "rho",
       {"par_mean", "par_std", "perp_mean", "align_mean", "neg_frac"},
       "rho",
       "Relative motion of particle pairs against their discrete distance rho"},
      {"theta",
       FigureKind::kCurve,
       "theta",
       {"normal", "normal_mean_field", "tangential", "tangential_mean_field"},
       "theta_lo",
       "Relative motion by pair orientation theta"},
  };
  return s;
}

DiscreteMetric::DiscreteMetric(const ParamValues& params)
    : rho_max_(static_cast<int>(params.get_int("rho_max"))),
      theta_bins_(static_cast<int>(params.get_int("theta_bins"))),
      threads_(static_cast<int>(params.get_int("threads"))),
      sample_(params.get_float("sample_sources")),
      by_magnitudes_(params.get_string("normalisation") == "magnitudes"),
      seed_(static_cast<std::uint64_t>(params.get_int("seed"))),
      quantile_sample_(static_cast<std::size_t>(params.get_int("quantile_sample"))),
      tree_only_(params.get_string("bfs") == "tree"),
      bootstrap_(stats::BootstrapSettings::from(params)) {
  if (rho_max_ < 1) throw InputError("discrete_metric: rho_max must be >= 1");
  if (!(sample_ > 0.0 && sample_ <= 1.0))
    throw InputError("discrete_metric: sample_sources must be in (0, 1]");
}

void DiscreteMetric::compute(const FrameInfo& frame, const InputTables& inputs,
                             OutputTables& outputs) {
  with_dimension(frame.dim, [&](auto d) { compute_d<d()>(frame, inputs, outputs); });
}

template <int D>
void DiscreteMetric::compute_d(const FrameInfo& frame, const InputTables& inputs,
                               OutputTables& outputs) {
  using V = Eigen::Matrix<double, D, 1>;
  using M = Eigen::Matrix<double, D, D>;
  using IV = Eigen::Matrix<int, D, 1>;
  const double nan = stats::kNaN;
  const Table& particles = inputs.get("particles");
  const std::size_t n = particles.rows();
  const GraphView g(inputs.get("graph"), n);
  const auto x = particles.column("position").values<double>();
  const auto vel = particles.column("velocity").values<double>();
  const auto Lbar = mean_field_from(inputs.get(kMeanFieldTable), D);
  const M L = Lbar ? M(Lbar->topLeftCorner<D, D>())
                   : M(M::Constant(nan));  // unknown: every comparison is NaN
  const int bins = D == 2 ? theta_bins_ : 1;

  // Sources: the particles on the graph, sampled by a seeded hash when asked.
  std::vector<std::size_t> sources;
  std::size_t on_graph = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (g.degree(k) == 0) continue;
    ++on_graph;
    if (sample_ >= 1.0 || unit_hash(seed_, k) < sample_) sources.push_back(k);
  }
  const bool exact = sample_ >= 1.0;
  // Batched (64 sources at once, minimum-image branch vectors) wherever no path of rho_max
  // contacts can reach half across the cell: there every path between two particles has the
  // same displacement, so the BFS tree's path adds nothing but rounding.
  const bool batched = !tree_only_ && !ball_can_wrap<D>(g, x, frame.cell, rho_max_) &&
                       n < std::numeric_limits<std::uint32_t>::max() &&
                       g.edges() < std::numeric_limits<std::uint32_t>::max();
  const std::size_t per_chunk = batched ? BatchedBfs::kWidth : kChunk;
  if (batched) {
    // Batches of 64 consecutive along the Morton curve: sources near each other share most
    // of their balls.
    sources = morton_order<D>(x, frame.cell, std::move(sources));
  }
  // The batched BFS's vertices are the rows along the Morton curve (the attached, then the
  // rest), their positions and velocities copied in that order: a ball's vertices then sit
  // together in memory, as a frame's rows need not (a dump's atoms in id order; at 10^6
  // particles the rows' arrays are far beyond the caches). When every attached particle is
  // a source, the curve is the sources' order, so each unordered pair is counted once from
  // its end first along it: a batch's sources are consecutive there, and those before a
  // reached vertex are the bits below its place on the curve minus the batch's first.
  std::vector<std::size_t> curve;  // curve[i]: the row of BFS vertex i
  LargeVector<double> x_curve, v_curve;
  if (batched) {
    if (exact) {
      curve = sources;
    } else {
      for (std::size_t k = 0; k < n; ++k)
        if (g.degree(k) > 0) curve.push_back(k);
      curve = morton_order<D>(x, frame.cell, std::move(curve));
    }
    for (std::size_t k = 0; k < n; ++k)
      if (g.degree(k) == 0) curve.push_back(k);
    x_curve.resize(n * D);
    v_curve.resize(n * D);
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < D; ++a) {
        x_curve[i * D + a] = x[curve[i] * D + a];
        v_curve[i * D + a] = vel[curve[i] * D + a];
      }
  }
  const std::size_t chunks = (sources.size() + per_chunk - 1) / per_chunk;
  std::vector<Accumulator> acc(chunks, Accumulator(rho_max_, bins));
  const int nt = std::max(1, std::min<int>(threads_, static_cast<int>(chunks)));
  // Medians and quartiles per rho from a bounded sample per thread (a paper-size frame has
  // 250,000 pairs at rho = 10); bottom-k samples merge to the same set for any thread count.
  quantiles_.resize(
      static_cast<std::size_t>(nt),
      std::vector<stats::HeterogeneityQuantiles>(static_cast<std::size_t>(rho_max_) + 1,
                                                 stats::HeterogeneityQuantiles(quantile_sample_)));
  for (auto& per_rho : quantiles_)
    for (auto& q : per_rho) q.clear();
  auto& quantiles = quantiles_;
  // The bootstrap's blocks are those of the pairs' sources: each source's pairs are summed
  // apart (per rho: par, perp, align, par < 0), then into their block in source order, so
  // the intervals do not depend on the thread count. About 1 KB per source at rho_max 10.
  const stats::BlockBootstrap boot(bootstrap_, frame.cell, D, n, frame.index);
  const std::size_t per_rho_stats = 4, per_source = (static_cast<std::size_t>(rho_max_) + 1) * 4;
  // Kept across frames (as the quantiles are), so a frame does not fault in ~1 KB a source.
  auto& source_stats = source_stats_;
  source_stats.assign(boot.on() ? sources.size() * per_source : 0, stats::RunningStats{});

  const ThetaBins theta_bins(bins);
  const PairFrame<D> pf(frame.cell, L, by_magnitudes_, theta_bins);
  const auto pair_key = [n](std::size_t s, std::size_t t) {
    return static_cast<std::uint64_t>(std::min(s, t)) * n + std::max(s, t);
  };
  // The bootstrap's per-source sums of m evaluated pairs at distance r (none for a pair whose
  // source is kNoOwner). Only a chunk's own sources are written while it runs, so that
  // threads never share one and each source's sums come in one order for any thread count.
  constexpr std::uint32_t kNoOwner = std::numeric_limits<std::uint32_t>::max();
  auto add_to_sources = [&](int r, const PairResults& res, const std::uint32_t* source,
                            std::size_t m) {
    for (std::size_t i = 0; i < m && !source_stats.empty(); ++i) {
      if (source[i] == kNoOwner) continue;
      stats::RunningStats* st =
          &source_stats[source[i] * per_source + static_cast<std::size_t>(r) * per_rho_stats];
      st[0].add(res.par[i]);
      st[1].add(res.perp[i]);
      st[2].add(res.align[i]);
      if (!std::isnan(res.par[i])) st[3].add(res.par[i] < 0.0 ? 1.0 : 0.0);
    }
  };
  // A chunk's m pairs at distance r, evaluated: into its statistics, the medians' sample and
  // (when the bootstrap is on) its sources' sums, each in the pairs' order.
  auto record = [&](Accumulator& a, stats::HeterogeneityQuantiles& q, int r, const PairResults& res,
                    const std::uint64_t* key, const std::uint32_t* source, std::size_t m) {
    std::int64_t negative = 0, ill = 0;
    for (std::size_t i = 0; i < m; ++i) {
      negative += res.par[i] < 0.0;
      ill += res.ill[i] != 0.0;
    }
    a.negative[r] += negative;
    a.ill[r] += ill;
    a.pairs[r] += static_cast<std::int64_t>(m);
    if (quantile_sample_ > 0)  // (0: not even the keys' hashes)
      q.add_columns(res.par.data(), res.perp.data(), res.align.data(), key, m);
    add_to_sources(r, res, source, m);
    if constexpr (D == 2)
      for (std::size_t i = 0; i < m; ++i) {
        const std::size_t k = static_cast<std::size_t>(r) * bins + static_cast<int>(res.bin[i]);
        a.n_sum[k] += res.normal[i];
        a.t_sum[k] += res.tangential[i];
        a.mn_sum[k] += res.normal_mf[i];
        a.mt_sum[k] += res.tangential_mf[i];
        ++a.bin_count[k];
      }
    const auto moments = stats::RunningStats::of_columns<4>({{{res.par.data(), m},
                                                              {res.perp.data(), m},
                                                              {res.align.data(), m},
                                                              {res.length.data(), m}}});
    a.par[r] = moments[0];
    a.perp[r] = moments[1];
    a.align[r] = moments[2];
    a.length[r] = moments[3];
  };

  // Chunks go to threads as they free up; their statistics merge in chunk order below.
  auto run_threads = [nt](const auto& worker) {
    std::atomic<std::size_t> next{0};
    std::vector<std::thread> pool;
    for (int t = 1; t < nt; ++t) pool.emplace_back(std::cref(worker), std::ref(next), t);
    worker(next, 0);
    for (auto& t : pool) t.join();
  };
  if (batched) {
    // 64 sources a chunk; each pair's l is its minimum-image separation. The BFS gathers a
    // chunk's pairs by rho, evaluate_pairs computes them a column at a time.
    run_threads([&](std::atomic<std::size_t>& next, int thread) {
      auto& q = quantiles[static_cast<std::size_t>(thread)];
      std::vector<PairColumns<D>> gathered(static_cast<std::size_t>(rho_max_) + 1);
      std::vector<PairColumns<D>> owned(gathered.size());  // the bootstrap's, counted elsewhere
      PairResults res;
      BatchedBfs bfs(g, curve);
      std::vector<std::size_t> batch(BatchedBfs::kWidth);  // the sources as BFS vertices
      LargeVector<std::uint32_t> label;                    // sampled: a row's place on the curve
      if (!exact) {
        label.resize(n);
        for (std::size_t i = 0; i < n; ++i) label[curve[i]] = static_cast<std::uint32_t>(i);
      }
      for (std::size_t c; (c = next.fetch_add(1)) < chunks;) {
        Accumulator& a = acc[c];
        const std::size_t first = c * per_chunk;
        const int count = static_cast<int>(std::min(per_chunk, sources.size() - first));
        const std::size_t* rows = sources.data() + first;
        for (int b = 0; b < count; ++b)
          batch[static_cast<std::size_t>(b)] = exact ? first + b : label[rows[b]];
        bfs.run(batch.data(), count, rho_max_, [&](int r, std::size_t tc, std::uint64_t bits) {
          const std::size_t t = curve[tc];
          const std::uint64_t reached = bits;
          if (exact) {  // each unordered pair once: the sources before t along the curve
            const std::int64_t below =
                static_cast<std::int64_t>(tc) - static_cast<std::int64_t>(first);
            bits &= below >= 64  ? ~std::uint64_t{0}
                    : below <= 0 ? std::uint64_t{0}
                                 : (std::uint64_t{1} << below) - 1;
          }
          // The bootstrap's blocks take a pair at its end of the lower row, as the tree does
          // (the end first along the curve would bias every block towards one direction). A
          // source owns the pairs it reaches at a higher row: those it counts, and (exact)
          // those counted from the other end, evaluated again here for its sums alone.
          const auto owns = [&](std::size_t s) { return !exact || s < t; };
          PairColumns<D>& col = gathered[static_cast<std::size_t>(r)];
          col.reserve_more(BatchedBfs::kWidth);  // (popcount is a call without -mpopcnt)
          for (std::uint64_t e = bits; e != 0; e &= e - 1) {
            const int b = std::countr_zero(e);
            const std::size_t s = rows[b], bs = static_cast<std::size_t>(b);
            col.push(x_curve.data(), v_curve.data(), batch[bs], tc, pair_key(s, t),
                     owns(s) ? first + bs : kNoOwner);
          }
          if (!exact || source_stats.empty()) return;
          PairColumns<D>& more = owned[static_cast<std::size_t>(r)];
          more.reserve_more(BatchedBfs::kWidth);
          for (std::uint64_t e = reached & ~bits; e != 0; e &= e - 1) {
            const int b = std::countr_zero(e);
            const std::size_t s = rows[b], bs = static_cast<std::size_t>(b);
            if (owns(s))
              more.push(x_curve.data(), v_curve.data(), batch[bs], tc, pair_key(s, t), first + bs);
          }
        });
        for (int r = 1; r <= rho_max_; ++r) {
          PairColumns<D>& col = gathered[static_cast<std::size_t>(r)];
          evaluate_pairs<D>(pf, col, res);
          record(a, q[static_cast<std::size_t>(r)], r, res, col.key.data(), col.source.data(),
                 col.size);
          col.clear();
          PairColumns<D>& more = owned[static_cast<std::size_t>(r)];
          if (more.size == 0) continue;
          evaluate_pairs<D>(pf, more, res);
          add_to_sources(r, res, more.source.data(), more.size);
          more.clear();
        }
      }
    });
  } else {
    // Boost's BFS from one source at a time; l and S summed along the BFS tree path, right
    // when rho exceeds half the cell. The graph for Boost: CSR over the same edge rows
    // (edge_index = graph row).
    const std::size_t E = g.edges();
    std::vector<std::pair<std::size_t, std::size_t>> pairs_list(E);
    std::vector<V> branch(E);
    std::vector<IV> shift(E);
    for (std::size_t e = 0; e < E; ++e) {
      pairs_list[e] = {static_cast<std::size_t>(g.src(e)), static_cast<std::size_t>(g.dst(e))};
      branch[e] = g.branch<D>(static_cast<std::int64_t>(e), x, frame.cell);
      shift[e] = g.shift<D>(static_cast<std::int64_t>(e));
    }
    const Csr csr(boost::edges_are_sorted, pairs_list.begin(), pairs_list.end(), n);
    const auto edge_index = get(boost::edge_index, csr);
    run_threads([&](std::atomic<std::size_t>& next, int thread) {
      auto& q = quantiles[static_cast<std::size_t>(thread)];
      std::vector<EvaluatedPairs> found(static_cast<std::size_t>(rho_max_) + 1);
      std::vector<std::uint32_t> stamp(n, 0);
      std::vector<boost::default_color_type> color(n);
      std::vector<std::int32_t> depth(n, 0);
      std::vector<V> lsum(n);
      std::vector<IV> ssum(n);
      DepthLimitedQueue queue{{}, 0, &depth, rho_max_};
      for (std::size_t c; (c = next.fetch_add(1)) < chunks;) {
        Accumulator& a = acc[c];
        for (std::size_t si = c * per_chunk; si < std::min(sources.size(), (c + 1) * per_chunk);
             ++si) {
          const std::size_t s = sources[si];
          const StampedColors colors{&stamp, &color, static_cast<std::uint32_t>(si + 1)};
          depth[s] = 0;
          lsum[s].setZero();
          ssum[s].setZero();
          auto tree = [&](Csr::edge_descriptor e) {
            const std::size_t u = source(e, csr), t = target(e, csr);
            const std::size_t ei = get(edge_index, e);
            depth[t] = depth[u] + 1;
            lsum[t] = lsum[u] + branch[ei];
            ssum[t] = ssum[u] + shift[ei];
            if (exact && t < s) return;  // each unordered pair once, from its smaller row
            found[static_cast<std::size_t>(depth[t])].push(
                pair_value<D>(pf, lsum[t], ssum[t], Eigen::Map<const V>(vel.data() + t * D),
                              Eigen::Map<const V>(vel.data() + s * D)),
                pair_key(s, t), si);
          };
          queue.clear();
          boost::breadth_first_visit(csr, s, queue, TreeEdgeVisitor<decltype(tree)>(tree), colors);
        }
        for (int r = 1; r <= rho_max_; ++r) {
          EvaluatedPairs& p = found[static_cast<std::size_t>(r)];
          record(a, q[static_cast<std::size_t>(r)], r, p.values, p.key.data(), p.source.data(),
                 p.size);
          p.size = 0;
        }
      }
    });
  }
  Accumulator total(rho_max_, bins);
  for (const auto& a : acc) total.merge(a);
  std::vector<stats::HeterogeneityStats> blocked(boot.on() ? rho_max_ + 1 : 0);
  for (std::size_t si = 0; si < sources.size() && boot.on(); ++si) {
    const int block = boot.block_of(x.data() + sources[si] * D);
    for (int r = 1; r <= rho_max_; ++r) {
      const stats::RunningStats* st =
          &source_stats[si * per_source + static_cast<std::size_t>(r) * per_rho_stats];
      blocked[r].par_blocks.add(st[0], block);
      blocked[r].perp_blocks.add(st[1], block);
      blocked[r].align_blocks.add(st[2], block);
      blocked[r].negative_blocks.add(st[3], block);
    }
  }

  // Sampled sources count ordered pairs (s, t) for t anywhere: each unordered pair is seen
  // from each sampled end, so the pair count estimate is counted / (2 fraction). The
  // statistics are the same for (s, t) and (t, s): v-hat and l both change sign.
  const double frac = on_graph > 0 ? static_cast<double>(sources.size()) / on_graph : nan;
  const double pair_scale = exact ? 1.0 : 1.0 / (2.0 * frac);
  Table rt(RowKind::kBin, static_cast<std::size_t>(rho_max_), D);
  auto o_rho = rt.add_values<std::int32_t>("rho");
  std::vector<std::span<double>> cols;
  for (std::size_t t = 1; t < quantiles.size(); ++t)
    for (std::size_t r = 0; r < quantiles[0].size(); ++r) quantiles[0][r].merge(quantiles[t][r]);
  const char* names[] = {"pairs",       "par_mean",     "par_std",   "perp_mean",
                         "perp_std",    "align_mean",   "align_std", "neg_frac",
                         "length_mean", "par_median",   "par_iqr",   "perp_median",
                         "perp_iqr",    "align_median", "align_iqr", "ill_conditioned"};
  for (const char* c : names) cols.push_back(rt.add_values<double>(c));
  FrameRow row(D);
  row.add("sources", static_cast<double>(sources.size()))
      .add("sample_fraction", frac)
      .add("L22", L(1, 1))
      .add("batched", batched ? 1.0 : 0.0);
  for (int r = 1; r <= rho_max_; ++r) {
    const auto& qr = quantiles[0][static_cast<std::size_t>(r)];
    const auto qpar = qr.quartiles(qr.kPar), qperp = qr.quartiles(qr.kPerp),
               qalign = qr.quartiles(qr.kAlign);
    const double v[] = {
        static_cast<double>(total.pairs[r]) * pair_scale,
        total.par[r].mean(),
        total.par[r].std(),
        total.perp[r].mean(),
        total.perp[r].std(),
        total.align[r].mean(),
        total.align[r].std(),
        total.neg_frac(r),
        total.length[r].mean(),
        qpar[1],
        qpar[2] - qpar[0],
        qperp[1],
        qperp[2] - qperp[0],
        qalign[1],
        qalign[2] - qalign[0],
        total.pairs[r] > 0 ? static_cast<double>(total.ill[r]) / static_cast<double>(total.pairs[r])
                           : nan};
    o_rho[r - 1] = r;
    for (std::size_t c = 0; c < cols.size(); ++c) {
      cols[c][r - 1] = v[c];
      row.add(std::string(names[c]) + "_rho" + std::to_string(r), v[c]);
    }
  }
  if (boot.on()) {
    std::vector<std::span<double>> ci_cols;
    for (const auto& name : stats::interval_names(stats::heterogeneity_interval_stats("")))
      ci_cols.push_back(rt.add_values<double>(name));
    for (int r = 1; r <= rho_max_; ++r) {
      std::vector<std::pair<std::string, double>> ci;
      stats::append_intervals(ci, "", blocked[r], boot);
      for (std::size_t c = 0; c < ci.size(); ++c) {
        ci_cols[c][r - 1] = ci[c].second;
        row.add(flattened_interval(ci[c].first, r), ci[c].second);
      }
    }
  }

  const std::size_t trows = D == 2 ? static_cast<std::size_t>(rho_max_) * bins : 0;
  Table tt(RowKind::kBin, trows, D);
  auto t_rho = tt.add_values<std::int32_t>("rho");
  auto t_lo = tt.add_values<double>("theta_lo");
  auto t_hi = tt.add_values<double>("theta_hi");
  auto t_pairs = tt.add_values<std::int64_t>("pairs");
  auto t_n = tt.add_values<double>("normal");
  auto t_t = tt.add_values<double>("tangential");
  auto t_mn = tt.add_values<double>("normal_mean_field");
  auto t_mt = tt.add_values<double>("tangential_mean_field");
  for (std::size_t q = 0; q < trows; ++q) {
    const int r = static_cast<int>(q) / bins + 1, b = static_cast<int>(q) % bins;
    const std::size_t k = static_cast<std::size_t>(r) * bins + b;
    // Normalised by l^rho and L22; undefined (NaN) when either is zero or the bin is empty.
    const double norm = total.length[r].mean() * L(1, 1);
    const double cnt = static_cast<double>(total.bin_count[k]);
    const double den = cnt > 0 && norm != 0.0 ? cnt * norm : nan;
    t_rho[q] = r;
    t_lo[q] = 90.0 * b / bins;
    t_hi[q] = 90.0 * (b + 1) / bins;
    t_pairs[q] = total.bin_count[k];
    t_n[q] = total.n_sum[k] / den;
    t_t[q] = total.t_sum[k] / den;
    t_mn[q] = total.mn_sum[k] / den;
    t_mt[q] = total.mt_sum[k] / den;
  }
  outputs.set("rho", std::move(rt));
  outputs.set("theta", std::move(tt));
  outputs.set("scalars", row.take());
}

}  // namespace granpipe::plugins
