#include "cell_gradient.hpp"

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/mean_field.hpp>
#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <Eigen/LU>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace granpipe::plugins {

MeasureSpec CellGradient::spec() {
  MeasureSpec s;
  s.id = "cell_gradient";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Cell velocity gradients L^i (boundary formula) against L-bar; microband filter";
  s.doc =
      "L^i = (1/A^i) sum over the boundary of (v_a + v_b)/2 (x) nu_ab (2D polygons, nu the "
      "outward edge normal times its length); for 3D tetrahedra the gradient of the linear "
      "interpolant, the same formula over faces. Corners reached through a periodic image s "
      "move with v + L-bar h s. Exact for an affine field; the area-weighted mean over a "
      "periodic assembly is L-bar. Heterogeneity against L-bar, the ranked 20-bin shares of "
      "the area-weighted participation, and the microband filter L^i . Phi (2D).";
  s.params = {
      {"filter",
       ParamType::kString,
       std::string("right"),
       "",
       {},
       {},
       {"right", "left", "custom"},
       "microband mode tensor Phi: right shear [0.49 0.41; -0.58 -0.49] (MEASURES.md), its "
       "mirror left [0.49 -0.41; 0.58 -0.49], or custom (phi11..phi22)"},
      {"phi11", ParamType::kFloat, 0.49, "1", {}, {}, {}, "custom Phi_11"},
      {"phi12", ParamType::kFloat, 0.41, "1", {}, {}, {}, "custom Phi_12"},
      {"phi21", ParamType::kFloat, -0.58, "1", {}, {}, {}, "custom Phi_21"},
      {"phi22", ParamType::kFloat, -0.49, "1", {}, {}, {}, "custom Phi_22"},
      {"bins", ParamType::kInt, std::int64_t{20}, "", 1.0, 10000.0, {}, "ranked bins"},
      {"min_area_ratio",
       ParamType::kFloat,
       1e-10,
       "1",
       0.0,
       1.0,
       {},
       "a cell with |A| <= ratio x (longest edge)^d is degenerate: flagged, L^i NaN"},
  };
  for (auto& p : stats::bootstrap_params()) s.params.push_back(std::move(p));
  s.inputs = {
      {"particles",
       RowKind::kParticle,
       {ports::position(), ports::velocity()},
       "the frame's particles"},
      {"cells",
       RowKind::kCell,
       {{"valence", DType::kInt32, Shape::kScalar, "", "corners"},
        {"first", DType::kInt64, Shape::kScalar, "", "first corner row"}},
       "void_cells.cells or delaunay_cells.cells"},
      {"vertices",
       RowKind::kVertex,
       {{"particle", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"image", DType::kInt32, Shape::kVector, "", "periodic image of the corner"}},
       "void_cells.vertices or delaunay_cells.vertices"},
      mean_field_port(),
  };
  s.outputs = {
      {"cells",
       RowKind::kCell,
       {{"L", DType::kFloat64, Shape::kTensor, "1/time", "L^i (NaN if degenerate)"},
        {"area", DType::kFloat64, Shape::kScalar, "length^d", "A^i from the corners"},
        {"par", DType::kFloat64, Shape::kScalar, "1", "L^i || L-bar"},
        {"perp", DType::kFloat64, Shape::kScalar, "1", "L^i _|_ L-bar"},
        {"align", DType::kFloat64, Shape::kScalar, "1", "L^i o L-bar"},
        {"filter", DType::kFloat64, Shape::kScalar, "1/time", "L^i . Phi (2D; NaN in 3D)"},
        {"filter_norm", DType::kFloat64, Shape::kScalar, "1", "L^i . Phi / |L-bar|"},
        {"degenerate", DType::kUInt8, Shape::kScalar, "", "1: near-zero area, left out"}},
       "per cell, in the cell table's order"},
      {"ranked",
       RowKind::kBin,
       {{"bin", DType::kInt32, Shape::kScalar, "", "0 = the most participating"},
        {"cells", DType::kInt64, Shape::kScalar, "", "cells in the bin"},
        {"par_mean", DType::kFloat64, Shape::kScalar, "1", "Mean(L^i || L-bar) in the bin"},
        {"share", DType::kFloat64, Shape::kScalar, "1",
         "the bin's share of sum A^i (L^i || L-bar) (= sum A^i in a periodic assembly)"}},
       "cells ranked by L^i || L-bar (paper Fig. 8)"},
      {"scalars",
       RowKind::kFrame,
       {{"cells", DType::kFloat64, Shape::kScalar, "", "cells with a gradient"},
        {"degenerate", DType::kFloat64, Shape::kScalar, "", "cells flagged degenerate"},
        {"par_mean", DType::kFloat64, Shape::kScalar, "1", ""},
        {"par_std", DType::kFloat64, Shape::kScalar, "1", ""},
        {"perp_mean", DType::kFloat64, Shape::kScalar, "1", ""},
        {"perp_std", DType::kFloat64, Shape::kScalar, "1", ""},
        {"align_mean", DType::kFloat64, Shape::kScalar, "1", ""},
        {"align_std", DType::kFloat64, Shape::kScalar, "1", ""},
        {"neg_frac", DType::kFloat64, Shape::kScalar, "1", "share of cells with L^i.L-bar < 0"},
        {"par_median", DType::kFloat64, Shape::kScalar, "1", "median of L^i || L-bar"},
        {"par_iqr", DType::kFloat64, Shape::kScalar, "1", "its interquartile range"},
        {"perp_median", DType::kFloat64, Shape::kScalar, "1", ""},
        {"perp_iqr", DType::kFloat64, Shape::kScalar, "1", ""},
        {"align_median", DType::kFloat64, Shape::kScalar, "1", ""},
        {"align_iqr", DType::kFloat64, Shape::kScalar, "1", ""},
        {"neg_area_frac", DType::kFloat64, Shape::kScalar, "1", "their share of the area"},
        {"top10_over_bottom10", DType::kFloat64, Shape::kScalar, "1",
         "Mean par of the top 10% of cells over that of the bottom 10%"},
        {"top10_over_mean", DType::kFloat64, Shape::kScalar, "1",
         "Mean par of the top 10% of cells over Mean(par): the ratio's numerator, well "
         "conditioned"},
        {"bottom10_over_mean", DType::kFloat64, Shape::kScalar, "1",
         "Mean par of the bottom 10% over Mean(par): the denominator, near 0 when the ratio "
         "blows up"},
        {"whole_fraction", DType::kFloat64, Shape::kScalar, "1",
         "smallest top fraction of cells whose contributions reach the whole"},
        {"area_mean_L", DType::kFloat64, Shape::kTensor, "1/time", "sum A^i L^i / sum A^i"},
        {"area_mean_error", DType::kFloat64, Shape::kScalar, "1",
         "|area_mean_L - L-bar| / |L-bar| (0 for a periodic assembly)"},
        {"filter_mean", DType::kFloat64, Shape::kScalar, "1/time", "Mean(L^i . Phi)"},
        {"filter_std", DType::kFloat64, Shape::kScalar, "1/time", "Std(L^i . Phi)"}},
       "per-frame statistics"},
  };
  // The bootstrap's intervals, blocks by cell centroid.
  for (auto& c : stats::interval_columns(stats::heterogeneity_interval_stats("")))
    s.outputs.back().columns.push_back(std::move(c));
  for (auto& c : stats::interval_columns({"filter_mean", "filter_std"}, "1/time"))
    s.outputs.back().columns.push_back(std::move(c));
  s.figures = {
      {"conformity",
       FigureKind::kSeries,
       "scalars",
       {"par_mean", "par_std", "perp_mean", "align_mean", "neg_frac"},
       "strain",
       "Void-cell velocity gradients against the mean field"},
      {"ranked",
       FigureKind::kCurve,
       "ranked",
       {"share"},
       "bin",
       "Share of the aligned deformation by ranked bins of cells"},
      {"filter_map",
       FigureKind::kCellMap,
       "cells",
       {"filter_norm"},
       "",
       "Void cells coloured by the microband filter Lⁱ . Phi / |L-bar|"},
  };
  return s;
}

