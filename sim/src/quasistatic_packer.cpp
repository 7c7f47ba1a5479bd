#include "granpipe_sim/quasistatic_packer.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>

#include "granpipe/error.hpp"

namespace granpipe::sim {

namespace {

using Vec = Eigen::Vector2d;

/// Soft frictionless disks in an orthogonal periodic box, relaxed by FIRE.
class Packing {
 public:
  Packing(const PackerOptions& o) : o_(o) {
    if (o.particles < 1)
      throw InputError("packer: particles must be >= 1 (got " + std::to_string(o.particles) + ")");
    if (!(o.d_max >= o.d_min && o.d_min > 0)) throw InputError("packer: need 0 < d_min <= d_max");
    std::mt19937_64 rng(o.seed);
    std::uniform_real_distribution<double> ud(o.d_min, o.d_max), u01(0.0, 1.0);
    r_.resize(o.particles);
    double dsum = 0;
    for (auto& r : r_) {
      r = 0.5 * ud(rng);
      dsum += 2 * r;
    }
    // D-bar is the sample's mean diameter: rescale so it is exactly 1 (the range ratio stays).
    const double scale = o.particles / dsum;
    double solid = 0;
    for (auto& r : r_) {
      r *= scale;
      solid += M_PI * r * r;
      rmax_ = std::max(rmax_, r);
    }
    L_ = Vec::Constant(std::sqrt(solid / o.initial_solid_fraction));
    x_.resize(o.particles);
    for (auto& x : x_) x = Vec(u01(rng) * L_[0], u01(rng) * L_[1]);
    v_.assign(o.particles, Vec::Zero());
    f_.assign(o.particles, Vec::Zero());
  }

  /// Affine strain of the box and positions by (e1, e2).
  void strain(double e1, double e2) {
    L_[0] *= 1 + e1;
    L_[1] *= 1 + e2;
    for (auto& x : x_) {
      x[0] *= 1 + e1;
      x[1] *= 1 + e2;
    }
    pairs_valid_ = false;
  }

  /// FIRE minimisation to max |net force| < tol * mean contact force. Returns steps taken.
  long long relax(double tol) {
    const double dt0 = 0.1, dtmax = 0.5, finc = 1.1, fdec = 0.5, a0 = 0.1, fa = 0.99;
    const int nmin = 5;
    double dt = dt0, alpha = a0;
    int since_neg = 0;
    for (auto& v : v_) v.setZero();
    long long steps = 0;
    for (; steps < o_.max_fire_steps; ++steps) {
      forces();
      double fmax = 0;
      for (const auto& f : f_) fmax = std::max(fmax, f.norm());
      // Relative to the target contact force p D-bar (D-bar = 1), not the current mean force:
      // an unjamming state's mean force tends to 0 and would never meet a relative bound.
      if (contacts_ == 0 ||
          fmax < tol * std::max(mean_contact_force_, o_.target_mean_stress * o_.kn))
        break;
      double P = 0, vn = 0, fn = 0;
      for (size_t k = 0; k < x_.size(); ++k) {
        P += f_[k].dot(v_[k]);
        vn += v_[k].squaredNorm();
        fn += f_[k].squaredNorm();
      }
      vn = std::sqrt(vn);
      fn = std::sqrt(fn);
      if (P > 0) {
        for (size_t k = 0; k < x_.size(); ++k)
          v_[k] = (1 - alpha) * v_[k] + alpha * vn / fn * f_[k];
        if (++since_neg > nmin) {
          dt = std::min(dt * finc, dtmax);
          alpha *= fa;
        }
      } else {
        since_neg = 0;
        dt *= fdec;
        alpha = a0;
        for (auto& v : v_) v.setZero();
      }
      for (size_t k = 0; k < x_.size(); ++k) {
        v_[k] += f_[k] * dt;  // unit masses: this is a minimiser, not dynamics
        const Vec dx = v_[k] * dt;
        x_[k] += dx;
        moved_[k] += dx;
      }
    }
    wrap();
    forces();
    return steps;
  }

  double mean_stress() const { return 0.5 * (sigma_(0, 0) + sigma_(1, 1)); }
  double solid_fraction() const {
    double s = 0;
    for (double r : r_) s += M_PI * r * r;
    return s / (L_[0] * L_[1]);
  }
  int contacts() const { return contacts_; }
  double mean_overlap() const { return contacts_ ? overlap_sum_ / contacts_ : 0.0; }

