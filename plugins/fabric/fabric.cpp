#include "fabric.hpp"

#include <granpipe/graph.hpp>
#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace granpipe::plugins {

MeasureSpec Fabric::spec() {
  MeasureSpec s;
  s.id = "fabric";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Local fabric F^k, assembly fabric F-bar (trace 1) and their anisotropies";
  s.doc =
      "F^k = (1/n^k) sum_j eta^j (x) eta^j over the particle's edges in the attached graph, "
      "eta^j the unit branch vector (through the periodic image the contact joins). F-bar = "
      "(1/N_c) sum over contacts of eta (x) eta, the contact-weighted mean of F^k, trace 1 "
      "(the paper's eq:Fbar divides by 2 N_eff instead, trace n_eff/2; MEASURES.md explains "
      "the choice). alpha^k = beta(F^k), alpha_bar = beta(F-bar), beta(T) = |T'|/sqrt(2) "
      "(eq:beta). Statistics over the particles of the graph.";
  s.params = stats::bootstrap_params();
  s.inputs = {
      {"particles", RowKind::kParticle, {ports::position()}, "the frame's particles"},
      ports::graph(),
  };
  s.outputs = {
      {"particles",
       RowKind::kParticle,
       {{"fabric", DType::kFloat64, Shape::kTensor, "1", "F^k (NaN off the graph)"},
        {"alpha", DType::kFloat64, Shape::kScalar, "1", "alpha^k = beta(F^k) (NaN off the graph)"},
        {"n", DType::kInt32, Shape::kScalar, "contacts", "n^k, edges in the graph"}},
       "local fabric, in the frame's particle order"},
      {"scalars",
       RowKind::kFrame,
       {{"fabric", DType::kFloat64, Shape::kTensor, "1", "F-bar, trace 1"},
        {"eigenvalues", DType::kFloat64, Shape::kVector, "1", "of F-bar, largest first"},
        {"direction", DType::kFloat64, Shape::kVector, "1",
         "unit major principal direction of F-bar (largest component positive; NaN when "
         "F-bar is isotropic)"},
        {"direction_deg", DType::kFloat64, Shape::kScalar, "degree",
         "2D: angle of the major direction from x1, in [0, 180); NaN in 3D or isotropic"},
        {"alpha_bar", DType::kFloat64, Shape::kScalar, "1", "beta(F-bar)"},
        {"alpha_mean", DType::kFloat64, Shape::kScalar, "1", "Mean(alpha^k)"},
        {"alpha_std", DType::kFloat64, Shape::kScalar, "1", "Std(alpha^k), population"},
        {"alpha_cov", DType::kFloat64, Shape::kScalar, "1", "Std/Mean of alpha^k"},
        {"particles", DType::kFloat64, Shape::kScalar, "", "particles on the graph"},
        {"contacts", DType::kFloat64, Shape::kScalar, "", "N_c, contacts of the graph"}},
       "per-frame statistics"},
  };
  for (auto& c : stats::interval_columns({"alpha_mean", "alpha_std", "alpha_cov"}))
    s.outputs[1].columns.push_back(std::move(c));
  s.figures = {
      {"anisotropy",
       FigureKind::kSeries,
       "scalars",
       {"alpha_bar", "alpha_mean", "alpha_std"},
       "strain",
       "Fabric anisotropy of the average fabric, and Mean and Std of the local alphaᵏ"},
      {"alpha",
       FigureKind::kHistogram,
       "particles",
       {"alpha"},
       "",
       "Local fabric anisotropy alphaᵏ"},
      {"map",
       FigureKind::kParticleMap,
       "particles",
       {"alpha"},
       "",
       "Local fabric anisotropy alphaᵏ"},
  };
  return s;
}

Fabric::Fabric(const ParamValues& params) : bootstrap_(stats::BootstrapSettings::from(params)) {}

void Fabric::compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) {
  with_dimension(frame.dim, [&](auto d) { compute_d<d()>(frame, inputs, outputs); });
}

