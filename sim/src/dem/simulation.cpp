#include "granpipe_sim/dem/simulation.hpp"

#include <chrono>
#include <cmath>
#include <random>
#include <sstream>

#include "granpipe/error.hpp"
#include "granpipe_sim/dem/system.hpp"

namespace granpipe::sim::dem {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Random sequential placement without overlaps in a cube cell sized for the solid fraction.
template <int D>
System<D> sparse_packing(const Scene& s) {
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> ud(s.d_min, s.d_max), u01(0, 1);
  std::vector<double> d(static_cast<std::size_t>(s.particles));
  double sum = 0;
  for (auto& v : d) sum += (v = ud(rng));
  double solid = 0;
  for (auto& v : d) {
    v *= static_cast<double>(d.size()) / sum;  // mean diameter exactly 1
    solid += D == 2 ? kPi * v * v / 4 : kPi * v * v * v / 6;
  }
  const double L = std::pow(solid / s.solid_fraction, 1.0 / D);
  System<D> sys(Mat<D>::Identity() * L, Vec<D>::Zero(), s.material, s.skin);
  // Largest first (they are the hardest to place); a grid of cells of the largest diameter.
  std::vector<std::size_t> order(d.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return d[a] > d[b]; });
  const int g = std::max(1, static_cast<int>(L / s.d_max));
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(std::pow(g, D)));
  auto cell_of = [&](const Vec<D>& x, Eigen::Matrix<int, D, 1>& c) {
    std::size_t idx = 0;
    for (int a = D - 1; a >= 0; --a) {
      c[a] = std::min(g - 1, static_cast<int>(x[a] / L * g));
      idx = idx * static_cast<std::size_t>(g) + static_cast<std::size_t>(c[a]);
    }
    return idx;
  };
  std::vector<Vec<D>> placed(d.size());
  for (std::size_t k : order) {
    bool ok = false;
    for (int attempt = 0; attempt < 100000 && !ok; ++attempt) {
      Vec<D> x;
      for (int a = 0; a < D; ++a) x[a] = u01(rng) * L;
      Eigen::Matrix<int, D, 1> c;
      cell_of(x, c);
      ok = true;
      const int n_off = D == 2 ? 9 : 27;
      for (int o = 0; o < n_off && ok; ++o) {
        int code = o;
        std::size_t idx = 0;
        Eigen::Matrix<int, D, 1> cc;
        for (int a = 0; a < D; ++a) {
          cc[a] = ((c[a] + code % 3 - 1) % g + g) % g;
          code /= 3;
        }
        for (int a = D - 1; a >= 0; --a)
          idx = idx * static_cast<std::size_t>(g) + static_cast<std::size_t>(cc[a]);
        for (std::size_t q : grid[idx]) {
          Vec<D> dx = placed[q] - x;
          for (int a = 0; a < D; ++a) dx[a] -= L * std::nearbyint(dx[a] / L);
          if (dx.norm() < 0.5 * (d[q] + d[k])) {
            ok = false;
            break;
          }
        }
      }
      if (ok) {
        placed[k] = x;
        grid[cell_of(x, c)].push_back(k);
      }
    }
    if (!ok)
      throw InputError(s.file.string() + ": could not place particle " + std::to_string(k + 1) +
                       " without overlap at solid fraction " + std::to_string(s.solid_fraction) +
                       " (lower particles.solid_fraction)");
  }
  for (std::size_t k = 0; k < d.size(); ++k)
    sys.add(static_cast<std::int64_t>(k + 1), placed[k], 0.5 * d[k]);
  return sys;
}

