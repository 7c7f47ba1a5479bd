#include "granpipe_sim/dem/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "granpipe/error.hpp"
#include "granpipe_sim/dem/fire.hpp"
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

/// The system of an existing packing (a scene's `initial:`): the frame's cell and particles,
/// their velocities (the frame's total velocity: the cell is at rest as the run starts) and
/// spins (and accumulated rotations, a granpipe trajectory's) where it has them; contact
/// histories start at zero. The skin is the scene's times
/// the packing's mean diameter, as the random start's lengths are in mean diameters.
template <int D>
System<D> packing_from(const Frame& f, const Scene& s) {
  const std::string where = s.initial ? s.initial->where + ": " + s.initial->from.string() : "";
  auto fail = [&](const std::string& what) { throw InputError(where + ": " + what); };
  if (f.info.dim != D)
    fail("the packing is " + std::to_string(f.info.dim) + "D, the scene " + std::to_string(D) +
         "D (particles.dimension)");
  for (int a = 0; a < D; ++a)
    if (!f.info.cell.periodic(a))
      fail(std::string("the cell is not periodic along ") + "xyz"[a] +
           ": granpipe's DEM runs in a fully periodic cell");
  const Table& t = f.particles;
  if (t.rows() == 0) fail("the frame has no particles");
  const Column* rc = t.find(particle_col::kRadius);
  if (!rc)
    fail(
        "the frame has no 'radius' column (a LAMMPS dump needs radius or diameter among its "
        "columns)");
  const auto id = t.column(particle_col::kId).values<std::int64_t>();
  const auto rad = rc->values<double>();
  const auto x = t.column(particle_col::kPosition).values<double>();
  const Column* vc = t.find(particle_col::kVelocity);
  const Column* wc = t.find(particle_col::kAngularVelocity);
  const Column* rc_rot = t.find(particle_col::kRotation);  // a granpipe trajectory's: carried on
  double mean_d = 0;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    if (!(rad[k] > 0) || !std::isfinite(rad[k]))
      fail("particle id " + std::to_string(id[k]) + " has radius " + std::to_string(rad[k]) +
           ": a radius must be positive and finite");
    mean_d += 2 * rad[k];
  }
  mean_d /= static_cast<double>(t.rows());
  const Mat<D> h = f.info.cell.h().topLeftCorner<D, D>();
  const Vec<D> origin = f.info.cell.origin().head<D>();
  System<D> sys(h, origin, s.material, s.skin * mean_d);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const Vec<D> xk = Eigen::Map<const Vec<D>>(x.data() + k * D);
    if (!xk.allFinite()) fail("particle id " + std::to_string(id[k]) + " has no finite position");
    sys.add(id[k], xk, rad[k]);
    if (vc) sys.u[k] = Eigen::Map<const Vec<D>>(vc->values<double>().data() + k * D);
    if (wc && wc->components() == Spin<D>::RowsAtCompileTime)
      sys.w[k] = Eigen::Map<const Spin<D>>(wc->values<double>().data() + k * wc->components());
    if (rc_rot && rc_rot->components() == Spin<D>::RowsAtCompileTime)
      sys.rotation[k] =
          Eigen::Map<const Spin<D>>(rc_rot->values<double>().data() + k * rc_rot->components());
    if (!sys.u[k].allFinite() || !sys.w[k].allFinite())
      fail("particle id " + std::to_string(id[k]) + " has a velocity that is not finite");
    if (!sys.rotation[k].allFinite())
      fail("particle id " + std::to_string(id[k]) + " has a rotation that is not finite");
  }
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
  // Rows in increasing id, whatever order the system keeps its particles in (it re-sorts
  // them in space): a trajectory's frames then list the same particles in the same rows, as
  // readers that pair frames (finite differences) need.
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return s.id[a] < s.id[b]; });
  std::vector<std::int64_t> row_of(n);
  for (std::size_t q = 0; q < n; ++q) row_of[order[q]] = static_cast<std::int64_t>(q);
  Table& t = f.particles;
  t = Table(RowKind::kParticle, n, D);
  auto id = t.add_values<std::int64_t>(particle_col::kId);
  auto r = t.add_values<double>(particle_col::kRadius);
  auto x = t.add_values<double>(particle_col::kPosition, Shape::kVector);
  auto v = t.add_values<double>(particle_col::kVelocity, Shape::kVector);
  auto w = t.add_values<double>(particle_col::kAngularVelocity, Shape::kAxial);
  auto rot = t.add_values<double>(particle_col::kRotation, Shape::kAxial);
  auto fc = t.add_values<double>(particle_col::kForce, Shape::kVector);
  const int wc = D == 2 ? 1 : 3;
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t k = order[q];
    id[q] = s.id[k];
    r[q] = s.r[k];
    const Vec<D> total = s.u[k] + s.L * (s.x[k] - s.origin);  // total velocity
    for (int a = 0; a < D; ++a) {
      x[q * D + a] = s.x[k][a];
      v[q * D + a] = total[a];
      fc[q * D + a] = s.f[k][a];
    }
    for (int a = 0; a < wc; ++a) {
      w[q * wc + a] = s.w[k][a];
      rot[q * wc + a] = s.rotation[k][a];
    }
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
    ci[q] = row_of[static_cast<std::size_t>(p.i)];
    cj[q] = row_of[static_cast<std::size_t>(p.j)];
    for (int a = 0; a < D; ++a) {
      cs[q * D + a] = p.n[a];
      cf[q * D + a] = p.force[a];
    }
    ++q;
  }
  f.contacts = std::move(ct);
  return f;
}

