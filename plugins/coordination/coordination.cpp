#include "coordination.hpp"

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <algorithm>
#include <array>
#include <numeric>
#include <tuple>
#include <vector>

namespace granpipe::plugins {

MeasureSpec Coordination::spec() {
  MeasureSpec s;
  s.id = "coordination";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Coordination number n^k and the attached (load-bearing) particle graph";
  s.doc =
      "n^k = number of contacts of particle k (a contact with its own periodic image counts on "
      "both "
      "sides, so 2). Particles with fewer than min_contacts contacts are removed iteratively "
      "(rattlers "
      "and dangling chains); the rest are 'attached' and their contacts among themselves form the "
      "particle graph. n_mean = 2 N_c / N over all particles; n_eff_mean = 2 N_c,eff / N_eff over "
      "the "
      "attached ones (paper: 3.95 and 4.14 for the initial packing). Duplicate contact rows (the "
      "same "
      "pair and image, in either order) count once and are reported as 'duplicates'.";
  s.params = {{"min_contacts",
               ParamType::kInt,
               std::int64_t{0},
               "contacts",
               0.0,
               1000.0,
               {},
               "particles with fewer contacts are removed, iteratively; 0 = 2 in 2D, 3 in 3D"}};
  for (auto& p : stats::bootstrap_params()) s.params.push_back(std::move(p));
  s.inputs = {
      {"particles",
       RowKind::kParticle,
       {{"id", DType::kInt64, Shape::kScalar, "", "particle id"}, ports::position()},
       "the frame's particles (positions: the bootstrap's blocks)"},
      {"contacts",
       RowKind::kContact,
       {{"i", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"j", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"shift", DType::kInt32, Shape::kVector, "", "periodic image of j"}},
       "the frame's contacts"},
  };
  s.outputs = {
      {"particles",
       RowKind::kParticle,
       {{"n", DType::kInt32, Shape::kScalar, "contacts", "contacts of the particle (all)"},
        {"n_eff", DType::kInt32, Shape::kScalar, "contacts",
         "contacts within the attached graph (0 if removed)"},
        {"attached", DType::kUInt8, Shape::kScalar, "",
         "1 if the particle survives the iterative removal"}},
       "per-particle coordination, in the frame's particle order"},
      {"graph",
       RowKind::kEdge,
       {{"src", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"dst", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"shift", DType::kInt32, Shape::kVector, "",
         "image of dst as src sees it: x_dst + h shift"},
        {"contact", DType::kInt64, Shape::kScalar, "", "row in the frame's contact table"}},
       "the attached particle graph: each contact as two directed edges, sorted by src (CSR "
       "order)"},
      {"scalars",
       RowKind::kFrame,
       {{"n_mean", DType::kFloat64, Shape::kScalar, "contacts", "2 N_c / N over all particles"},
        {"n_eff_mean", DType::kFloat64, Shape::kScalar, "contacts",
         "Mean(n^k) over attached particles"},
        {"n_eff_std", DType::kFloat64, Shape::kScalar, "contacts",
         "Std(n^k) over attached particles (population)"},
        {"n_eff_cov", DType::kFloat64, Shape::kScalar, "1",
         "Cov(n^k) = Std/Mean over attached particles"},
        {"particles", DType::kFloat64, Shape::kScalar, "", "N"},
        {"attached", DType::kFloat64, Shape::kScalar, "", "N_eff"},
        {"rattlers", DType::kFloat64, Shape::kScalar, "", "N - N_eff"},
        {"contacts", DType::kFloat64, Shape::kScalar, "", "N_c, distinct contacts"},
        {"contacts_eff", DType::kFloat64, Shape::kScalar, "",
         "contacts between attached particles"},
        {"duplicates", DType::kFloat64, Shape::kScalar, "", "contact rows dropped as duplicates"}},
       "per-frame statistics"},
      {"histogram",
       RowKind::kBin,
       {{"n", DType::kInt32, Shape::kScalar, "contacts", "coordination value"},
        {"count", DType::kInt64, Shape::kScalar, "", "particles with n^k = n (all)"},
        {"count_attached", DType::kInt64, Shape::kScalar, "", "attached particles with n_eff = n"}},
       "histogram of n^k"},
  };
  for (auto& c : stats::interval_columns({"n_mean", "n_eff_mean", "n_eff_std"}, "contacts"))
    s.outputs[2].columns.push_back(std::move(c));
  for (auto& c : stats::interval_columns({"n_eff_cov"}))
    s.outputs[2].columns.push_back(std::move(c));
  s.figures = {
      {"topology",
       FigureKind::kSeries,
       "scalars",
       {"n_mean", "n_eff_mean", "n_eff_cov"},
       "strain",
       "Coordination: mean over all and over attached particles, and Cov(nᵏ)"},
      {"histogram",
       FigureKind::kCurve,
       "histogram",
       {"count", "count_attached"},
       "n",
       "Particles by coordination number"},
      {"map",
       FigureKind::kParticleMap,
       "particles",
       {"n_eff"},
       "",
       "Coordination nᵏ within the attached graph"},
  };
  return s;
}

Coordination::Coordination(const ParamValues& params)
    : min_contacts_(static_cast<int>(params.get_int("min_contacts"))),
      bootstrap_(stats::BootstrapSettings::from(params)) {
  if (min_contacts_ < 0)
    throw InputError("coordination: min_contacts must be >= 0 (got " +
                     std::to_string(min_contacts_) + ")");
}

void Coordination::compute(const FrameInfo& frame, const InputTables& inputs,
                           OutputTables& outputs) {
  const int d = frame.dim;
  const Table& particles = inputs.get("particles");
  const Table& contacts = inputs.get("contacts");
  const auto n_part = static_cast<std::int64_t>(particles.rows());
  const auto ci = contacts.column("i").values<std::int64_t>();
  const auto cj = contacts.column("j").values<std::int64_t>();
  const Column& shift_col = contacts.column("shift");
  const int sc = shift_col.components();
  const auto shifts = shift_col.values<std::int32_t>();

  // Canonical edges (a <= b), bucketed by a with a counting sort, then de-duplicated within
  // each particle's short bucket: O(N + N_c), no global sort.
  // The scratch is freed when the frame's coordination is done: LargeVector lends its buffers
  // to the nodes after this one (coordination's are the frame's largest, 200 MB at 10⁶ disks),
  // and this node gets them back on the next frame.
  LargeVector<Edge> raw;
  LargeVector<std::int64_t> bucket, pos;
  raw.resize(contacts.rows());
  bucket.assign(n_part + 1, 0);
  for (std::size_t k = 0; k < contacts.rows(); ++k) {
    Edge e{ci[k], cj[k], {0, 0, 0}, static_cast<std::int64_t>(k)};
    if (e.a < 0 || e.a >= n_part || e.b < 0 || e.b >= n_part)
      throw InputError("coordination: contact " + std::to_string(k) + " names particle row " +
                       std::to_string(e.a < 0 || e.a >= n_part ? e.a : e.b) + ", the frame has " +
                       std::to_string(n_part));
    for (int q = 0; q < std::min(sc, 3); ++q) e.shift[q] = shifts[k * sc + q];
    if (e.a > e.b || (e.a == e.b && e.shift < std::array<std::int32_t, 3>{0, 0, 0})) {
      std::swap(e.a, e.b);
      for (auto& s : e.shift) s = -s;
    }
    if (e.a == e.b && e.shift == std::array<std::int32_t, 3>{0, 0, 0})
      throw InputError("coordination: contact " + std::to_string(k) + " joins particle row " +
                       std::to_string(e.a) + " to itself with no periodic image shift");
    raw[k] = e;
    ++bucket[e.a + 1];
  }
  for (std::int64_t k = 0; k < n_part; ++k) bucket[k + 1] += bucket[k];
  LargeVector<Edge> edges;
  edges.resize(raw.size());
  pos.assign(bucket.begin(), bucket.end() - 1);
  for (const auto& e : raw) edges[pos[e.a]++] = e;
  LargeVector<Edge>().swap(raw);  // its buffer serves offset and adj below
  std::size_t kept = 0;
  for (std::int64_t a = 0; a < n_part; ++a) {
    const auto first = edges.begin() + bucket[a], last = edges.begin() + bucket[a + 1];
    std::sort(first, last, [](const Edge& x, const Edge& y) {
      return std::tie(x.b, x.shift, x.contact) < std::tie(y.b, y.shift, y.contact);
    });
    for (auto it = first; it != last; ++it)
      if (it == first || it->b != (it - 1)->b || it->shift != (it - 1)->shift) edges[kept++] = *it;
  }
  const std::size_t duplicates = edges.size() - kept;
  edges.resize(kept);
  LargeVector<std::int64_t>().swap(bucket);

  // Degrees and CSR adjacency (edge indices per particle).
  LargeVector<std::int32_t> deg;
  deg.assign(n_part, 0);
  for (const auto& e : edges) {
    ++deg[e.a];
    ++deg[e.b];  // a loop (own image) adds 2 to one particle: it touches the images on both sides
  }
  LargeVector<std::int64_t> offset;
  offset.assign(n_part + 1, 0);
  for (std::int64_t k = 0; k < n_part; ++k) offset[k + 1] = offset[k] + deg[k];
  LargeVector<std::int64_t> adj;
  adj.resize(offset.back());
  pos.assign(offset.begin(), offset.end() - 1);
  for (std::size_t k = 0; k < edges.size(); ++k) {
    adj[pos[edges[k].a]++] = static_cast<std::int64_t>(k);
    adj[pos[edges[k].b]++] = static_cast<std::int64_t>(k);
  }
  LargeVector<std::int64_t>().swap(pos);

  // Iterative removal (k-core peeling), O(N + N_c).
  const int min_c = min_contacts(d);
  LargeVector<std::int32_t> deg_eff(deg);
  LargeVector<std::uint8_t> attached, edge_alive;
  LargeVector<std::int64_t> stack;
  attached.assign(n_part, 1);
  edge_alive.assign(edges.size(), 1);
  for (std::int64_t k = 0; k < n_part; ++k)
    if (deg_eff[k] < min_c) {
      attached[k] = 0;
      stack.push_back(k);
    }
  while (!stack.empty()) {
    const std::int64_t k = stack.back();
    stack.pop_back();
    for (std::int64_t p = offset[k]; p < offset[k + 1]; ++p) {
      const std::int64_t ei = adj[p];
      if (!edge_alive[ei]) continue;
      edge_alive[ei] = 0;
      const Edge& e = edges[ei];
      const std::int64_t other = e.a == k ? e.b : e.a;
      if (other == k) continue;  // own image: nothing else to update
      --deg_eff[k];
      if (attached[other] && --deg_eff[other] < min_c) {
        attached[other] = 0;
        stack.push_back(other);
      }
    }
  }

  // Per-particle output.
  Table pt(RowKind::kParticle, particles.rows(), d);
  auto n_out = pt.add_values<std::int32_t>("n");
  auto neff_out = pt.add_values<std::int32_t>("n_eff");
  auto att_out = pt.add_values<std::uint8_t>("attached");
  stats::RunningStats neff_stats;
  std::int64_t n_attached = 0;
  const stats::BlockBootstrap boot(bootstrap_, frame.cell, d, particles.rows(), frame.index);
  stats::BlockedMoments n_blocks, neff_blocks;
  const double* x = boot.on() ? particles.column("position").values<double>().data() : nullptr;
  for (std::int64_t k = 0; k < n_part; ++k) {
    n_out[k] = deg[k];
    att_out[k] = attached[k];
    neff_out[k] = attached[k] ? deg_eff[k] : 0;
    const int block = x ? boot.block_of(x + k * d) : -1;
    n_blocks.add(deg[k], block);
    if (attached[k]) {
      ++n_attached;
      neff_stats.add(deg_eff[k]);
      neff_blocks.add(deg_eff[k], block);
    }
  }

  // The attached graph in CSR order: both directions of each surviving edge. adj already
  // lists each particle's edges; within a particle they are ordered by (dst, shift).
  std::size_t alive = 0;
  for (std::size_t k = 0; k < edges.size(); ++k) alive += edge_alive[k];
  Table gt(RowKind::kEdge, 2 * alive, d);
  {
    auto src = gt.add_values<std::int64_t>("src");
    auto dst = gt.add_values<std::int64_t>("dst");
    auto gsh = gt.add_raw("shift", DType::kInt32, Shape::kVector, d).values<std::int32_t>();
    auto gct = gt.add_values<std::int64_t>("contact");
    std::vector<Half> mine;
    std::size_t r = 0;
    for (std::int64_t k = 0; k < n_part; ++k) {
      mine.clear();
      for (std::int64_t p = offset[k]; p < offset[k + 1]; ++p) {
        const Edge& e = edges[adj[p]];
        if (!edge_alive[adj[p]]) continue;
        const bool forward = e.a == k && !(e.a == e.b && p > offset[k] && adj[p - 1] == adj[p]);
        mine.push_back(forward ? Half{e.b, e.shift, e.contact}
                               : Half{e.a, {-e.shift[0], -e.shift[1], -e.shift[2]}, e.contact});
      }
      std::sort(mine.begin(), mine.end(), [](const Half& x, const Half& y) {
        return std::tie(x.t, x.sh, x.c) < std::tie(y.t, y.sh, y.c);
      });
      for (const auto& h : mine) {
        src[r] = k;
        dst[r] = h.t;
        for (int q = 0; q < d; ++q) gsh[r * d + q] = h.sh[q];
        gct[r] = h.c;
        ++r;
      }
    }
  }

  const double N = static_cast<double>(n_part);
  outputs.set("particles", std::move(pt));
  outputs.set("graph", std::move(gt));
  std::vector<std::pair<std::string, double>> scalars = {
      {"n_mean", n_part > 0 ? 2.0 * static_cast<double>(edges.size()) / N : stats::kNaN},
      {"n_eff_mean", neff_stats.mean()},
      {"n_eff_std", neff_stats.std()},
      {"n_eff_cov", neff_stats.cov()},
      {"particles", N},
      {"attached", static_cast<double>(n_attached)},
      {"rattlers", N - static_cast<double>(n_attached)},
      {"contacts", static_cast<double>(edges.size())},
      {"contacts_eff", static_cast<double>(alive)},
      {"duplicates", static_cast<double>(duplicates)},
  };
  if (boot.on()) {
    // n_mean = 2 N_c / N is the mean of n^k over all particles.
    stats::append_interval(scalars, "n_mean", boot.intervals(n_blocks).mean);
    const auto e = boot.intervals(neff_blocks);
    stats::append_interval(scalars, "n_eff_mean", e.mean);
    stats::append_interval(scalars, "n_eff_std", e.std);
    stats::append_interval(scalars, "n_eff_cov", e.cov);
  }
  outputs.set("scalars", make_frame_scalars(scalars));

  // Histogram of n over all particles and of n_eff over attached ones.
  const auto all_counts = stats::integer_histogram(n_out);
  std::vector<std::int32_t> neff_attached;
  for (std::int64_t k = 0; k < n_part; ++k)
    if (attached[k]) neff_attached.push_back(deg_eff[k]);
  const auto att_counts = stats::integer_histogram(neff_attached);
  const std::size_t bins = n_part > 0 ? std::max(all_counts.size(), att_counts.size()) : 0;
  Table ht(RowKind::kBin, bins, d);
  auto hn = ht.add_values<std::int32_t>("n");
  auto hc = ht.add_values<std::int64_t>("count");
  auto ha = ht.add_values<std::int64_t>("count_attached");
  for (std::size_t b = 0; b < bins; ++b) {
    hn[b] = static_cast<std::int32_t>(b);
    hc[b] = b < all_counts.size() ? all_counts[b] : 0;
    ha[b] = b < att_counts.size() && !neff_attached.empty() ? att_counts[b] : 0;
  }
  outputs.set("histogram", std::move(ht));
}

}  // namespace granpipe::plugins
