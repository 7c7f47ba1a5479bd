#include "particle_stress.hpp"

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace granpipe::plugins {
namespace {

/// p and q of a stress (compression positive). 2D: the paper's p = (s11 + s22)/2 and
/// q = (s22 - s11)/2 (signed). 3D: p = tr/3 and q = sqrt(3/2) s . s_ref/|s_ref|, the local
/// deviator projected on the assembly deviator's direction (von Mises q for s = s_ref).
template <int D>
std::pair<double, double> p_q(const Eigen::Matrix<double, D, D>& s,
                              const Eigen::Matrix<double, D, D>& dev_ref) {
  if constexpr (D == 2) {
    (void)dev_ref;
    return {0.5 * (s(0, 0) + s(1, 1)), 0.5 * (s(1, 1) - s(0, 0))};
  } else {
    const double p = s.trace() / 3.0;
    const Eigen::Matrix3d dev = s - p * Eigen::Matrix3d::Identity();
    const double n = dev_ref.norm();
    return {p, n > 0.0 ? std::sqrt(1.5) * stats::inner(dev, dev_ref) / n : stats::kNaN};
  }
}

/// The tensor that par, perp and align compare, in coordinates where the plain sum of
/// component products is the chosen inner product: the symmetric and/or deviatoric part, and
/// for the "independent" product the off-diagonal components scaled by 1/sqrt(2), so that a
/// pair (ij, ji) counts once (for a symmetric 2D tensor: s11 t11 + s22 t22 + s12 t12). The
/// map is linear, so the A^k-weighted mean of the compared sigma^k is the compared sigma-bar
/// and Mean_A(par) stays 1 in every reading.
template <int D>
Eigen::Matrix<double, D, D> compared(Eigen::Matrix<double, D, D> s, bool symmetric, bool deviatoric,
                                     bool independent) {
  if (symmetric) s = (0.5 * (s + s.transpose())).eval();
  if (deviatoric) s.diagonal().array() -= s.trace() / D;
  if (independent)
    for (int p = 0; p < D; ++p)
      for (int q = 0; q < D; ++q)
        if (p != q) s(p, q) *= std::numbers::sqrt2 / 2.0;
  return s;
}

}  // namespace

MeasureSpec ParticleStress::spec() {
  MeasureSpec s;
  s.id = "particle_stress";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Particle stress sigma^k, its heterogeneity against sigma-bar, p^k and q^k";
  s.doc =
      "sigma^k = (r^k/A^k) sum_j eta^j (x) f^j, f^j the force particle k exerts on its "
      "neighbour (compression positive), A^k = pi r^2 (3D: 4/3 pi r^3) over the assembly "
      "solid fraction. sigma-bar = sum A^k sigma^k / sum A^k over all particles; the contact "
      "assembly stress (1/V) sum l (x) f and their relative difference (the overlap) are "
      "reported as a check. Heterogeneity (eqs. 5-7 of the shipped tex) over the attached "
      "particles; p^k || p-bar, q^k || q-bar, their histograms and q_neg_frac.";
  s.params = {
      {"lever",
       ParamType::kString,
       std::string("contact_point"),
       "",
       {},
       {},
       {"contact_point", "half_branch"},
       "contact_point: r^k eta (the paper); half_branch: l/2, the convention of LAMMPS "
       "compute stress/atom (equal for touching equal disks)"},
      {"area",
       ParamType::kString,
       std::string("solid_fraction"),
       "",
       {},
       {},
       {"solid_fraction", "laguerre"},
       "A^k: the solid area over the solid fraction (the paper), or the particle's Laguerre "
       "cell (wire the laguerre input to delaunay_cells.particles)"},
      {"compare",
       ParamType::kString,
       std::string("full"),
       "",
       {},
       {},
       {"full", "deviatoric"},
       "what par, perp and align compare: the full tensors (default) or their deviatoric "
       "parts s = sigma - (tr sigma / d) I"},
      {"symmetric",
       ParamType::kBool,
       false,
       "",
       {},
       {},
       {},
       "compare the symmetric parts (sigma + sigma^T)/2 (the stored stress stays as computed)"},
      {"inner_product",
       ParamType::kString,
       std::string("all_components"),
       "",
       {},
       {},
       {"all_components", "independent"},
       "the tensor inner product of par, perp, align: all d^2 component products "
       "(A_pq B_pq, default) or each off-diagonal pair once (2D: A11 B11 + A22 B22 + A12 B12 "
       "for symmetric tensors)"},
      {"hist_lo", ParamType::kFloat, -2.0, "1", {}, {}, {}, "histogram range of p||p, q||q: low"},
      {"hist_hi", ParamType::kFloat, 6.0, "1", {}, {}, {}, "histogram range: high"},
      {"hist_bins", ParamType::kInt, std::int64_t{40}, "", 1.0, 100000.0, {}, "histogram bins"},
  };
  for (auto& p : stats::bootstrap_params()) s.params.push_back(std::move(p));
  s.inputs = {
      {"particles",
       RowKind::kParticle,
       {ports::radius(), ports::position()},
       "the frame's particles"},
      {"contacts",
       RowKind::kContact,
       {{"i", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"j", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"shift", DType::kInt32, Shape::kVector, "", "periodic image of j"},
        {"force", DType::kFloat64, Shape::kVector, "force", "the force i exerts on j"}},
       "the frame's contacts"},
      ports::attached("statistics over the attached particles (without it, over the "
                      "particles with a contact)"),
      {"laguerre",
       RowKind::kParticle,
       {{"laguerre_area", DType::kFloat64, Shape::kScalar, "length^d", "Laguerre cell size"}},
       "delaunay_cells.particles, for area: laguerre",
       true},
  };
  s.outputs = {
      {"particles",
       RowKind::kParticle,
       {{"stress", DType::kFloat64, Shape::kTensor, "force/length^(d-1)",
         "sigma^k (row p, column q: sum eta_p f_q)"},
        {"p", DType::kFloat64, Shape::kScalar, "stress", "mean stress p^k"},
        {"q", DType::kFloat64, Shape::kScalar, "stress", "deviator stress q^k (see README)"},
        {"area", DType::kFloat64, Shape::kScalar, "length^d", "A^k"},
        {"par", DType::kFloat64, Shape::kScalar, "1", "sigma^k || sigma-bar"},
        {"perp", DType::kFloat64, Shape::kScalar, "1", "sigma^k _|_ sigma-bar"},
        {"align", DType::kFloat64, Shape::kScalar, "1", "sigma^k o sigma-bar"},
        {"p_par", DType::kFloat64, Shape::kScalar, "1", "p^k / p-bar"},
        {"q_par", DType::kFloat64, Shape::kScalar, "1", "q^k / q-bar"}},
       "per-particle stress, in the frame's particle order"},
      {"scalars", RowKind::kFrame, {}, "per-frame statistics"},
      {"histogram",
       RowKind::kBin,
       {{"lo", DType::kFloat64, Shape::kScalar, "1", "bin low edge (-inf: underflow)"},
        {"hi", DType::kFloat64, Shape::kScalar, "1", "bin high edge (+inf: overflow)"},
        {"p_par", DType::kInt64, Shape::kScalar, "", "attached particles with p||p in the bin"},
        {"q_par", DType::kInt64, Shape::kScalar, "", "attached particles with q||q in the bin"}},
       "histograms of p^k || p-bar and q^k || q-bar (Fig. 14 of the paper)"},
  };
  auto& sc = s.outputs[1].columns;
  sc = {{"stress", DType::kFloat64, Shape::kTensor, "stress", "sigma-bar, A^k-weighted mean"},
        {"contact_stress", DType::kFloat64, Shape::kTensor, "stress",
         "(1/V) sum over contacts of l (x) f"},
        {"check", DType::kFloat64, Shape::kScalar, "1",
         "|sum A sigma - sum l (x) f| / |sum l (x) f|: the overlap's share"},
        {"p_bar", DType::kFloat64, Shape::kScalar, "stress", "p of sigma-bar"},
        {"q_bar", DType::kFloat64, Shape::kScalar, "stress", "q of sigma-bar"},
        {"solid_fraction", DType::kFloat64, Shape::kScalar, "1", "solid volume / cell volume"}};
  for (const auto& n : stats::HeterogeneityStats::names(""))
    sc.push_back({n, DType::kFloat64, Shape::kScalar, "1", "sigma^k against sigma-bar"});
  for (const char* n :
       {"p_par_mean", "p_par_std", "q_par_mean", "q_par_std", "q_neg_frac", "particles"})
    sc.push_back({n, DType::kFloat64, Shape::kScalar, "1", "over the attached particles"});
  auto interval_stats = stats::heterogeneity_interval_stats("");
  for (const char* n : {"p_par_mean", "p_par_std", "q_par_mean", "q_par_std", "q_neg_frac"})
    interval_stats.push_back(n);
  for (auto& c : stats::interval_columns(interval_stats)) sc.push_back(std::move(c));
  s.figures = {
      {"conformity",
       FigureKind::kSeries,
       "scalars",
       {"par_mean", "par_std", "perp_mean", "align_mean"},
       "strain",
       "Particle stresses against the average stress"},
      {"p_par",
       FigureKind::kHistogram,
       "particles",
       {"p_par"},
       "",
       "Local mean stress over the average, pᵏ / p-bar"},
      {"map",
       FigureKind::kParticleMap,
       "particles",
       {"p_par"},
       "",
       "Local mean stress over the average, pᵏ / p-bar"},
  };
  return s;
}

ParticleStress::ParticleStress(const ParamValues& params)
    : half_branch_(params.get_string("lever") == "half_branch"),
      laguerre_(params.get_string("area") == "laguerre"),
      deviatoric_(params.get_string("compare") == "deviatoric"),
      symmetric_(params.get_bool("symmetric")),
      independent_(params.get_string("inner_product") == "independent"),
      hist_lo_(params.get_float("hist_lo")),
      hist_hi_(params.get_float("hist_hi")),
      hist_bins_(static_cast<int>(params.get_int("hist_bins"))),
      bootstrap_(stats::BootstrapSettings::from(params)) {
  if (!(hist_hi_ > hist_lo_))
    throw InputError("particle_stress: hist_hi (" + std::to_string(hist_hi_) +
                     ") must exceed hist_lo (" + std::to_string(hist_lo_) + ")");
}

void ParticleStress::compute(const FrameInfo& frame, const InputTables& inputs,
                             OutputTables& outputs) {
  with_dimension(frame.dim, [&](auto d) { compute_d<d()>(frame, inputs, outputs); });
}

template <int D>
void ParticleStress::compute_d(const FrameInfo& frame, const InputTables& inputs,
                               OutputTables& outputs) {
  using V = Eigen::Matrix<double, D, 1>;
  using M = Eigen::Matrix<double, D, D>;
  constexpr double kNaN = stats::kNaN;
  const Table& particles = inputs.get("particles");
  const Table& contacts = inputs.get("contacts");
  const auto n = static_cast<std::int64_t>(particles.rows());
  const auto r = particles.column("radius").values<double>();
  const auto x = particles.column("position").values<double>();
  const auto ci = contacts.column("i").values<std::int64_t>();
  const auto cj = contacts.column("j").values<std::int64_t>();
  const Column& shift_col = contacts.column("shift");
  const auto shift = shift_col.values<std::int32_t>();
  const int sc = shift_col.components();
  const auto force = contacts.column("force").values<double>();
  const M h = frame.cell.h().topLeftCorner<D, D>();

  // Sum over contacts of lever (x) f for each particle: A^k sigma^k.
  std::vector<M> moment(static_cast<std::size_t>(n), M::Zero());
  std::vector<std::int32_t> touches(static_cast<std::size_t>(n), 0);
  M branch_sum = M::Zero();
  for (std::size_t c = 0; c < contacts.rows(); ++c) {
    const std::int64_t a = ci[c], b = cj[c];
    if (a < 0 || a >= n || b < 0 || b >= n)
      throw InputError("particle_stress: contact " + std::to_string(c) + " names particle row " +
                       std::to_string(a < 0 || a >= n ? a : b) + ", the frame has " +
                       std::to_string(n));
    V s = V::Zero();
    for (int q = 0; q < D && q < sc; ++q) s[q] = shift[c * sc + q];
    const V l =
        (Eigen::Map<const V>(x.data() + b * D) - Eigen::Map<const V>(x.data() + a * D)) + h * s;
    const double len = l.norm();
    if (!(len > 0.0))
      throw InputError("particle_stress: contact " + std::to_string(c) + " (rows " +
                       std::to_string(a) + ", " + std::to_string(b) +
                       ") joins coincident centres: no normal direction");
    const V f = Eigen::Map<const V>(force.data() + c * D);
    const V eta = l / len;
    // Particle a pushes b with f along eta; b pushes a with -f along -eta: both add eta (x) f.
    moment[a] += (half_branch_ ? V(0.5 * l) : V(r[a] * eta)) * f.transpose();
    moment[b] += (half_branch_ ? V(0.5 * l) : V(r[b] * eta)) * f.transpose();
    ++touches[a];
    ++touches[b];
    branch_sum += l * f.transpose();
  }

  auto solid_of = [](double rad) {
    return D == 2 ? std::numbers::pi * rad * rad : 4.0 / 3.0 * std::numbers::pi * std::pow(rad, 3);
  };
  double solid = 0.0;
  for (std::int64_t k = 0; k < n; ++k) solid += solid_of(r[k]);
  const double volume = frame.cell.volume();
  const double phi = solid / volume;
  std::span<const double> lag;
  if (laguerre_) {
    const Table* t = inputs.find("laguerre");
    if (!t)
      throw InputError(
          "particle_stress: area: laguerre needs the 'laguerre' input "
          "(inputs: {laguerre: NODE.particles} with NODE a delaunay_cells node)");
    if (static_cast<std::int64_t>(t->rows()) != n)
      throw InputError("particle_stress: the laguerre table has " + std::to_string(t->rows()) +
                       " rows, the frame " + std::to_string(n));
    lag = t->column("laguerre_area").values<double>();
  }
  // A^k per particle. A particle outside the tessellation (a rattler left out of it) has
  // no Laguerre cell: its stress is NaN there (and zero anyway for a rattler).
  std::vector<double> areas(static_cast<std::size_t>(n));
  M moment_sum = M::Zero(), weighted = M::Zero();
  double area_total = 0.0;
  for (std::int64_t k = 0; k < n; ++k) {
    areas[k] =
        laguerre_ ? (lag[k] > 0.0 ? lag[k] : kNaN) : (phi > 0.0 ? solid_of(r[k]) / phi : kNaN);
    moment_sum += moment[k];
    if (std::isfinite(areas[k])) {
      weighted += moment[k];
      area_total += areas[k];
    }
  }
  // sigma-bar is the A^k-weighted mean of sigma^k: sum A sigma / sum A (= / V for solid areas).
  const M sbar = area_total > 0.0 ? M(weighted / area_total) : M(M::Constant(kNaN));
  const M sbar_dev = sbar - (sbar.trace() / D) * M::Identity();
  const auto [p_bar, q_bar] = p_q<D>(sbar, sbar_dev);
  const M sbar_cmp = compared<D>(sbar, symmetric_, deviatoric_, independent_);
  const double bs = branch_sum.norm();
  const double check = bs > 0.0 ? (moment_sum - branch_sum).norm() / bs : kNaN;

  const Column* att_col = nullptr;
  if (const Table* coord = inputs.find("coordination")) {
    if (static_cast<std::int64_t>(coord->rows()) != n)
      throw InputError("particle_stress: the coordination table has " +
                       std::to_string(coord->rows()) + " rows, the frame " + std::to_string(n));
    att_col = &coord->column("attached");
  }

  Table pt(RowKind::kParticle, static_cast<std::size_t>(n), D);
  auto o_stress = pt.add_values<double>("stress", Shape::kTensor);
  auto o_p = pt.add_values<double>("p");
  auto o_q = pt.add_values<double>("q");
  auto o_area = pt.add_values<double>("area");
  auto o_par = pt.add_values<double>("par");
  auto o_perp = pt.add_values<double>("perp");
  auto o_align = pt.add_values<double>("align");
  auto o_ppar = pt.add_values<double>("p_par");
  auto o_qpar = pt.add_values<double>("q_par");
  stats::HeterogeneityStats het;
  stats::RunningStats ppar, qpar;
  const stats::BlockBootstrap boot(bootstrap_, frame.cell, D, static_cast<std::size_t>(n),
                                   frame.index);
  stats::BlockedMoments ppar_blocks, qpar_blocks, qneg_blocks;
  std::int64_t q_neg = 0, counted = 0;
  stats::Histogram hp(hist_lo_, hist_hi_, hist_bins_), hq(hist_lo_, hist_hi_, hist_bins_);
  for (std::int64_t k = 0; k < n; ++k) {
    const double area = areas[k];
    const M sk = moment[k] / area;
    const auto [p, q] = p_q<D>(sk, sbar_dev);
    put_tensor(o_stress, k, sk);
    o_p[k] = p;
    o_q[k] = q;
    o_area[k] = area;
    const M sk_cmp = compared<D>(sk, symmetric_, deviatoric_, independent_);
    o_par[k] = stats::participation(sk_cmp, sbar_cmp);
    o_perp[k] = stats::nonconformity(sk_cmp, sbar_cmp);
    o_align[k] = stats::alignment(sk_cmp, sbar_cmp);
    o_ppar[k] = stats::participation(p, p_bar);
    o_qpar[k] = stats::participation(q, q_bar);
    const bool in_set = att_col ? att_col->values<std::uint8_t>()[k] != 0 : touches[k] > 0;
    if (!in_set) continue;
    ++counted;
    const int block = boot.block_of(x.data() + k * D);
    het.add_values(o_par[k], o_perp[k], o_align[k], block);
    ppar.add(o_ppar[k]);
    qpar.add(o_qpar[k]);
    ppar_blocks.add(o_ppar[k], block);
    qpar_blocks.add(o_qpar[k], block);
    if (!std::isnan(o_qpar[k])) qneg_blocks.add(o_qpar[k] < 0.0 ? 1.0 : 0.0, block);
    q_neg += o_qpar[k] < 0.0;
    hp.add(o_ppar[k]);
    hq.add(o_qpar[k]);
  }

  FrameRow row(D);
  row.add("stress", sbar)
      .add("contact_stress", M(branch_sum / volume))
      .add("check", check)
      .add("p_bar", p_bar)
      .add("q_bar", q_bar)
      .add("solid_fraction", n > 0 ? phi : kNaN);
  std::vector<std::pair<std::string, double>> list;
  het.report(list, "");
  row.add(list)
      .add("p_par_mean", ppar.mean())
      .add("p_par_std", ppar.std())
      .add("q_par_mean", qpar.mean())
      .add("q_par_std", qpar.std())
      .add("q_neg_frac",
           qpar.count() > 0 ? static_cast<double>(q_neg) / static_cast<double>(qpar.count()) : kNaN)
      .add("particles", static_cast<double>(counted));
  if (boot.on()) {
    std::vector<std::pair<std::string, double>> ci;
    stats::append_intervals(ci, "", het, boot);
    const auto pi = boot.intervals(ppar_blocks), qi = boot.intervals(qpar_blocks);
    stats::append_interval(ci, "p_par_mean", pi.mean);
    stats::append_interval(ci, "p_par_std", pi.std);
    stats::append_interval(ci, "q_par_mean", qi.mean);
    stats::append_interval(ci, "q_par_std", qi.std);
    stats::append_interval(ci, "q_neg_frac", boot.intervals(qneg_blocks).mean);
    row.add(ci);
  }

  const int bins = hist_bins_ + 2;
  Table ht(RowKind::kBin, static_cast<std::size_t>(bins), D);
  auto lo = ht.add_values<double>("lo");
  auto hi = ht.add_values<double>("hi");
  auto cp = ht.add_values<std::int64_t>("p_par");
  auto cq = ht.add_values<std::int64_t>("q_par");
  const double inf = std::numeric_limits<double>::infinity();
  lo[0] = -inf;
  hi[0] = hist_lo_;
  cp[0] = hp.underflow();
  cq[0] = hq.underflow();
  for (int b = 0; b < hist_bins_; ++b) {
    lo[b + 1] = hp.bin_lo(b);
    hi[b + 1] = hp.bin_hi(b);
    cp[b + 1] = hp.counts()[b];
    cq[b + 1] = hq.counts()[b];
  }
  lo[bins - 1] = hist_hi_;
  hi[bins - 1] = inf;
  cp[bins - 1] = hp.overflow();
  cq[bins - 1] = hq.overflow();

  outputs.set("particles", std::move(pt));
  outputs.set("scalars", row.take());
  outputs.set("histogram", std::move(ht));
}

}  // namespace granpipe::plugins