/// Every field of a stage report, in the checkpoint's order (one list for writing and reading).
template <class Report, class Visit>
void stage_report_fields(Report& r, Visit&& visit) {
  visit(r.name);
  visit(r.steps);
  visit(r.converged);
  visit(r.mean_stress);
  visit(r.unbalanced);
  visit(r.coordination);
  visit(r.solid_fraction);
  visit(r.seconds);
  visit(r.dt);
  visit(r.critical_dt);
  visit(r.relaxations);
  visit(r.relax_steps);
  visit(r.unrelaxed);
  visit(r.relaxed_unbalanced_mean);
  visit(r.relaxed_unbalanced_max);
}

constexpr const char* kCheckpointMagic = "granpipe-dem-checkpoint";
// 2: checksummed sections; 3: FIRE's state; 4: a quasi-static loading's relaxation state
constexpr std::uint32_t kCheckpointVersion = 4;

/// One run of a scene: the system and the protocol's own state (stage, steps done in it,
/// frames emitted, the rate pair due, the stress targets), all of which a checkpoint holds.
template <int D>
class Run {
 public:
  Run(const Scene& scene, const SimulationSinks& sinks, const CheckpointOptions& ck,
      const Frame* initial)
      : scene_(scene),
        sinks_(sinks),
        ck_(ck),
        initial_(initial),
        s_(Mat<D>::Identity(), Vec<D>::Zero(), scene.material, scene.skin) {}

  SimulationReport operator()() {
    if (ck_.resume) {
      s_.set_spatial_order(true);  // before the load: a loaded list is not re-sorted
      load_checkpoint();
    } else {
      if (scene_.initial && !initial_)
        throw InternalError("run_scene: the scene starts from " + scene_.initial->from.string() +
                            " but no packing was given");
      s_ = initial_ ? packing_from<D>(*initial_, scene_) : sparse_packing<D>(scene_);
      if (scene_.min_mass > 0 && !s_.m.empty()) {
        const double mean =
            std::accumulate(s_.m.begin(), s_.m.end(), 0.0) / static_cast<double>(s_.m.size());
        rep_.raised_mass = scene_.min_mass * mean;
        rep_.masses_raised = static_cast<std::int64_t>(s_.raise_masses_to(rep_.raised_mass));
      }
      write_thermo_header();
      // The pair loop runs from cache when particles near in space are near in memory.
      s_.set_spatial_order(true);
      s_.compute_forces();
    }
    s_.set_threads(scene_.threads);
    for (; stage_ < scene_.stages.size(); ++stage_) run_stage(scene_.stages[stage_]);
    rep_.frames = frame_index_;
    rep_.steps = s_.steps;
    rep_.neighbour_builds = s_.counters().builds;
    rep_.dangerous_builds = s_.counters().dangerous_builds;
    return rep_;
  }

 private:
  std::int64_t particles() const { return static_cast<std::int64_t>(s_.x.size()); }

