#include "rotation.hpp"

#include <granpipe/block_bootstrap.hpp>
#include <granpipe/mean_field.hpp>
#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace granpipe::plugins {

MeasureSpec Rotation::spec() {
  MeasureSpec s;
  s.id = "rotation";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Particle rotation rates omega^k / |L-bar|, a sign filter for maps, statistics";
  s.doc =
      "omega^k / |L-bar| with |L-bar| the norm of the frame's mean velocity gradient "
      "(the mean_field input: by default the source's, the cell's or the fit to the "
      "velocities). 2D: "
      "omega counter-clockwise positive. 3D: the axial vector, with the sign filter and the "
      "signed statistics on one component (axis). |L-bar| = 0 or unknown: the normalised "
      "values are NaN and the raw statistics are still reported.";
  s.params = {
      {"sign",
       ParamType::kString,
       std::string("all"),
       "",
       {},
       {},
       {"all", "ccw", "cw"},
       "the particles the map shows: all, counter-clockwise only (the paper's Fig. 12), or "
       "clockwise only"},
      {"axis",
       ParamType::kInt,
       std::int64_t{3},
       "",
       1.0,
       3.0,
       {},
       "3D: the axis (1-3) whose spin component is signed"},
  };
  for (auto& p : stats::bootstrap_params()) s.params.push_back(std::move(p));
  s.inputs = {
      {"particles",
       RowKind::kParticle,
       {{"angular_velocity", DType::kFloat64, Shape::kAxial, "1/time",
         "counter-clockwise positive in 2D"},
        ports::position()},
       "the frame's particles (positions: the bootstrap's blocks)"},
      ports::attached("statistics and map over the attached particles (without it, "
                      "all particles)"),
      mean_field_port(),
  };
  s.outputs = {
      {"particles",
       RowKind::kParticle,
       {{"omega_norm", DType::kFloat64, Shape::kAxial, "1", "omega^k / |L-bar|"},
        {"magnitude", DType::kFloat64, Shape::kScalar, "1", "|omega^k| / |L-bar|"},
        {"shown", DType::kUInt8, Shape::kScalar, "",
         "1: in the set and passing the sign filter (the map's particles)"}},
       "per-particle rotation, in the frame's particle order"},
      {"scalars",
       RowKind::kFrame,
       {{"L_norm", DType::kFloat64, Shape::kScalar, "1/time", "|L-bar| (NaN if unknown)"},
        {"spin_bar", DType::kFloat64, Shape::kScalar, "1",
         "the mean field's spin (L21 - L12)/2 (3D: about axis) over |L-bar|"},
        {"omega_mean", DType::kFloat64, Shape::kScalar, "1", "Mean(omega^k)/|L-bar| (signed)"},
        {"omega_std", DType::kFloat64, Shape::kScalar, "1", "Std(omega^k)/|L-bar|"},
        {"abs_mean", DType::kFloat64, Shape::kScalar, "1", "Mean |omega^k| / |L-bar|"},
        {"abs_std", DType::kFloat64, Shape::kScalar, "1", "Std |omega^k| / |L-bar|"},
        {"abs_q90", DType::kFloat64, Shape::kScalar, "1", "90th percentile of |omega^k|/|L-bar|"},
        {"raw_mean", DType::kFloat64, Shape::kScalar, "1/time", "Mean(omega^k), unnormalised"},
        {"raw_std", DType::kFloat64, Shape::kScalar, "1/time", "Std(omega^k), unnormalised"},
        {"ccw_frac", DType::kFloat64, Shape::kScalar, "1",
         "share of the set spinning counter-clockwise (omega > 0)"},
        {"particles", DType::kFloat64, Shape::kScalar, "", "particles in the set"},
        {"shown", DType::kFloat64, Shape::kScalar, "", "particles the sign filter keeps"}},
       "per-frame statistics"},
  };
  for (auto& c :
       stats::interval_columns({"omega_mean", "omega_std", "abs_mean", "abs_std", "ccw_frac"}))
    s.outputs[1].columns.push_back(std::move(c));
  for (auto& c : stats::interval_columns({"raw_mean", "raw_std"}, "1/time"))
    s.outputs[1].columns.push_back(std::move(c));
  s.figures = {
      {"spin",
       FigureKind::kSeries,
       "scalars",
       {"omega_std", "abs_mean", "abs_q90"},
       "strain",
       "Particle spins over the mean-field rate |L-bar|"},
      {"omega",
       FigureKind::kHistogram,
       "particles",
       {"omega_norm"},
       "",
       "Particle spin over the mean-field rate, omegaᵏ / |L-bar|"},
      {"map",
       FigureKind::kParticleMap,
       "particles",
       {"omega_norm"},
       "",
       "Particle spin over the mean-field rate, omegaᵏ / |L-bar|"},
  };
  return s;
}

Rotation::Rotation(const ParamValues& params)
    : sign_(params.get_string("sign") == "ccw"  ? 1
            : params.get_string("sign") == "cw" ? -1
                                                : 0),
      axis_(static_cast<int>(params.get_int("axis")) - 1),
      bootstrap_(stats::BootstrapSettings::from(params)) {}