template <int D>
Frame frame_of(const System<D>& s, std::int64_t index) {
  Frame f;
  f.info.index = index;
  f.info.step = s.steps;
  f.info.time = s.time;
  f.info.dim = D;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity(), L = Eigen::Matrix3d::Zero();
  h.topLeftCorner(D, D) = s.h;
  L.topLeftCorner(D, D) = s.L;
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  o.head(D) = s.origin;
  f.info.cell = Cell(D, h, o, {true, true, true});
  f.info.cell_velocity_gradient = L;
  const std::size_t n = s.x.size();
  Table& t = f.particles;
  t = Table(RowKind::kParticle, n, D);
  auto id = t.add_values<std::int64_t>(particle_col::kId);
  auto r = t.add_values<double>(particle_col::kRadius);
  auto x = t.add_values<double>(particle_col::kPosition, Shape::kVector);
  auto v = t.add_values<double>(particle_col::kVelocity, Shape::kVector);
  auto w = t.add_values<double>(particle_col::kAngularVelocity, Shape::kAxial);
  auto fc = t.add_values<double>(particle_col::kForce, Shape::kVector);
  const int wc = D == 2 ? 1 : 3;
  for (std::size_t k = 0; k < n; ++k) {
    id[k] = s.id[k];
    r[k] = s.r[k];
    const Vec<D> total = s.u[k] + s.L * (s.x[k] - s.origin);  // total velocity
    for (int a = 0; a < D; ++a) {
      x[k * D + a] = s.x[k][a];
      v[k * D + a] = total[a];
      fc[k * D + a] = s.f[k][a];
    }
    for (int a = 0; a < wc; ++a) w[k * wc + a] = s.w[k][a];
  }
  std::size_t m = 0;
  for (const auto& p : s.pairs()) m += p.overlap > 0;
  Table ct(RowKind::kContact, m, D);
  auto ci = ct.add_values<std::int64_t>(contact_col::kI);
  auto cj = ct.add_values<std::int64_t>(contact_col::kJ);
  auto cs =
      ct.add_raw(contact_col::kShift, DType::kInt32, Shape::kVector, D).values<std::int32_t>();
  auto cf = ct.add_values<double>(contact_col::kForce, Shape::kVector);
  std::size_t q = 0;
  for (const auto& p : s.pairs()) {
    if (p.overlap <= 0) continue;
    ci[q] = p.i;
    cj[q] = p.j;
    for (int a = 0; a < D; ++a) {
      cs[q * D + a] = p.n[a];
      cf[q * D + a] = p.force[a];
    }
    ++q;
  }
  f.contacts = std::move(ct);
  return f;
}