  double solid_fraction() const {
    double v = 0;
    for (double r : s_.r) v += D == 2 ? kPi * r * r : 4.0 / 3 * kPi * r * r * r;
    return v / s_.volume();
  }

  void write_thermo_header() {
    if (!sinks_.thermo) return;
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
    sinks_.thermo(h.str());
  }

  // A row every thermo_every steps and at each stage's end.
  void thermo_row(const Stage& g) {
    if (!sinks_.thermo) return;
    const Mat<D> sig = s_.stress();
    std::ostringstream o;
    o.precision(10);
    o << s_.steps << "," << g.name << "," << s_.time;
    for (int a = 0; a < D; ++a) o << "," << s_.h(a, a) / h_stage_(a, a) - 1;
    for (int a = 0; a < D; ++a)
      for (int b = a; b < D; ++b) o << "," << 0.5 * (sig(a, b) + sig(b, a));
    o << "," << sig.trace() / D << "," << s_.unbalanced_force_ratio() << "," << s_.kinetic_energy()
      << "," << s_.contacts() << ","
      << 2.0 * static_cast<double>(s_.contacts()) / static_cast<double>(particles()) << ","
      << solid_fraction() << "\n";
    sinks_.thermo(o.str());
  }

  void emit() {
    if (s_.steps == last_written_) return;  // a stage starts where the last one's pair ended
    if (sinks_.frame) {
      Frame f = frame_of(s_, frame_index_);
      f.info.step -= clock_.steps;
      f.info.time -= clock_.time;
      sinks_.frame(f);
    }
    ++frame_index_;
    last_written_ = s_.steps;
  }
  void frame_with_pair() {
    emit();
    // A quasi-static loading's pair is rate_interval loading steps later, once relaxed.
    if (relaxed_)
      pair_due_loading_ = scene_.rate_interval > 0 ? done_ + scene_.rate_interval : -1;
    else
      pair_due_ = scene_.rate_interval > 0 ? s_.steps + scene_.rate_interval : -1;
  }
  void advance() { advance(dt_); }
  void advance(double dt, const VelocityMix& mix = {}) {
    s_.step(dt, mix);
    check_motion();
    if (s_.steps == pair_due_) {
      emit();
      pair_due_ = -1;
    }
  }

  /// A blow-up (an unstable time step, a strain too fast for the packing) stops the run at
  /// the step it shows in: a particle that moves more than the skin in one step leaves
  /// contacts unseen, and every number after it is wrong.
  void check_motion() const {
    const double move = s_.last_step_largest_move();
    if (move <= s_.skin) return;
    std::ostringstream o;
    o << scene_.file.string() << ": stage '" << scene_.stages[stage_].name << "', step " << s_.steps
      << ": the integration blew up: a particle moved " << move
      << " (x mean diameter) in one step, more than the Verlet skin " << s_.skin
      << " (kinetic energy " << s_.kinetic_energy()
      << "); use a smaller time_step, more local_damping or a slower strain";
    throw ComputeError(o.str());
  }