  Frame frame(std::int64_t step, double time, double rate11, double rate22) const {
    Frame fr;
    fr.info.step = step;
    fr.info.time = time;
    fr.info.dim = 2;
    fr.info.cell = Cell::orthogonal(2, Eigen::Vector3d::Zero(), Eigen::Vector3d(L_[0], L_[1], 1.0),
                                    {true, true, false});
    Eigen::Matrix3d l = Eigen::Matrix3d::Zero();
    l(0, 0) = rate11;
    l(1, 1) = rate22;
    fr.info.cell_velocity_gradient = l;
    const size_t n = x_.size();
    fr.particles = Table(RowKind::kParticle, n, 2);
    auto id = fr.particles.add_values<std::int64_t>(particle_col::kId);
    auto rad = fr.particles.add_values<double>(particle_col::kRadius);
    auto pos = fr.particles.add_values<double>(particle_col::kPosition, Shape::kVector);
    auto frc = fr.particles.add_values<double>(particle_col::kForce, Shape::kVector);
    for (size_t k = 0; k < n; ++k) {
      id[k] = static_cast<std::int64_t>(k + 1);
      rad[k] = r_[k];
      pos[2 * k] = x_[k][0];
      pos[2 * k + 1] = x_[k][1];
      frc[2 * k] = f_[k][0];
      frc[2 * k + 1] = f_[k][1];
    }
    std::vector<std::array<double, 2>> cf;
    std::vector<std::array<std::int64_t, 2>> ij;
    std::vector<std::array<std::int32_t, 2>> sh;
    for (const auto& [a, b] : pairs_) {
      Vec d = x_[b] - x_[a];
      std::array<std::int32_t, 2> s{};
      for (int q = 0; q < 2; ++q) {
        s[q] = -static_cast<std::int32_t>(std::nearbyint(d[q] / L_[q]));
        d[q] += s[q] * L_[q];
      }
      const double dist = d.norm(), delta = r_[a] + r_[b] - dist;
      if (delta <= 0) continue;
      const Vec f = o_.kn * delta * d / dist;  // force a exerts on b (repulsive: along a->b)
      cf.push_back({f[0], f[1]});
      ij.push_back({static_cast<std::int64_t>(a), static_cast<std::int64_t>(b)});
      sh.push_back(s);
    }
    Table ct(RowKind::kContact, ij.size(), 2);
    auto ci = ct.add_values<std::int64_t>(contact_col::kI);
    auto cj = ct.add_values<std::int64_t>(contact_col::kJ);
    auto cs =
        ct.add_raw(contact_col::kShift, DType::kInt32, Shape::kVector, 2).values<std::int32_t>();
    auto cfo = ct.add_values<double>(contact_col::kForce, Shape::kVector);
    for (size_t k = 0; k < ij.size(); ++k) {
      ci[k] = ij[k][0];
      cj[k] = ij[k][1];
      for (int q = 0; q < 2; ++q) {
        cs[2 * k + q] = sh[k][q];
        cfo[2 * k + q] = cf[k][q];
      }
    }
    fr.contacts = std::move(ct);
    return fr;
  }

 private:
  void wrap() {
    for (auto& x : x_)
      for (int q = 0; q < 2; ++q) x[q] -= std::floor(x[q] / L_[q]) * L_[q];
  }

  /// Verlet pair list within r_a + r_b + skin, rebuilt when some particle moved > skin/2.
  void build_pairs() {
    wrap();
    pairs_.clear();
    const double reach = 2 * rmax_ + skin_;
    const int nx = std::max(1, static_cast<int>(L_[0] / reach)),
              ny = std::max(1, static_cast<int>(L_[1] / reach));
    const size_t n = x_.size();
    auto consider = [&](size_t a, size_t b) {
      Vec d = x_[b] - x_[a];
      for (int q = 0; q < 2; ++q) d[q] -= std::nearbyint(d[q] / L_[q]) * L_[q];
      if (d.norm() < r_[a] + r_[b] + skin_) pairs_.emplace_back(a, b);
    };
    if (nx < 3 || ny < 3) {  // few cells: every pair (minimum image) is simplest and exact
      for (size_t a = 0; a < n; ++a)
        for (size_t b = a + 1; b < n; ++b) consider(a, b);
    } else {
      std::vector<std::vector<size_t>> cells(nx * ny);
      for (size_t k = 0; k < n; ++k) {
        const int cx = std::min(nx - 1, static_cast<int>(x_[k][0] / L_[0] * nx));
        const int cy = std::min(ny - 1, static_cast<int>(x_[k][1] / L_[1] * ny));
        cells[cy * nx + cx].push_back(k);
      }
      for (int cy = 0; cy < ny; ++cy)
        for (int cx = 0; cx < nx; ++cx)
          for (size_t a : cells[cy * nx + cx])
            for (int oy = -1; oy <= 1; ++oy)
              for (int ox = -1; ox <= 1; ++ox)
                for (size_t b : cells[((cy + oy + ny) % ny) * nx + (cx + ox + nx) % nx])
                  if (a < b) consider(a, b);
    }
    moved_.assign(n, Vec::Zero());
    pairs_valid_ = true;
  }