template <int D>
SimulationReport run(const Scene& scene, const SimulationSinks& sinks) {
  System<D> s = sparse_packing<D>(scene);
  s.set_threads(scene.threads);
  SimulationReport rep;
  rep.critical_dt = s.critical_time_step();
  const double dt = rep.dt = scene.time_step * rep.critical_dt;
  const double kn = scene.material.kn;
  const std::int64_t N = static_cast<std::int64_t>(s.x.size());
  auto solid_fraction = [&] {
    double v = 0;
    for (double r : s.r) v += D == 2 ? kPi * r * r : 4.0 / 3 * kPi * r * r * r;
    return v / s.volume();
  };
  // Thermo: one header, then a row every thermo_every steps and at each stage's end.
  {
    std::ostringstream h;
    h << "step,stage,time";
    const char* ax[3] = {"xx", "yy", "zz"};
    for (int a = 0; a < D; ++a) h << ",strain_" << ax[a];
    for (int a = 0; a < D; ++a)
      for (int b = a; b < D; ++b)
        h << ",stress_"
          << "xyz"[a] << "xyz"[b];
    h << ",mean_stress,unbalanced_force_ratio,kinetic_energy,contacts,coordination,solid_"
         "fraction\n";
    if (sinks.thermo) sinks.thermo(h.str());
  }
  Mat<D> h_stage = s.h;
  std::string stage_name;
  auto thermo_row = [&] {
    if (!sinks.thermo) return;
    const Mat<D> sig = s.stress();
    std::ostringstream o;
    o.precision(10);
    o << s.steps << "," << stage_name << "," << s.time;
    for (int a = 0; a < D; ++a) o << "," << s.h(a, a) / h_stage(a, a) - 1;
    for (int a = 0; a < D; ++a)
      for (int b = a; b < D; ++b) o << "," << 0.5 * (sig(a, b) + sig(b, a));
    o << "," << sig.trace() / D << "," << s.unbalanced_force_ratio() << "," << s.kinetic_energy()
      << "," << s.contacts() << ","
      << 2.0 * static_cast<double>(s.contacts()) / static_cast<double>(N) << "," << solid_fraction()
      << "\n";
    sinks.thermo(o.str());
  };
  std::int64_t frame_index = 0;
  std::int64_t pair_due = -1;      // step at which the last frame's rate pair is written
  std::int64_t last_written = -1;  // step of the last frame written
  auto emit = [&] {
    if (s.steps == last_written) return;  // a stage starts where the last one's pair ended
    if (sinks.frame) sinks.frame(frame_of(s, frame_index));
    ++frame_index;
    last_written = s.steps;
  };
  auto frame_with_pair = [&] {
    emit();
    pair_due = scene.rate_interval > 0 ? s.steps + scene.rate_interval : -1;
  };
  auto advance = [&] {
    s.step(dt);
    if (s.steps == pair_due) {
      emit();
      pair_due = -1;
    }
  };
  s.compute_forces();
  for (const Stage& g : scene.stages) {
    stage_name = g.name;
    h_stage = s.h;
    StageReport sr;
    sr.name = g.name;
    const auto started = std::chrono::steady_clock::now();
    const double mu = s.material.mu;
    if (g.friction) s.material.mu = *g.friction;
    // The servo's largest strain rate: by default 1e-4 of strain per step.
    const double rmax = g.max_rate > 0 ? g.max_rate : 1e-4 / dt;
    // Compression positive: above target -> expand (L > 0). The rate corrects a fraction
    // (gain) of the error per step through the packing's current stiffness K = (1 / D V) sum kn
    // |l|^2 (a strain e changes the stress by about K e), so that the servo neither lags on a soft
    // packing nor overshoots on a stiff one.
    const double gain = g.kind == Stage::Kind::kCompaction ? 0.02 : 0.1;
    auto servo = [&](double sigma, double target) {
      const double k = s.stiffness();
      if (!(k > 0)) return -rmax;  // no contacts yet: compress
      return std::clamp(gain * (sigma - target) / (k * dt), -rmax, rmax);
    };
    std::int64_t done = 0;
    if (g.kind == Stage::Kind::kCompaction) {
      const double target = g.mean_stress * kn;
      const std::int64_t limit = g.steps > 0 ? g.steps : 10000000;
      sr.converged = false;
      for (; done < limit; ++done) {
        const Mat<D> sig = s.stress();
        const double p = sig.trace() / D;
        if (std::abs(p - target) < g.tolerance * target &&
            s.unbalanced_force_ratio() < g.unbalanced) {
          sr.converged = true;
          break;
        }
        // Within tolerance the cell is held still so that the packing can come to rest (a
        // servo that keeps moving the walls keeps the forces out of balance); outside it the
        // servo drives the mean stress back.
        s.L = Mat<D>::Zero();
        if (std::abs(p - target) >= g.tolerance * target)
          for (int a = 0; a < D; ++a) s.L(a, a) = servo(p, target);  // isotropic
        advance();
        if (s.steps % scene.thermo_every == 0) {
          thermo_row();
          if (sinks.progress) {
            std::ostringstream st;
            st.precision(4);
            st << "mean stress " << p << " (target " << target << "), unbalanced force ratio "
               << s.unbalanced_force_ratio() << " (target " << g.unbalanced << ")";
            sinks.progress(g.name, done + 1, 0, st.str());
          }
        }
      }
      s.L = Mat<D>::Zero();
      thermo_row();
      frame_with_pair();
    } else {
      const double T = static_cast<double>(g.steps) * dt;
      std::map<int, double> target;
      const Mat<D> sig0 = s.stress();
      for (const auto& [a, v] : g.stress) target[a] = v ? *v * kn : sig0(a, a);
      for (int a = 0; a < D; ++a)
        if (target.count(a) && !(target[a] > 0))
          throw InputError(scene.file.string() + ": stage '" + g.name +
                           "': the stress to hold on axis " + std::to_string(a) +
                           " is not compressive (" + std::to_string(target[a]) +
                           "); compact first");
      frame_with_pair();
      for (; done < g.steps; ++done) {
        const Mat<D> sig = s.stress();
        s.L = Mat<D>::Zero();
        for (int a = 0; a < D; ++a) {
          if (auto e = g.strain.find(a); e != g.strain.end())
            s.L(a, a) = std::log1p(e->second) / T;  // exact for (I + L dt)^n to first order
          else if (auto t = target.find(a); t != target.end())
            s.L(a, a) = servo(sig(a, a), t->second);
        }
        advance();
        if (s.steps % scene.thermo_every == 0) {
          thermo_row();
          if (sinks.progress) sinks.progress(g.name, done + 1, g.steps, "");
        }
        if ((done + 1) % scene.frames_every == 0 && done + 1 < g.steps) frame_with_pair();
      }
      thermo_row();
      frame_with_pair();
    }
    // The last frame's rate pair.
    while (pair_due >= 0) advance();
    s.material.mu = mu;
    sr.steps = done;
    sr.mean_stress = s.stress().trace() / D;
    sr.unbalanced = s.unbalanced_force_ratio();
    sr.coordination = 2.0 * static_cast<double>(s.contacts()) / static_cast<double>(N);
    sr.solid_fraction = solid_fraction();
    sr.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    rep.stages.push_back(sr);
  }
  rep.frames = frame_index;
  rep.steps = s.steps;
  rep.neighbour_builds = s.counters().builds;
  rep.dangerous_builds = s.counters().dangerous_builds;
  return rep;
}

}  // namespace

SimulationReport run_scene(const Scene& scene, const SimulationSinks& sinks) {
  return scene.dimension == 2 ? run<2>(scene, sinks) : run<3>(scene, sinks);
}

}  // namespace granpipe::sim::dem