  void run_stage(const Stage& g) {
    const auto started = std::chrono::steady_clock::now();
    relaxed_ = g.kind == Stage::Kind::kLoading && g.relax_every > 0;
    if (!resuming_) {
      // The stage's set-up; a resumed stage has it from the checkpoint.
      h_stage_ = s_.h;
      done_ = 0;
      elapsed_before_ = 0;
      relax_done_ = -1;
      pair_due_loading_ = -1;
      tally_ = RelaxTally{};
      s_.material.mu = g.friction ? *g.friction : scene_.material.mu;
      s_.material.local_damping =
          g.local_damping ? *g.local_damping : scene_.material.local_damping;
      s_.material.gn = g.normal_damping ? *g.normal_damping : scene_.material.gn;
      // FIRE replaces local damping: both would fight over the same velocities.
      if (g.relaxation == Stage::Relaxation::kFire) s_.material.local_damping = 0;
      fire_ = FireState{};
      // Each stage's step from its own critical step: a frictionless compaction may take a
      // step sqrt(1 + m r^2 / I) longer (sqrt 3 for disks) than a frictional stage.
      critical_dt_ = s_.critical_time_step();
      dt_ = scene_.time_step * critical_dt_;
      target_.clear();
      if (g.kind == Stage::Kind::kLoading) {
        const Mat<D> sig0 = s_.stress();
        for (const auto& [a, v] : g.stress)
          target_[a] = v ? *v * scene_.material.stress_unit() : sig0(a, a);
        for (const auto& [a, t] : target_)
          if (!(t > 0))
            throw InputError(scene_.file.string() + ": stage '" + g.name +
                             "': the stress to hold on axis " + std::to_string(a) +
                             " is not compressive (" + std::to_string(t) + "); compact first");
        frame_with_pair();
      }
    }
    resuming_ = false;
    // FIRE reads its sums before every step: gathered in the force pass (set here too after
    // a resume; the sums are the same bit for bit either way).
    s_.set_track_power(g.relaxation == Stage::Relaxation::kFire);
    started_ = started;
    StageReport sr;
    sr.name = g.name;
    sr.dt = dt_;
    sr.critical_dt = critical_dt_;
    if (g.kind == Stage::Kind::kCompaction)
      sr.converged = compact(g);
    else if (relaxed_)
      load_quasi_static(g);
    else
      load(g);
    // The state of the stage's last frame (before its rate pair).
    sr.steps = done_;
    sr.mean_stress = s_.stress().trace() / D;
    sr.unbalanced = s_.unbalanced_force_ratio();
    sr.coordination = 2.0 * static_cast<double>(s_.contacts()) / static_cast<double>(particles());
    sr.solid_fraction = solid_fraction();
    if (relaxed_) {
      sr.relaxations = tally_.count;
      sr.relax_steps = tally_.steps;
      sr.unrelaxed = tally_.unrelaxed;
      sr.relaxed_unbalanced_mean = tally_.mean();
      sr.relaxed_unbalanced_max = tally_.max;
    }
    // The last frame's rate pair.
    while (pair_due_ >= 0) advance();
    if (pair_due_loading_ >= 0) quasi_static_steps(g, pair_due_loading_, false);
    s_.set_track_unbalance(false);
    s_.set_track_power(false);
    relaxed_ = false;
    s_.material.mu = scene_.material.mu;
    s_.material.local_damping = scene_.material.local_damping;
    s_.material.gn = scene_.material.gn;
    sr.seconds = elapsed_before_ + seconds_since(started);
    rep_.stages.push_back(sr);
  }

  static double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  // The servo's largest strain rate: by default 1e-4 of strain per step (of length dt).
  double max_rate(const Stage& g, double dt) const {
    return g.max_rate > 0 ? g.max_rate : 1e-4 / dt;
  }

  // Compression positive: above target -> expand (L > 0). The rate corrects a fraction (gain)
  // of the error per step through the packing's current stiffness K = (1 / D V) sum k |l|^2,
  // k each contact's normal tangent stiffness (kn, or Hertz's 2 Y* sqrt(R* delta)) (a strain
  // e changes the stress by about K e), so that the servo neither lags on a soft
  // packing nor overshoots on a stiff one.
  // `dt`: the step the rate will act over (a FIRE compaction's varies).
  double servo(const Stage& g, double sigma, double target, double dt) const {
    const double gain = g.kind == Stage::Kind::kCompaction ? 0.02 : 0.1;
    const double rmax = max_rate(g, dt);
    const double k = s_.stiffness();
    if (!(k > 0)) return -rmax;  // no contacts yet: compress
    return std::clamp(gain * (sigma - target) / (k * dt), -rmax, rmax);
  }

  /// Returns whether the targets were met before the step limit.
  bool compact(const Stage& g) {
    // The convergence test reads the unbalanced-force ratio after nearly every step: its sums
    // come with the forces' own passes (the same numbers as a pass of their own).
    s_.set_track_unbalance(true);
    const double target = g.mean_stress * scene_.material.stress_unit();
    const std::int64_t limit = g.steps > 0 ? g.steps : 10000000;
    bool converged = false;
    for (; done_ < limit; ++done_) {
      const double p = s_.stress().trace() / D;
      if (std::abs(p - target) < g.tolerance * target &&
          s_.unbalanced_force_ratio() < g.unbalanced) {
        converged = true;
        break;
      }
      // Within tolerance the cell is held still so that the packing can come to rest (a
      // servo that keeps moving the walls keeps the forces out of balance); outside it the
      // servo drives the mean stress back. (A servo that drove on to a quarter of the
      // tolerance, not to its edge, was no faster: sim/README.md, "Compaction".)
      const FireStep next = fire_or_fixed(g);
      s_.L = Mat<D>::Zero();
      if (std::abs(p - target) >= g.tolerance * target)
        for (int a = 0; a < D; ++a) s_.L(a, a) = servo(g, p, target, next.dt);  // isotropic
      advance(next.dt, next.mix);
      if (s_.steps % scene_.thermo_every == 0) {
        thermo_row(g);
        if (sinks_.progress) {
          std::ostringstream st;
          st.precision(4);
          st << "mean stress " << p << " (target " << target << "), unbalanced force ratio "
             << s_.unbalanced_force_ratio() << " (target " << g.unbalanced << ")";
          sinks_.progress(g.name, done_ + 1, 0, st.str());
        }
      }
      maybe_checkpoint(done_ + 1);
    }
    s_.L = Mat<D>::Zero();
    s_.set_track_unbalance(false);
    thermo_row(g);
    frame_with_pair();
    return converged;
  }