  void forces() {
    double maxmove = 0;
    for (const auto& m : moved_) maxmove = std::max(maxmove, m.norm());
    if (!pairs_valid_ || moved_.size() != x_.size() || maxmove > 0.5 * skin_) build_pairs();
    for (auto& f : f_) f.setZero();
    sigma_.setZero();
    contacts_ = 0;
    overlap_sum_ = 0;
    double fsum = 0;
    for (const auto& [a, b] : pairs_) {
      Vec d = x_[b] - x_[a];
      for (int q = 0; q < 2; ++q) d[q] -= std::nearbyint(d[q] / L_[q]) * L_[q];
      const double dist = d.norm(), delta = r_[a] + r_[b] - dist;
      if (delta <= 0) continue;
      const Vec f = o_.kn * delta * d / dist;
      f_[b] += f;
      f_[a] -= f;
      sigma_ += d * f.transpose();
      ++contacts_;
      overlap_sum_ += delta;
      fsum += f.norm();
    }
    sigma_ /= L_[0] * L_[1];
    mean_contact_force_ = contacts_ ? fsum / contacts_ : 0.0;
  }

  PackerOptions o_;
  std::vector<double> r_;
  std::vector<Vec> x_, v_, f_, moved_;
  std::vector<std::pair<size_t, size_t>> pairs_;
  bool pairs_valid_ = false;
  Vec L_;
  double rmax_ = 0, skin_ = 0.3;
  Eigen::Matrix2d sigma_ = Eigen::Matrix2d::Zero();
  int contacts_ = 0;
  double overlap_sum_ = 0, mean_contact_force_ = 0;
};

}  // namespace

PackerReport run_quasistatic_packer(const PackerOptions& o, const FrameSink& sink) {
  if (o.shear_frames < 0) throw InputError("packer: shear_frames must be >= 0");
  Packing p(o);
  PackerReport rep;
  const double target = o.target_mean_stress * o.kn;
  // Isotropic compaction: strain in steps until the relaxed mean stress is within 5% of the
  // target, halving the step (and backing off) whenever it overshoots.
  // Intermediate states need only a coarse equilibrium; written frames get the tight one.
  const double coarse = std::max(1e-2, o.force_tolerance);
  double step = o.compaction_step;
  rep.fire_steps += p.relax(coarse);
  for (int iter = 0; iter < 100000; ++iter) {
    double s = p.mean_stress();
    if (s >= 0.95 * target && s <= 1.05 * target) {
      rep.fire_steps += p.relax(o.force_tolerance);  // accept only a tightly relaxed state
      s = p.mean_stress();
      if (s >= 0.95 * target && s <= 1.05 * target) break;
    }
    if (s > 1.05 * target) {
      step *= 0.5;
      p.strain(step, step);
    } else {
      p.strain(-step, -step);
    }
    rep.fire_steps += p.relax(coarse);
  }
  const double de22 = o.shear_frames > 0 ? o.final_strain / o.shear_frames : 0.0;
  // One time unit per frame: the cell's velocity gradient is the strain increment per frame.
  auto emit = [&](int k) {
    sink(p.frame(rep.fire_steps, static_cast<double>(k), -de22, de22));
    ++rep.frames;
  };
  emit(0);
  for (int k = 1; k <= o.shear_frames; ++k) {
    p.strain(-de22, de22);
    rep.fire_steps += p.relax(o.force_tolerance);
    emit(k);
  }
  rep.solid_fraction = p.solid_fraction();
  rep.mean_stress = p.mean_stress();
  rep.coordination = 2.0 * p.contacts() / o.particles;
  rep.mean_overlap = p.mean_overlap();
  return rep;
}

}  // namespace granpipe::sim