void Rotation::compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) {
  const int d = frame.dim;
  const Table& particles = inputs.get("particles");
  const std::size_t n = particles.rows();
  const Column& wcol = particles.column("angular_velocity");
  const int wc = wcol.components();
  const auto w = wcol.values<double>();
  const int comp = wc == 1 ? 0 : axis_;  // the signed component

  double lnorm = stats::kNaN, spin = stats::kNaN;
  if (const auto Lbar = mean_field_from(inputs.get(kMeanFieldTable), d)) {
    const Eigen::MatrixXd L = Lbar->topLeftCorner(d, d);
    lnorm = L.norm();
    // The spin about axis a: W_qp of the pair (p, q) following a cyclically.
    const int p = d == 2 ? 0 : (axis_ + 1) % 3, q = d == 2 ? 1 : (axis_ + 2) % 3;
    spin = 0.5 * (L(q, p) - L(p, q));
  }
  // |L-bar| = 0 (a frame at rest) leaves omega / |L-bar| undefined: NaN, never inf.
  const double inv = lnorm > 0.0 && std::isfinite(lnorm) ? 1.0 / lnorm : stats::kNaN;

  const std::uint8_t* attached = nullptr;
  if (const Table* c = inputs.find("coordination")) {
    if (c->rows() != n)
      throw InputError("rotation: the coordination table has " + std::to_string(c->rows()) +
                       " rows, the frame " + std::to_string(n));
    attached = c->column("attached").values<std::uint8_t>().data();
  }

  Table pt(RowKind::kParticle, n, d);
  auto o_w = pt.add_values<double>("omega_norm", Shape::kAxial);
  auto o_mag = pt.add_values<double>("magnitude");
  auto o_shown = pt.add_values<std::uint8_t>("shown");
  stats::RunningStats raw, mag;
  const stats::BlockBootstrap boot(bootstrap_, frame.cell, d, n, frame.index);
  stats::BlockedMoments raw_blocks, mag_blocks, ccw_blocks;
  const auto x = particles.column("position").values<double>();
  std::vector<double> mags;
  std::int64_t ccw = 0, shown = 0;
  for (std::size_t k = 0; k < n; ++k) {
    double m2 = 0.0;
    for (int c = 0; c < wc; ++c) {
      o_w[k * wc + c] = w[k * wc + c] * inv;
      m2 += w[k * wc + c] * w[k * wc + c];
    }
    const double wk = w[k * wc + comp];
    o_mag[k] = std::sqrt(m2) * inv;
    const bool in_set = !attached || attached[k];
    const bool pass = sign_ == 0 || (sign_ > 0 ? wk > 0.0 : wk < 0.0);
    o_shown[k] = in_set && pass;
    if (!in_set) continue;
    shown += pass;
    raw.add(wk);
    mag.add(std::sqrt(m2));
    mags.push_back(std::sqrt(m2));
    ccw += wk > 0.0;
    const int block = boot.block_of(x.data() + k * d);
    raw_blocks.add(wk, block);
    mag_blocks.add(std::sqrt(m2), block);
    if (!std::isnan(wk)) ccw_blocks.add(wk > 0.0 ? 1.0 : 0.0, block);
  }

  const double set = static_cast<double>(raw.count());
  outputs.set("particles", std::move(pt));
  std::vector<std::pair<std::string, double>> scalars = {
      {"L_norm", lnorm},
      {"spin_bar", spin * inv},
      {"omega_mean", raw.mean() * inv},
      {"omega_std", raw.std() * inv},
      {"abs_mean", mag.mean() * inv},
      {"abs_std", mag.std() * inv},
      {"abs_q90", stats::quantile(std::move(mags), 0.9) * inv},
      {"raw_mean", raw.mean()},
      {"raw_std", raw.std()},
      {"ccw_frac", set > 0 ? static_cast<double>(ccw) / set : stats::kNaN},
      {"particles", set},
      {"shown", static_cast<double>(shown)},
  };
  if (boot.on()) {
    // Intervals of the normalised statistics: those of the raw ones over |L-bar|.
    const auto r = boot.intervals(raw_blocks), m = boot.intervals(mag_blocks);
    auto scaled = [&](stats::Interval i) { return stats::Interval{i.lo * inv, i.hi * inv}; };
    stats::append_interval(scalars, "omega_mean", scaled(r.mean));
    stats::append_interval(scalars, "omega_std", scaled(r.std));
    stats::append_interval(scalars, "abs_mean", scaled(m.mean));
    stats::append_interval(scalars, "abs_std", scaled(m.std));
    stats::append_interval(scalars, "raw_mean", r.mean);
    stats::append_interval(scalars, "raw_std", r.std);
    stats::append_interval(scalars, "ccw_frac", boot.intervals(ccw_blocks).mean);
  }
  outputs.set("scalars", make_frame_scalars(scalars));
}

}  // namespace granpipe::plugins