template <int D>
void Fabric::compute_d(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) {
  using V = Eigen::Matrix<double, D, 1>;
  using M = Eigen::Matrix<double, D, D>;
  const Table& particles = inputs.get("particles");
  const std::size_t n = particles.rows();
  const GraphView g(inputs.get("graph"), n);
  const auto x = particles.column("position").values<double>();

  Table pt(RowKind::kParticle, n, D);
  auto fk = pt.add_values<double>("fabric", Shape::kTensor);
  auto alpha = pt.add_values<double>("alpha");
  auto deg = pt.add_values<std::int32_t>("n");
  M sum = M::Zero();
  stats::RunningStats alpha_stats;
  const stats::BlockBootstrap boot(bootstrap_, frame.cell, D, n, frame.index);
  stats::BlockedMoments alpha_blocks;
  std::int64_t on_graph = 0;
  for (std::size_t k = 0; k < n; ++k) {
    M f = M::Zero();
    for (std::int64_t e = g.begin(k); e < g.end(k); ++e) {
      const V l = g.template branch<D>(e, x, frame.cell);
      const double len = l.norm();
      if (!(len > 0.0) || !std::isfinite(len))
        throw InputError("fabric: graph edge " + std::to_string(e) + " (particle rows " +
                         std::to_string(g.src(e)) + " -> " + std::to_string(g.dst(e)) +
                         ") has a branch vector of length " + std::to_string(len) +
                         ": no direction");
      const V eta = l / len;
      f += eta * eta.transpose();
    }
    deg[k] = g.degree(k);
    sum += f;
    double a = stats::kNaN;
    if (deg[k] > 0) {
      f /= static_cast<double>(deg[k]);
      a = anisotropy<D>(f);
      ++on_graph;
    } else {
      f.setConstant(stats::kNaN);
    }
    alpha[k] = a;
    alpha_stats.add(a);
    if (deg[k] > 0) alpha_blocks.add(a, boot.block_of(x.data() + k * D));
    put_tensor(fk, k, f);
  }

  // Each contact appears as two directed edges with the same eta (x) eta.
  const double edges = static_cast<double>(g.edges());
  M fbar = edges > 0 ? M(sum / edges) : M(M::Constant(stats::kNaN));
  V eig = V::Constant(stats::kNaN), dir = V::Constant(stats::kNaN);
  double dir_deg = stats::kNaN, alpha_bar = stats::kNaN;
  if (edges > 0) {
    fbar = 0.5 * (fbar + fbar.transpose());  // exactly symmetric for the eigensolver
    alpha_bar = anisotropy<D>(fbar);
    Eigen::SelfAdjointEigenSolver<M> es(fbar);
    eig = es.eigenvalues().reverse();
    // A direction exists only when F-bar is anisotropic beyond the precision of its input:
    // branch vectors of particles 1e8 from the origin carry relative errors near 1e-8.
    if (eig[0] - eig[1] > 1e-6 * std::abs(eig[0])) {
      dir = es.eigenvectors().col(D - 1);
      Eigen::Index big = 0;
      dir.cwiseAbs().maxCoeff(&big);
      if (dir[big] < 0) dir = -dir;
      if constexpr (D == 2) {
        dir_deg = std::atan2(dir[1], dir[0]) * 180.0 / std::numbers::pi;
        if (dir_deg < 0) dir_deg += 180.0;
        if (dir_deg >= 180.0) dir_deg -= 180.0;
      }
    }
  }

  outputs.set("particles", std::move(pt));
  FrameRow row(D);
  row.add("fabric", fbar)
      .add("eigenvalues", eig)
      .add("direction", dir)
      .add("direction_deg", dir_deg)
      .add("alpha_bar", alpha_bar)
      .add("alpha_mean", alpha_stats.mean())
      .add("alpha_std", alpha_stats.std())
      .add("alpha_cov", alpha_stats.cov())
      .add("particles", static_cast<double>(on_graph))
      .add("contacts", edges / 2.0);
  if (boot.on()) {
    std::vector<std::pair<std::string, double>> ci;
    const auto i = boot.intervals(alpha_blocks);
    stats::append_interval(ci, "alpha_mean", i.mean);
    stats::append_interval(ci, "alpha_std", i.std);
    stats::append_interval(ci, "alpha_cov", i.cov);
    row.add(ci);
  }
  outputs.set("scalars", row.take());
}

}  // namespace granpipe::plugins