  void load(const Stage& g) {
    const double T = static_cast<double>(g.steps) * dt_;
    for (; done_ < g.steps; ++done_) {
      const Mat<D> sig = s_.stress();
      s_.L = Mat<D>::Zero();
      for (int a = 0; a < D; ++a) {
        if (auto e = g.strain.find(a); e != g.strain.end())
          s_.L(a, a) = std::log1p(e->second) / T;  // exact for (I + L dt)^n to first order
        else if (auto t = target_.find(a); t != target_.end())
          s_.L(a, a) = servo(g, sig(a, a), t->second, dt_);
      }
      advance();
      if (s_.steps % scene_.thermo_every == 0) {
        thermo_row(g);
        if (sinks_.progress) sinks_.progress(g.name, done_ + 1, g.steps, "");
      }
      if ((done_ + 1) % scene_.frames_every == 0 && done_ + 1 < g.steps) frame_with_pair();
      maybe_checkpoint(done_ + 1);
    }
    thermo_row(g);
    frame_with_pair();
  }

  // The next step of a stage that relaxes by FIRE (its length and velocity mixing), else the
  // stage's fixed step.
  FireStep fire_or_fixed(const Stage& g) {
    if (g.relaxation != Stage::Relaxation::kFire) return {dt_, {}};
    return fire_step(s_, fire_, g.fire_max_step * critical_dt_);
  }

  // A quasi-static loading's rates: each strain-controlled axis stretches by the same factor
  // (1 + e)^(1 / steps) every loading step, whatever the step's length (a FIRE step's varies),
  // so that the stage ends at its strain to rounding (the cell moves by I + L dt a step); the
  // servoed axes follow their targets.
  void set_loading_rates(const Stage& g, double dt, bool loading) {
    const Mat<D> sig = s_.stress();
    s_.L = Mat<D>::Zero();
    for (int a = 0; a < D; ++a) {
      if (auto e = g.strain.find(a); e != g.strain.end()) {
        if (loading)
          s_.L(a, a) = std::expm1(std::log1p(e->second) / static_cast<double>(g.steps)) / dt;
      } else if (auto t = target_.find(a); t != target_.end()) {
        s_.L(a, a) = servo(g, sig(a, a), t->second, dt);
      }
    }
  }

  // At rest: the unbalanced-force ratio below the stage's and each held stress within its
  // tolerance.
  bool at_rest(const Stage& g) const {
    if (!(s_.unbalanced_force_ratio() < g.unbalanced)) return false;
    const Mat<D> sig = s_.stress();
    for (const auto& [a, t] : target_)
      if (std::abs(sig(a, a) - t) >= g.tolerance * t) return false;
    return true;
  }

  /// The quasi-static loading: relax_every loading steps, then a relaxation with the
  /// strain-controlled axes still; frames and their pairs are taken at rest.
  void load_quasi_static(const Stage& g) {
    s_.set_track_unbalance(true);
    quasi_static_steps(g, g.steps, true);
    thermo_row(g);
    frame_with_pair();
  }