CellGradient::CellGradient(const ParamValues& params)
    : bins_(static_cast<int>(params.get_int("bins"))),
      min_area_ratio_(params.get_float("min_area_ratio")),
      bootstrap_(stats::BootstrapSettings::from(params)) {
  const std::string& f = params.get_string("filter");
  if (f == "right")
    phi_ << 0.49, 0.41, -0.58, -0.49;
  else if (f == "left")
    phi_ << 0.49, -0.41, 0.58, -0.49;  // mirrored about the x2 axis: R Phi R, R = diag(-1, 1)
  else
    phi_ << params.get_float("phi11"), params.get_float("phi12"), params.get_float("phi21"),
        params.get_float("phi22");
}

void CellGradient::compute(const FrameInfo& frame, const InputTables& inputs,
                           OutputTables& outputs) {
  with_dimension(frame.dim, [&](auto d) { compute_d<d()>(frame, inputs, outputs); });
}

template <int D>
void CellGradient::compute_d(const FrameInfo& frame, const InputTables& inputs,
                             OutputTables& outputs) {
  using V = Eigen::Matrix<double, D, 1>;
  using M = Eigen::Matrix<double, D, D>;
  const double nan = stats::kNaN;
  const Table& particles = inputs.get("particles");
  const Table& cells = inputs.get("cells");
  const Table& vertices = inputs.get("vertices");
  const std::size_t n = particles.rows(), nc = cells.rows();
  const auto x = particles.column("position").values<double>();
  const auto vel = particles.column("velocity").values<double>();
  const auto valence = cells.column("valence").values<std::int32_t>();
  const auto first = cells.column("first").values<std::int64_t>();
  const auto vpart = vertices.column("particle").values<std::int64_t>();
  const Column& img_col = vertices.column("image");
  const auto vimg = img_col.values<std::int32_t>();
  const int ic = img_col.components();
  const M h = frame.cell.h().topLeftCorner<D, D>();
  const auto Lbar = mean_field_from(inputs.get(kMeanFieldTable), D);
  const M L = Lbar ? M(Lbar->topLeftCorner<D, D>()) : M(M::Constant(nan));
  const M hL = L * h;
  const double lnorm = L.norm();

  Table ct(RowKind::kCell, nc, D);
  auto o_L = ct.add_values<double>("L", Shape::kTensor);
  auto o_area = ct.add_values<double>("area");
  auto o_par = ct.add_values<double>("par");
  auto o_perp = ct.add_values<double>("perp");
  auto o_align = ct.add_values<double>("align");
  auto o_filter = ct.add_values<double>("filter");
  auto o_fnorm = ct.add_values<double>("filter_norm");
  auto o_deg = ct.add_values<std::uint8_t>("degenerate");
  stats::HeterogeneityStats het;
  stats::RunningStats filt;
  const stats::BlockBootstrap boot(bootstrap_, frame.cell, D, n, frame.index);
  stats::BlockedMoments filt_blocks;
  std::vector<double> pars, areas;
  M area_L = M::Zero();
  double area_total = 0.0, neg_area = 0.0, par_area = 0.0;
  std::int64_t degenerate = 0, good = 0;
  std::vector<V> p, v;
  for (std::size_t i = 0; i < nc; ++i) {
    const int m = valence[i];
    if (m < D + 1 || first[i] < 0 || static_cast<std::size_t>(first[i] + m) > vertices.rows())
      throw InputError("cell_gradient: cell " + std::to_string(i) + " has valence " +
                       std::to_string(m) + " at vertex row " + std::to_string(first[i]) +
                       "; the vertex table has " + std::to_string(vertices.rows()) + " rows");
    if (D == 3 && m != 4)
      throw InputError("cell_gradient: 3D cell " + std::to_string(i) + " has " + std::to_string(m) +
                       " corners; only tetrahedra (delaunay_cells) are "
                       "supported in 3D");
    p.resize(m);
    v.resize(m);
    double longest = 0.0;
    for (int k = 0; k < m; ++k) {
      const std::int64_t r = first[i] + k, q = vpart[r];
      if (q < 0 || static_cast<std::size_t>(q) >= n)
        throw InputError("cell_gradient: vertex row " + std::to_string(r) + " names particle row " +
                         std::to_string(q) + ", the frame has " + std::to_string(n));
      Eigen::Matrix<int, D, 1> s;
      for (int a = 0; a < D; ++a) s[a] = a < ic ? vimg[r * ic + a] : 0;
      // Corners relative to the first one: translation invariant, no 1e8 cancellation.
      const V xq = Eigen::Map<const V>(x.data() + q * D) + h * s.template cast<double>();
      p[k] = xq;
      v[k] = Eigen::Map<const V>(vel.data() + q * D) + hL * s.template cast<double>();
    }
    const V origin = p[0];
    for (auto& pk : p) pk -= origin;
    for (int k = 0; k < m; ++k) longest = std::max(longest, (p[(k + 1) % m] - p[k]).norm());
    M Li = M::Zero();
    double area = 0.0;
    if constexpr (D == 2) {
      for (int k = 0; k < m; ++k) {
        const V a = p[k], b = p[(k + 1) % m];
        area += 0.5 * (a[0] * b[1] - a[1] * b[0]);
        const V nu(b[1] - a[1], a[0] - b[0]);  // outward for a counter-clockwise walk
        Li += 0.5 * (v[k] + v[(k + 1) % m]) * nu.transpose();
      }
      Li /= area;
    } else {
      M E, W;
      for (int k = 0; k < 3; ++k) {
        E.col(k) = p[k + 1];
        W.col(k) = v[k + 1] - v[0];
      }
      area = E.determinant() / 6.0;
      Li = W * E.inverse();
    }
    o_area[i] = area;
    if (!(std::abs(area) > min_area_ratio_ * std::pow(longest, D))) {
      o_deg[i] = 1;
      ++degenerate;
      Li.setConstant(nan);
      put_tensor(o_L, i, Li);
      o_par[i] = o_perp[i] = o_align[i] = o_filter[i] = o_fnorm[i] = nan;
      continue;
    }
    ++good;
    put_tensor(o_L, i, Li);
    o_par[i] = stats::participation(Li, L);
    o_perp[i] = stats::nonconformity(Li, L);
    o_align[i] = stats::alignment(Li, L);
    double f = nan;
    if constexpr (D == 2) f = stats::inner(Li, phi_);
    o_filter[i] = f;
    o_fnorm[i] = lnorm > 0.0 ? f / lnorm : nan;
    V centroid = V::Zero();
    for (const auto& pk : p) centroid += pk;
    const V c = origin + centroid / m;
    const int block = boot.block_of(c.data());
    het.add(Li, L, block);
    filt.add(f);
    filt_blocks.add(f, block);
    pars.push_back(o_par[i]);
    areas.push_back(area);
    area_L += area * Li;
    area_total += area;
    if (o_par[i] < 0) neg_area += area;
    if (!std::isnan(o_par[i])) par_area += area;
  }

  const auto ranked = stats::ranked_bins(pars, bins_, &areas);
  Table rt(RowKind::kBin, static_cast<std::size_t>(bins_), D);
  auto r_bin = rt.add_values<std::int32_t>("bin");
  auto r_cells = rt.add_values<std::int64_t>("cells");
  auto r_mean = rt.add_values<double>("par_mean");
  auto r_share = rt.add_values<double>("share");
  for (int b = 0; b < bins_; ++b) {
    r_bin[b] = b;
    r_cells[b] = ranked.count[b];
    r_mean[b] = ranked.mean[b];
    r_share[b] = ranked.share[b];
  }
  const auto deciles = stats::ranked_bins(pars, 10);
  const M amean = area_total != 0.0 ? M(area_L / area_total) : M(M::Constant(nan));
  FrameRow row(D);
  row.add("cells", static_cast<double>(good)).add("degenerate", static_cast<double>(degenerate));
  std::vector<std::pair<std::string, double>> h_list;
  het.report(h_list, "");
  row.add(h_list)
      .add("neg_area_frac", par_area > 0.0 ? neg_area / par_area : nan)
      .add("top10_over_bottom10", deciles.mean[9] != 0.0 ? deciles.mean[0] / deciles.mean[9] : nan)
      .add("top10_over_mean", het.par.mean() != 0.0 ? deciles.mean[0] / het.par.mean() : nan)
      .add("bottom10_over_mean", het.par.mean() != 0.0 ? deciles.mean[9] / het.par.mean() : nan)
      .add("whole_fraction", ranked.whole_fraction)
      .add("area_mean_L", amean)
      .add("area_mean_error", lnorm > 0.0 ? (amean - L).norm() / lnorm : nan)
      .add("filter_mean", filt.mean())
      .add("filter_std", filt.std());
  if (boot.on()) {
    std::vector<std::pair<std::string, double>> ci;
    stats::append_intervals(ci, "", het, boot);
    const auto fi = boot.intervals(filt_blocks);
    stats::append_interval(ci, "filter_mean", fi.mean);
    stats::append_interval(ci, "filter_std", fi.std);
    row.add(ci);
  }
  outputs.set("cells", std::move(ct));
  outputs.set("ranked", std::move(rt));
  outputs.set("scalars", row.take());
}

}  // namespace granpipe::plugins