  /// Steps the quasi-static loading until `end` loading steps are done and relaxed: a
  /// checkpoint (when `checkpoints`) may fall on any step, in a relaxation or not.
  void quasi_static_steps(const Stage& g, std::int64_t end, bool checkpoints) {
    while (done_ < end || relax_done_ >= 0) {
      const bool loading = relax_done_ < 0;
      if (!loading && (at_rest(g) || relax_done_ >= g.relax_limit)) {
        end_relaxation(g);
        continue;
      }
      const FireStep next = fire_or_fixed(g);
      set_loading_rates(g, next.dt, loading);
      advance(next.dt, next.mix);
      // The trajectory's clock: a loading step is one nominal step, a relaxation none.
      clock_.steps += loading ? 0 : 1;
      clock_.time += loading ? next.dt - dt_ : next.dt;
      if (loading) {
        ++done_;
        if (done_ % g.relax_every == 0) relax_done_ = 0;
      } else {
        ++relax_done_;
      }
      if (s_.steps % scene_.thermo_every == 0) {
        thermo_row(g);
        if (sinks_.progress) {
          std::ostringstream st;
          st.precision(3);
          st << "relaxations " << tally_.count << ", at rest at an unbalanced force ratio of "
             << tally_.mean() << " on average";
          sinks_.progress(g.name, done_, g.steps, st.str());
        }
      }
      if (checkpoints) maybe_checkpoint(done_);
    }
  }

  // A relaxation ends: its tally, then the frame or rate pair due at this increment.
  void end_relaxation(const Stage& g) {
    const double u = s_.unbalanced_force_ratio();
    ++tally_.count;
    tally_.steps += relax_done_;
    tally_.unrelaxed += at_rest(g) ? 0 : 1;
    tally_.sum += u;
    tally_.max = std::max(tally_.max, u);
    relax_done_ = -1;
    if (done_ == pair_due_loading_) {
      emit();
      pair_due_loading_ = -1;
    }
    if (done_ % scene_.frames_every == 0 && done_ < g.steps) frame_with_pair();
  }

  /// The protocol's state a checkpoint holds after its header fields, in its order (one
  /// list for writing and reading).
  template <class Self, class Visit>
  static void protocol_fields(Self& r, Visit&& visit) {
    visit(r.h_stage_);
    visit(r.frame_index_);
    visit(r.pair_due_);
    visit(r.last_written_);
    visit(r.fire_.dt);
    visit(r.fire_.alpha);
    visit(r.fire_.positive);
    visit(r.clock_.steps);
    visit(r.clock_.time);
    visit(r.relax_done_);
    visit(r.pair_due_loading_);
    visit(r.tally_.count);
    visit(r.tally_.steps);
    visit(r.tally_.unrelaxed);
    visit(r.tally_.sum);
    visit(r.tally_.max);
  }

  /// At the end of a step of a stage's main loop (`done` steps of the stage done with it),
  /// a checkpoint when one is due.
  void maybe_checkpoint(std::int64_t done) {
    if (ck_.every > 0 && s_.steps % ck_.every == 0) write_checkpoint(done);
  }

  // The checkpoint: written whole to FILE.partial, then renamed, so that FILE is always a
  // complete checkpoint. The sinks make their outputs durable first, so that whatever FILE
  // says was emitted is on disk.
  void write_checkpoint(std::int64_t done) {
    const std::uint64_t thermo_bytes = sinks_.checkpoint ? sinks_.checkpoint() : 0;
    const std::filesystem::path tmp = ck_.file.string() + ".partial";
    ArchiveWriter a(tmp);
    a.put(std::string(kCheckpointMagic));
    a.put(kCheckpointVersion);
    a.put(ck_.scene_key);
    a.section();  // "protocol state"
    a.put(static_cast<std::int32_t>(s_.threads()));
    a.put(thermo_bytes);
    a.put(static_cast<std::uint64_t>(stage_));
    a.put(done);
    a.put(dt_);
    a.put(critical_dt_);
    a.put(elapsed_before_ + seconds_since(started_));
    protocol_fields(*this, [&](const auto& v) { a.put(v); });
    a.put(static_cast<std::uint64_t>(target_.size()));
    for (const auto& [axis, t] : target_) {
      a.put(static_cast<std::int32_t>(axis));
      a.put(t);
    }
    a.put(static_cast<std::uint64_t>(rep_.stages.size()));
    for (const StageReport& r : rep_.stages)
      stage_report_fields(r, [&](const auto& v) { a.put(v); });
    s_.save_state(a);
    a.close();
    std::filesystem::rename(tmp, ck_.file);
    ++rep_.checkpoints;
  }

  void load_checkpoint() {
    ArchiveReader a(ck_.file);
    std::string magic, key;
    a.get(magic);
    if (magic != kCheckpointMagic) a.fail("not a granpipe DEM checkpoint");
    std::uint32_t version = 0;
    a.get(version);
    if (version != kCheckpointVersion)
      a.fail("checkpoint version " + std::to_string(version) + ", this granpipe reads " +
             std::to_string(kCheckpointVersion));
    a.get(key);
    a.section("protocol state");  // the header's checksum first: a damaged key is damage
    if (key != ck_.scene_key)
      throw InputError(ck_.file.string() + ": written for another scene, or " +
                       scene_.file.string() + " changed since (start afresh without --resume)");
    std::int32_t threads = 0;
    a.get(threads);
    std::uint64_t thermo_bytes = 0, stage = 0;
    a.get(thermo_bytes);
    a.get(stage);
    if (stage >= scene_.stages.size())
      a.fail("stage " + std::to_string(stage) + " of a scene with " +
             std::to_string(scene_.stages.size()));
    stage_ = static_cast<std::size_t>(stage);
    a.get(done_);
    a.get(dt_);
    a.get(critical_dt_);
    a.get(elapsed_before_);
    protocol_fields(*this, [&](auto& v) { a.get(v); });
    target_.clear();
    for (std::size_t k = a.count(); k > 0; --k) {
      std::int32_t axis = 0;
      double t = 0;
      a.get(axis);
      a.get(t);
      target_[axis] = t;
    }
    rep_.stages.resize(a.count());
    for (StageReport& r : rep_.stages) stage_report_fields(r, [&](auto& v) { a.get(v); });
    s_.load_state(a);
    a.finish();
    resuming_ = true;
    rep_.resumed_from = s_.steps;
    if (sinks_.resumed) sinks_.resumed({s_.steps, frame_index_, thermo_bytes, threads});
  }

  const Scene& scene_;
  const SimulationSinks& sinks_;
  const CheckpointOptions& ck_;
  const Frame* initial_;
  System<D> s_;
  SimulationReport rep_;
  std::size_t stage_ = 0;
  bool resuming_ = false;
  std::int64_t done_ = 0;  // steps done in the current stage
  double dt_ = 0, critical_dt_ = 0;
  double elapsed_before_ = 0;  // the stage's wall time before a resume
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  Mat<D> h_stage_ = Mat<D>::Identity();
  std::int64_t frame_index_ = 0;
  std::int64_t pair_due_ = -1;      // step at which the last frame's rate pair is written
  std::int64_t last_written_ = -1;  // step of the last frame written
  std::map<int, double> target_;    // loading: the stress held on each servoed axis
  FireState fire_;                  // a FIRE relaxation's step, mixing and count
  // A quasi-static loading (Stage::relax_every): whether this stage is one, the steps of the
  // relaxation under way (-1: loading), the loading step its frame's pair is due at (-1:
  // none), and the tally of its relaxations so far.
  struct RelaxTally {
    std::int64_t count = 0, steps = 0, unrelaxed = 0;
    double sum = 0, max = 0;
    double mean() const { return count > 0 ? sum / static_cast<double>(count) : 0.0; }
  };
  // What the trajectory's clock (its frames' steps and times) leaves out: the steps and time
  // of quasi-static relaxations, and FIRE's departures from the nominal step in their loading
  // steps. So a frame pair is rate_interval steps apart in any stage, and its rates are per
  // loading time.
  struct Clock {
    std::int64_t steps = 0;
    double time = 0;
  } clock_;
  bool relaxed_ = false;
  std::int64_t relax_done_ = -1;
  std::int64_t pair_due_loading_ = -1;
  RelaxTally tally_;
};

}  // namespace

SimulationReport run_scene(const Scene& scene, const SimulationSinks& sinks,
                           const CheckpointOptions& checkpoint, const Frame* initial) {
  if (checkpoint.resume || checkpoint.every > 0)
    if (checkpoint.file.empty()) throw InputError("dem: checkpoints need a file");
  if (scene.dimension == 2) return Run<2>(scene, sinks, checkpoint, initial)();
  return Run<3>(scene, sinks, checkpoint, initial)();
}

}  // namespace granpipe::sim::dem
