#include "granpipe_sim/dem/system.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include "granpipe/cell.hpp"
#include "granpipe/error.hpp"
#include "granpipe/morton_order.hpp"

#include "contact_lanes.hpp"
#include "kick_drift.hpp"

namespace granpipe::sim::dem {

namespace {

template <int D>
using IVec = Eigen::Matrix<std::int32_t, D, 1>;

constexpr double kPi = 3.14159265358979323846;

template <int D>
bool pair_less(const Pair<D>& a, const Pair<D>& b) {
  if (a.i != b.i) return a.i < b.i;
  if (a.j != b.j) return a.j < b.j;
  for (int q = 0; q < D; ++q)
    if (a.n[q] != b.n[q]) return a.n[q] < b.n[q];
  return false;
}

template <class T>
void permute(std::vector<T>& v, const std::vector<std::size_t>& order) {
  std::vector<T> out;
  out.reserve(v.size());
  for (const std::size_t k : order) out.push_back(v[k]);
  v = std::move(out);
}

}  // namespace

template <int D>
System<D>::System(const Mat<D>& h0, const Vec<D>& o, const Material& mat, double sk)
    : h(h0), origin(o), material(mat), skin(sk) {
  if (!(std::abs(h.determinant()) > 0))
    throw InputError("dem: the cell matrix is singular (zero volume)");
  if (!(skin > 0)) throw InputError("dem: the Verlet skin must be > 0");
  // Hertz's constants divide by 1 - nu^2 and take the logarithm of e: outside these ranges
  // they are infinite or NaN, and so would every force be.
  if (material.model == ContactModel::kHertz) {
    if (!(material.youngs_modulus > 0 && std::isfinite(material.youngs_modulus)))
      throw InputError("dem: Hertz contacts need a finite Young's modulus > 0 (got " +
                       std::to_string(material.youngs_modulus) + ")");
    if (!(material.poisson_ratio > -1 && material.poisson_ratio <= 0.5))
      throw InputError("dem: Hertz contacts need a Poisson ratio in (-1, 0.5] (got " +
                       std::to_string(material.poisson_ratio) + ")");
    if (!(material.restitution > 0 && material.restitution <= 1))
      throw InputError("dem: Hertz contacts need a restitution in (0, 1] (got " +
                       std::to_string(material.restitution) + ")");
  }
}

template <int D>
std::size_t System<D>::add(std::int64_t pid, const Vec<D>& pos, double radius) {
  if (!(radius > 0))
    throw InputError("dem: particle " + std::to_string(pid) + ": radius must be > 0");
  const double rho = material.density;
  const double mass =
      D == 2 ? rho * kPi * radius * radius : rho * 4.0 / 3.0 * kPi * std::pow(radius, 3);
  id.push_back(pid);
  x.push_back(pos);
  u.push_back(Vec<D>::Zero());
  f.push_back(Vec<D>::Zero());
  w.push_back(Spin<D>::Zero());
  torque.push_back(Spin<D>::Zero());
  rotation.push_back(Spin<D>::Zero());
  r.push_back(radius);
  m.push_back(mass);
  inertia.push_back((D == 2 ? 0.5 : 0.4) * mass * radius * radius);
  built_ = false;
  forces_valid_ = false;
  return id.size() - 1;
}

template <int D>
std::size_t System<D>::raise_masses_to(double mass) {
  std::size_t raised = 0;
  for (std::size_t k = 0; k < m.size(); ++k)
    if (m[k] < mass) {
      inertia[k] *= mass / m[k];
      m[k] = mass;
      ++raised;
    }
  return raised;
}

template <int D>
double System<D>::critical_time_step() const {
  double dt = INFINITY;
  if (material.model == ContactModel::kHertz) {
    for (const double radius : r)
      dt = std::min(dt, rayleigh_time_step(radius, material.density, material.youngs_modulus,
                                           material.poisson_ratio));
    return dt;
  }
  for (std::size_t k = 0; k < m.size(); ++k) {
    // Sliding with rolling: the tangential spring acts on m and on I through r.
    const double k_eff =
        material.mu > 0
            ? std::max(material.kn, material.kt * (1.0 + m[k] * r[k] * r[k] / inertia[k]))
            : material.kn;
    dt = std::min(dt, dem::critical_time_step(k_eff, m[k]));
  }
  return dt;
}

template <int D>
void System<D>::sort_spatially() {
  const std::size_t N = x.size();
  if (N < 2) return;  // nothing to order (and an empty x has no data() to read)
  Eigen::Matrix3d h3 = Eigen::Matrix3d::Identity();
  h3.topLeftCorner<D, D>() = h;
  Eigen::Vector3d o3 = Eigen::Vector3d::Zero();
  o3.head<D>() = origin;
  const Cell cell(D, h3, o3, {true, true, true});
  std::vector<std::size_t> order(N);
  for (std::size_t k = 0; k < N; ++k) order[k] = k;
  order = morton_order<D>(std::span<const double>(x.data()->data(), N * D), cell, order);
  bool identity = true;
  for (std::size_t k = 0; k < N && identity; ++k) identity = order[k] == k;
  if (identity) return;
  for (auto* v : {&x, &u, &f}) permute(*v, order);
  for (auto* v : {&w, &torque, &rotation}) permute(*v, order);
  for (auto* v : {&r, &m, &inertia}) permute(*v, order);
  permute(id, order);
  std::vector<std::int32_t> index_of(N);
  for (std::size_t k = 0; k < N; ++k) index_of[order[k]] = static_cast<std::int32_t>(k);
  // The pairs follow their particles; a pair listed as (i, j) is kept with i <= j, so a pair
  // whose ends swapped order is turned round: j's image is then i's, at -n, and the history
  // and the force (both of j relative to i) change sign.
  for (Pair<D>& p : pairs_) {
    p.i = index_of[static_cast<std::size_t>(p.i)];
    p.j = index_of[static_cast<std::size_t>(p.j)];
    if (p.i > p.j) {
      std::swap(p.i, p.j);
      p.n = -p.n;
      p.xi = -p.xi;
      p.force = -p.force;
    }
  }
  std::sort(pairs_.begin(), pairs_.end(), pair_less<D>);
}

template <int D>
void System<D>::build_pairs() {
  if (spatial_order_) sort_spatially();
  resort_ = false;
  const std::size_t N = x.size();
  double rmax = 0;
  for (double v : r) rmax = std::max(rmax, v);
  const double cutoff = 2 * rmax + skin;
  const Mat<D> hinv = h.inverse();
  // Wrapped fractional positions and the image each particle's continuous position is in.
  std::vector<Vec<D>> sw(N);
  std::vector<IVec<D>> k(N);
  for (std::size_t p = 0; p < N; ++p) {
    const Vec<D> s = hinv * (x[p] - origin);
    for (int a = 0; a < D; ++a) {
      const double fl = std::floor(s[a]);
      k[p][a] = static_cast<std::int32_t>(fl);
      sw[p][a] = s[a] - fl;
    }
  }
  // Each thread finds, sorts and merges the pairs of its own range of i (the ranges are
  // ordered, so their lists joined in thread order are the one sorted list, whatever the
  // thread count).
  const int T = threads();
  std::vector<std::vector<Pair<D>>> found(static_cast<std::size_t>(T));
  auto consider = [&](std::vector<Pair<D>>& next, std::size_t i, std::size_t j,
                      const IVec<D>& wrap) {
    const IVec<D> n = wrap + k[i] - k[j];
    const Vec<D> l = x[j] + h * n.template cast<double>() - x[i];
    const double reach = r[i] + r[j] + skin;
    if (l.squaredNorm() >= reach * reach) return;
    Pair<D> pr;
    pr.i = static_cast<std::int32_t>(i);
    pr.j = static_cast<std::int32_t>(j);
    pr.n = n;
    pr.overlap = r[i] + r[j] - l.norm();  // provisional: marks pairs touching at the build
    next.push_back(pr);
  };
  auto on_threads = [&](const std::function<void(int)>& job) {
    if (pool_)
      pool_->run(job);
    else
      job(0);
  };
  // Bins of at least the cutoff across every axis: a cell's width along axis a is
  // 1 / |row a of h^-1|.
  IVec<D> nb;
  bool binned = true;
  for (int a = 0; a < D; ++a) {
    const double width = 1.0 / hinv.row(a).norm();
    nb[a] = static_cast<std::int32_t>(std::floor(width / cutoff));
    binned = binned && nb[a] >= 3;
  }
  if (binned) {
    std::size_t nbins = 1;
    for (int a = 0; a < D; ++a) nbins *= static_cast<std::size_t>(nb[a]);
    auto bin_of = [&](const IVec<D>& b) {
      std::size_t idx = 0;
      for (int a = D - 1; a >= 0; --a)
        idx = idx * static_cast<std::size_t>(nb[a]) + static_cast<std::size_t>(b[a]);
      return idx;
    };
    std::vector<IVec<D>> b(N);
    std::vector<std::size_t> start(nbins + 1, 0), members(N);
    for (std::size_t p = 0; p < N; ++p) {
      for (int a = 0; a < D; ++a)
        b[p][a] = std::min(nb[a] - 1, static_cast<std::int32_t>(sw[p][a] * nb[a]));
      ++start[bin_of(b[p]) + 1];
    }
    for (std::size_t c = 0; c < nbins; ++c) start[c + 1] += start[c];
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t p = 0; p < N; ++p) members[fill[bin_of(b[p])]++] = p;
    const int offsets = D == 2 ? 9 : 27;
    on_threads([&](int t) {
      auto& next = found[static_cast<std::size_t>(t)];
      const std::size_t lo = N * static_cast<std::size_t>(t) / static_cast<std::size_t>(T),
                        hi = N * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(T);
      next.reserve((pairs_.size() + N) / static_cast<std::size_t>(T));
      for (std::size_t i = lo; i < hi; ++i) {
        const std::size_t first = next.size();
        for (int o = 0; o < offsets; ++o) {
          IVec<D> c, wrap;
          int code = o;
          for (int a = 0; a < D; ++a) {
            c[a] = b[i][a] + (code % 3) - 1;
            code /= 3;
            wrap[a] = c[a] < 0 ? -1 : c[a] >= nb[a] ? 1 : 0;
            c[a] -= wrap[a] * nb[a];
          }
          const std::size_t cb = bin_of(c);
          for (std::size_t q = start[cb]; q < start[cb + 1]; ++q)
            if (members[q] > i) consider(next, i, members[q], wrap);
        }
        // i's pairs come together, in bin order: sorted here, a few at a time, the range's list
        // is sorted (one sort of the whole range after was slower: 1,757 against 1,729-1,745
        // us a step of 10^4 spheres).
        std::sort(next.begin() + static_cast<std::ptrdiff_t>(first), next.end(), pair_less<D>);
      }
    });
  } else {
    // A cell narrower than three cutoffs: every pair and every image that can reach, including
    // a particle's own images (each such pair once: the image with its first non-zero
    // component positive).
    IVec<D> reach;
    for (int a = 0; a < D; ++a)
      reach[a] = static_cast<std::int32_t>(std::ceil(cutoff * hinv.row(a).norm())) + 1;
    IVec<D> span = 2 * reach + IVec<D>::Ones();
    std::int64_t images = 1;
    for (int a = 0; a < D; ++a) images *= span[a];
    for (std::size_t i = 0; i < N; ++i)
      for (std::size_t j = i; j < N; ++j)
        for (std::int64_t code = 0; code < images; ++code) {
          IVec<D> wrap;
          std::int64_t c = code;
          for (int a = 0; a < D; ++a) {
            wrap[a] = static_cast<std::int32_t>(c % span[a]) - reach[a];
            c /= span[a];
          }
          if (i == j) {
            int first = 0;
            for (int a = 0; a < D && first == 0; ++a) first = wrap[a];
            if (first <= 0) continue;
          }
          consider(found[0], i, j, wrap);  // all in the first range: a tiny cell
        }
    std::sort(found[0].begin(), found[0].end(), pair_less<D>);
  }
  // One order for every list (sorted by pair_less above, whatever the bins' order): the sums
  // are deterministic and the old list's histories carry over by a merge of the two sorted
  // lists, range by range.
  std::vector<std::int64_t> dangerous(static_cast<std::size_t>(T), 0);
  on_threads([&](int t) {
    auto& next = found[static_cast<std::size_t>(t)];
    if (next.empty()) return;
    auto old = std::lower_bound(pairs_.begin(), pairs_.end(), next.front().i,
                                [](const Pair<D>& p, std::int32_t i) { return p.i < i; });
    for (auto& pr : next) {
      while (old != pairs_.end() && pair_less<D>(*old, pr)) ++old;
      if (old != pairs_.end() && !pair_less<D>(pr, *old)) {
        pr.xi = old->xi;
      } else if (built_ && pr.overlap > 0) {
        // touching now, yet not listed last time: the skin was crossed unseen
        ++dangerous[static_cast<std::size_t>(t)];
      }
      pr.overlap = 0;
    }
  });
  std::size_t total = 0;
  for (const auto& v : found) total += v.size();
  std::vector<Pair<D>> next;
  next.reserve(total);
  for (const auto& v : found) next.insert(next.end(), v.begin(), v.end());
  pairs_ = std::move(next);
  x_at_build_ = x;
  h_at_build_ = h;
  std::int64_t any = 0;
  for (const auto d : dangerous) any += d;
  if (built_) counters_.dangerous_builds += any > 0;
  built_ = true;
  ++counters_.builds;
}

template <int D>
bool System<D>::needs_rebuild() const {
  if (!built_ || resort_ || x_at_build_.size() != x.size()) return true;
  if (rebuild_due_ >= 0) return rebuild_due_ == 1;  // step() has checked already
  const Mat<D> F = h * h_at_build_.inverse();
  double worst = 0;
  for (std::size_t p = 0; p < x.size(); ++p)
    worst = std::max(worst, (x[p] - origin - F * (x_at_build_[p] - origin)).squaredNorm());
  double rmax = 0;
  for (double v : r) rmax = std::max(rmax, v);
  return rebuild_criterion(worst, F, rmax);
}

template <int D>
bool System<D>::rebuild_criterion(double worst, const Mat<D>& F, double rmax) const {
  // Distances change by the motion off the affine map since the build (twice the largest
  // squared displacement's root, both ends of a pair), plus what the cell's deformation F
  // does to a pair at the cutoff.
  return 2 * std::sqrt(worst) + (F - Mat<D>::Identity()).norm() * (2 * rmax + skin) >= skin;
}

template <int D>
void System<D>::set_threads(int threads) {
  if (threads < 1)
    throw InputError("dem: threads must be >= 1 (got " + std::to_string(threads) + ")");
  pool_ = threads > 1 ? std::make_unique<ForkJoin>(threads) : nullptr;
  later_part_.assign(static_cast<std::size_t>(threads), {});
  sums_part_.assign(static_cast<std::size_t>(threads), {});
  particle_force_part_.assign(static_cast<std::size_t>(threads), 0.0);
  power_parts_.assign(static_cast<std::size_t>(threads), {});
  unbalance_.valid = false;  // its ranges are the threads'
  power_valid_ = false;
}

template <int D>
template <bool kTrack, class ToJ>
void System<D>::pair_force(Pair<D>& pr, Vec<D>* fo, Spin<D>* to, ContactSums& sums,
                           ToJ&& to_j) const {
  // The hot loop of a run. Most listed pairs of a dense packing touch; those that do not are
  // told apart by the squared distance, before any square root.
  const std::size_t i = static_cast<std::size_t>(pr.i), j = static_cast<std::size_t>(pr.j);
  ContactKinematics<D> ck;
  ck.branch = x[j] + h * pr.n.template cast<double>() - x[i];
  ck.ri = r[i];
  ck.rj = r[j];
  const double reach = ck.ri + ck.rj;
  const double d2 = ck.branch.squaredNorm();
  if (d2 >= reach * reach || d2 == 0) {
    pr.xi.setZero();
    pr.force.setZero();
    pr.overlap = 0;
    return;
  }
  const double dist = std::sqrt(d2);
  ck.dist = dist;
  const Vec<D> nrm = ck.branch * (1.0 / dist);
  // The lever arms from the centres to the contact point: the radii (LAMMPS's
  // gran/hooke/history), or for Hertz the radii less half the overlap (LIGGGHTS's).
  const double inset = material.model == ContactModel::kHertz ? 0.5 * (reach - dist) : 0.0;
  const double arm_i = ck.ri - inset, arm_j = ck.rj - inset;
  // Contact points' velocities; the image of j carries the cell's field L (h n).
  ck.v_rel = (u[j] + spin_cross(w[j], Vec<D>(-arm_j * nrm))) -
             (u[i] + spin_cross(w[i], Vec<D>(arm_i * nrm))) + L * ck.branch;
  // The reduced mass enters only the dashpots (a division saved per contact without them).
  ck.m_eff = material.has_dashpots() ? m[i] * m[j] / (m[i] + m[j]) : 0.0;
  const ContactForce<D> cf = contact_force(ck, pr.xi, last_dt_, material, hertz_);
  pr.force = cf.on_j;
  pr.overlap = cf.overlap;
  if (cf.overlap > 0) {
    ++sums.contacts;
    sums.stress += cf.on_j * ck.branch.transpose();
    sums.stiffness += cf.stiffness * d2;
    sums.elastic += cf.energy;
    if constexpr (kTrack) sums.force += cf.on_j.norm();
  }
  fo[i] -= cf.on_j;
  // Both torques are a radius times n x on_j, one cross product for the two.
  const Spin<D> c = torque_of(nrm, cf.on_j);
  to[i] -= arm_i * c;
  to_j(j, cf.on_j, Spin<D>(-arm_j * c));
}

template <int D>
std::pair<std::size_t, std::size_t> System<D>::pair_range(int t, int T) const {
  // Thread t owns the particles [n t / T, n (t + 1) / T) and the pairs whose i it owns (the
  // pairs are sorted by i).
  const std::size_t n = x.size();
  auto first_of = [&](int q) {
    const auto owner_start =
        static_cast<std::int32_t>(n * static_cast<std::size_t>(q) / static_cast<std::size_t>(T));
    return static_cast<std::size_t>(
        std::lower_bound(pairs_.begin(), pairs_.end(), owner_start,
                         [](const Pair<D>& p, std::int32_t i) { return p.i < i; }) -
        pairs_.begin());
  };
  return {first_of(t), t + 1 == T ? pairs_.size() : first_of(t + 1)};
}

template <int D>
template <bool kTrack, bool kSplit>
void System<D>::force_range(std::size_t lo, std::size_t hi, std::size_t own_end, ContactSums& sums,
                            std::vector<LaterForce>& later) {
  LaneLaw law;
  law.hertz = material.model == ContactModel::kHertz;
  law.dashpots = material.has_dashpots();
  law.norms = kTrack;
  law.kn = material.kn;
  law.kt = material.kt;
  law.mu = material.mu;
  law.gn = material.gn;
  law.gt = material.gt;
  law.dt = last_dt_;
  law.hz = hertz_;
  for (int a = 0; a < D; ++a)
    for (int q = 0; q < D; ++q) law.L[a][q] = L(a, q);
  if (!contact_lanes_ || !contact_lanes_cover(law)) {
    auto to_j = [&](std::size_t j, const Vec<D>& fj, const Spin<D>& tj) {
      if (!kSplit || j < own_end) {
        f[j] += fj;
        torque[j] += tj;
      } else {
        later.push_back({j, fj, tj});
      }
    };
    for (std::size_t k = lo; k < hi; ++k)
      pair_force<kTrack>(pairs_[k], f.data(), torque.data(), sums, to_j);
    return;
  }
  ContactLanes<D> b;
  constexpr int S = ContactLanes<D>::kSpin;
  // The sums in a local, not through the reference: the compiler must assume that a store
  // to f or torque may change a double it refers to, and would load and store them per pair.
  ContactSums acc = sums;
  // kSplit: a j of a later thread's is added to a scratch row, branch-free, and its lane
  // handed to `later` after the block. (A push_back inside the loop, which may allocate, made
  // the threads' loop 8-10% slower than one thread's on one thread: 335-345 against 313-319
  // us a step of the paper's packing; this, 324-326.)
  std::array<int, ContactLanes<D>::kCapacity> spilled;
  Vec<D> scratch_f = Vec<D>::Zero();
  Spin<D> scratch_t = Spin<D>::Zero();
  for (std::size_t k = lo; k < hi;) {
    // Stage the pairs within reach, as pair_force reads them; those out of reach are done.
    // (Branch-free staging, every pair written and the block's end moved on by those within
    // reach, measured slower: 430 against 382 us a step of the paper's packing; with the
    // reach found first in a pass of its own, 390 against 309.)
    b.count = 0;
    for (; k < hi && b.count < ContactLanes<D>::kCapacity; ++k) {
      Pair<D>& pr = pairs_[k];
      const std::size_t i = static_cast<std::size_t>(pr.i), j = static_cast<std::size_t>(pr.j);
      const Vec<D> branch = x[j] + h * pr.n.template cast<double>() - x[i];
      const double ri = r[i], rj = r[j];
      const double reach = ri + rj;
      const double d2 = branch.squaredNorm();
      if (d2 >= reach * reach || d2 == 0) {
        pr.xi.setZero();
        pr.force.setZero();
        pr.overlap = 0;
        continue;
      }
      const int e = b.count++;
      b.pair[e] = k;
      b.d2[e] = d2;
      b.ri[e] = ri;
      b.rj[e] = rj;
      b.mi[e] = m[i];
      b.mj[e] = m[j];
      for (int a = 0; a < D; ++a) {
        b.branch[a][e] = branch[a];
        b.ui[a][e] = u[i][a];
        b.uj[a][e] = u[j][a];
        b.xi[a][e] = pr.xi[a];
      }
      for (int a = 0; a < S; ++a) {
        b.wi[a][e] = w[i][a];
        b.wj[a][e] = w[j][a];
      }
    }
    contact_lanes(b, law);
    int n_spilled = 0;
    // The forces and the sums in pair order, as pair_force adds them; component by
    // component (a vector assembled in memory from its components and read back whole
    // stalls on the failed store-to-load forward: a third of the pass).
    for (int e = 0; e < b.count; ++e) {
      Pair<D>& pr = pairs_[b.pair[e]];
      const std::size_t i = static_cast<std::size_t>(pr.i), j = static_cast<std::size_t>(pr.j);
      Vec<D> on_j;
      Spin<D> cj;
      for (int a = 0; a < D; ++a) {
        on_j[a] = b.on_j[a][e];
        pr.xi[a] = b.xi[a][e];
        pr.force[a] = b.on_j[a][e];
      }
      for (int a = 0; a < S; ++a) cj[a] = -b.arm_j[e] * b.c[a][e];
      pr.overlap = b.overlap[e];
      if (b.overlap[e] > 0) {
        ++acc.contacts;
        for (int q = 0; q < D; ++q)
          for (int a = 0; a < D; ++a) acc.stress(a, q) += b.on_j[a][e] * b.branch[q][e];
        acc.stiffness += b.stiffness[e] * b.d2[e];
        acc.elastic += b.energy[e];
        if constexpr (kTrack) acc.force += b.norm[e];  // on_j.norm(), bit for bit
      }
      for (int a = 0; a < D; ++a) f[i][a] -= b.on_j[a][e];
      for (int a = 0; a < S; ++a) torque[i][a] -= b.arm_i[e] * b.c[a][e];
      if constexpr (kSplit) {
        const bool own = j < own_end;
        Vec<D>& fj = own ? f[j] : scratch_f;
        Spin<D>& tj = own ? torque[j] : scratch_t;
        fj += on_j;
        tj += cj;
        spilled[static_cast<std::size_t>(n_spilled)] = e;
        n_spilled += !own;
      } else {
        f[j] += on_j;
        torque[j] += cj;
      }
    }
    for (int q = 0; q < n_spilled; ++q) {
      const int e = spilled[static_cast<std::size_t>(q)];
      LaterForce l{static_cast<std::size_t>(pairs_[b.pair[e]].j), {}, {}};
      for (int a = 0; a < D; ++a) l.force[a] = b.on_j[a][e];
      for (int a = 0; a < S; ++a) l.torque[a] = -b.arm_j[e] * b.c[a][e];
      later.push_back(l);
    }
  }
  sums = acc;
}

template <int D>
void System<D>::compute_forces() {
  const bool rebuild = needs_rebuild();
  rebuild_due_ = -1;  // what step() found holds for this call only
  if (rebuild) build_pairs();
  unbalance_.valid = false;
  power_valid_ = false;
  hertz_ = material.model == ContactModel::kHertz ? hertz_constants(material) : HertzConstants{};
  const bool track = track_unbalance_;
  const int T = threads();
  const std::size_t n = x.size();
  if (T == 1) {
    std::vector<LaterForce> none;  // every j is below n: nothing is handed on
    for (auto& v : f) v.setZero();
    for (auto& v : torque) v.setZero();
    sums_ = ContactSums{};  // the contact sums of these positions, gathered with the forces
    if (track) {
      force_range<true, false>(0, pairs_.size(), n, sums_, none);
      double particle = 0;
      for (const auto& v : f) particle += v.norm();
      unbalance_ = {sums_.force, particle, true};
    } else {
      force_range<false, false>(0, pairs_.size(), n, sums_, none);
    }
    if (track_power_) {
      power_ = power_part(0, x.size());
      power_valid_ = true;
    }
    forces_valid_ = true;
    return;
  }
  // Each thread writes the forces of the particles it owns, straight into f and torque; what
  // a pair gives a particle of a later thread's (a few hundred pairs along the range's edge,
  // with particles in space order) goes to that thread's list, added after all threads are
  // done, thread by thread in order. (Full-size buffers per thread, summed per particle, cost
  // a pass that read the other core's writes: 14% of a compaction step.)
  pool_->run([&](int t) {
    const std::size_t own_end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(T);
    for (std::size_t p = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(T); p < own_end;
         ++p) {
      f[p].setZero();
      torque[p].setZero();
    }
    auto& later = later_part_[static_cast<std::size_t>(t)];
    later.clear();
    // The sums on this thread's stack, stored once at the end: the threads' entries of
    // sums_part_ share cache lines, and updating them per pair made 2 threads slower than 1
    // (false sharing: 0.77x on the paper's packing).
    ContactSums sums;
    const auto [lo, hi] = pair_range(t, T);
    if (track)
      force_range<true, true>(lo, hi, own_end, sums, later);
    else
      force_range<false, true>(lo, hi, own_end, sums, later);
    sums_part_[static_cast<std::size_t>(t)] = sums;
  });
  for (const auto& later : later_part_)
    for (const LaterForce& e : later) {
      f[e.j] += e.force;
      torque[e.j] += e.torque;
    }
  const bool power = track_power_;
  if (track || power)
    pool_->run([&](int t) {
      const std::size_t lo = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(T),
                        hi = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(T);
      if (track) {
        double particle = 0;
        for (std::size_t p = lo; p < hi; ++p) particle += f[p].norm();
        particle_force_part_[static_cast<std::size_t>(t)] = particle;
      }
      if (power) power_parts_[static_cast<std::size_t>(t)] = power_part(lo, hi);
    });
  if (power) {
    power_ = PowerSums{};
    for (const PowerSums& q : power_parts_) {
      power_.power += q.power;
      power_.vv += q.vv;
      power_.ff += q.ff;
    }
    power_valid_ = true;
  }
  sums_ = ContactSums{};
  for (const auto& s : sums_part_) {
    sums_.force += s.force;
    sums_.stress += s.stress;
    sums_.stiffness += s.stiffness;
    sums_.elastic += s.elastic;
    sums_.contacts += s.contacts;
  }
  if (track) {
    double particle = 0;
    for (const double v : particle_force_part_) particle += v;
    unbalance_ = {sums_.force, particle, true};
  }
  forces_valid_ = true;
}

template <int D>
PowerSums System<D>::power_part(std::size_t lo, std::size_t hi) const {
  PowerSums q;
  for (std::size_t k = lo; k < hi; ++k) {
    q.power += f[k].dot(u[k]) + torque[k].dot(w[k]);
    q.vv += u[k].squaredNorm();
    q.ff += f[k].squaredNorm();
  }
  return q;
}

template <int D>
PowerSums System<D>::power_sums() const {
  if (!power_valid_) {
    const std::size_t T = static_cast<std::size_t>(threads()), n = x.size();
    PowerSums sum;
    for (std::size_t t = 0; t < T; ++t) {
      const PowerSums q = power_part(n * t / T, n * (t + 1) / T);
      sum.power += q.power;
      sum.vv += q.vv;
      sum.ff += q.ff;
    }
    power_ = sum;
    power_valid_ = true;
  }
  return power_;
}

template <int D>
void System<D>::step(double dt, const VelocityMix& mix) {
  last_dt_ = dt;
  if (!forces_valid_) compute_forces();
  power_valid_ = false;  // the velocities change
  // Kick (local damping: each component reduced by alpha |f| against the motion), then
  // drift: the affine map of the step, then the relative motion.
  const double alpha = material.local_damping;
  const Mat<D> M = Mat<D>::Identity() + L * dt;
  const std::size_t n = x.size();
  const int T = threads();
  move_part_.assign(static_cast<std::size_t>(T), 0.0);
  // The rebuild check rides the drift, in parallel: each particle's squared displacement off
  // the affine map since the build (needs_rebuild's serial pass otherwise), and the largest
  // radius.
  const bool track = built_ && !resort_ && x_at_build_.size() == n;
  const Mat<D> F = track ? Mat<D>(Mat<D>(M * h) * h_at_build_.inverse()) : Mat<D>::Identity();
  drift_part_.assign(static_cast<std::size_t>(T), {0.0, 0.0});
  // Per particle, so any split over threads gives the same numbers (kick_drift.cpp: a loop
  // the compiler vectorises).
  // The vectors' components in a row (an empty vector's data() is null: no member of it).
  const auto flat = [](auto& v) { return v.empty() ? nullptr : v.front().data(); };
  KickDrift<D> kd;
  kd.x = flat(x);
  kd.u = flat(u);
  kd.f = flat(f);
  kd.w = flat(w);
  kd.rotation = flat(rotation);
  kd.torque = flat(torque);
  kd.m = m.data();
  kd.inertia = inertia.data();
  kd.r = r.data();
  kd.x_at_build = track ? flat(x_at_build_) : nullptr;
  kd.M = M;
  kd.F = F;
  kd.origin = origin;
  kd.dt = dt;
  kd.alpha = alpha;
  kd.mix = mix.kind == VelocityMix::Kind::kMix    ? MixKind::kMix
           : mix.kind == VelocityMix::Kind::kStop ? MixKind::kStop
                                                  : MixKind::kNone;
  kd.keep = mix.keep;
  kd.scale = mix.scale;
  kd.track = track;
  auto integrate = [&](int t) {
    KickDrift<D> range = kd;
    range.lo = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(T);
    range.hi = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(T);
    const KickDriftSums got = kick_drift(range);
    move_part_[static_cast<std::size_t>(t)] = got.largest;
    drift_part_[static_cast<std::size_t>(t)] = {got.worst, got.rmax};
  };
  if (pool_)
    pool_->run(integrate);
  else
    integrate(0);
  double largest = 0;
  for (const double v : move_part_)
    if (!(v <= largest)) largest = std::isnan(largest) ? largest : v;
  largest_move_ = std::sqrt(largest) * dt;
  h = M * h;
  time += dt;
  ++steps;
  if (track) {
    double worst = 0, rmax = 0;
    for (const auto& [w2, rm] : drift_part_) {
      worst = std::max(worst, w2);
      rmax = std::max(rmax, rm);
    }
    rebuild_due_ = rebuild_criterion(worst, F, rmax) ? 1 : 0;
  }
  compute_forces();
}

template <int D>
Mat<D> System<D>::stress() const {
  return sums_.stress / volume();
}

template <int D>
double System<D>::stiffness() const {
  return sums_.stiffness / (D * volume());
}

template <int D>
double System<D>::unbalanced_force_ratio() const {
  if (sums_.contacts == 0 || f.empty()) return 0.0;
  const UnbalanceSums& u = unbalance_sums();
  return (u.particle / static_cast<double>(f.size())) /
         (u.contact / static_cast<double>(sums_.contacts));
}

template <int D>
const typename System<D>::UnbalanceSums& System<D>::unbalance_sums() const {
  if (!unbalance_.valid) {
    // The ranges and the order compute_forces() gathers them in when tracking.
    const std::size_t T = static_cast<std::size_t>(threads()), n = f.size();
    UnbalanceSums u;
    for (std::size_t t = 0; t < T; ++t) {
      double contact = 0, particle = 0;
      const auto [lo, hi] = pair_range(static_cast<int>(t), static_cast<int>(T));
      for (std::size_t k = lo; k < hi; ++k)
        if (pairs_[k].overlap > 0) contact += pairs_[k].force.norm();
      for (std::size_t p = n * t / T; p < n * (t + 1) / T; ++p) particle += f[p].norm();
      u.contact += contact;
      u.particle += particle;
    }
    u.valid = true;
    unbalance_ = u;
  }
  return unbalance_;
}

template <int D>
double System<D>::kinetic_energy() const {
  double e = 0;
  for (std::size_t p = 0; p < x.size(); ++p)
    e += 0.5 * m[p] * u[p].squaredNorm() + 0.5 * inertia[p] * w[p].squaredNorm();
  return e;
}

template <int D>
double System<D>::elastic_energy() const {
  return sums_.elastic;
}

template <int D>
std::size_t System<D>::contacts() const {
  return sums_.contacts;
}

template <int D>
template <class Self, class Visit>
void System<D>::state_fields(Self& s, Visit&& visit) {
  // One list for writing and reading: the order of a checkpoint's system section.
  visit(s.id);
  visit(s.x);
  visit(s.u);
  visit(s.f);
  visit(s.w);
  visit(s.torque);
  visit(s.rotation);
  visit(s.r);
  visit(s.m);
  visit(s.inertia);
  visit(s.h);
  visit(s.origin);
  visit(s.L);
  visit(s.material);
  visit(s.skin);
  visit(s.time);
  visit(s.steps);
  visit(s.sums_.stress);
  visit(s.sums_.stiffness);
  visit(s.unbalance_.contact);  // save_state computes it first (load_state recomputes it)
  visit(s.sums_.elastic);
  visit(s.sums_.contacts);
  visit(s.forces_valid_);
  visit(s.last_dt_);
  visit(s.x_at_build_);
  visit(s.h_at_build_);
  visit(s.built_);
  visit(s.counters_);
}

template <int D>
template <class P, class Visit>
void System<D>::pair_fields(P& p, Visit&& visit) {
  visit(p.i);
  visit(p.j);
  visit(p.n);
  visit(p.xi);
  visit(p.force);
  visit(p.overlap);
}

template <int D>
void System<D>::save_state(ArchiveWriter& a) const {
  unbalance_sums();  // the cache one of the state's fields holds
  const auto put = [&](const auto& v) { a.put(v); };
  a.section();  // "system"
  a.put(static_cast<std::int32_t>(D));
  a.section();  // "particles, cell, material, contact sums, neighbour list"
  state_fields(*this, put);
  a.section();  // "pairs"
  a.put(static_cast<std::uint64_t>(pairs_.size()));
  for (const Pair<D>& p : pairs_) pair_fields(p, put);
}

template <int D>
void System<D>::load_state(ArchiveReader& a) {
  const auto get = [&](auto& v) { a.get(v); };
  a.section("system");
  std::int32_t dim = 0;
  a.get(dim);
  if (dim != D) a.fail("a " + std::to_string(dim) + "D state, expected " + std::to_string(D) + "D");
  a.section("particles, cell, material, contact sums, neighbour list");
  state_fields(*this, get);
  const std::size_t n = id.size();
  for (std::size_t k : {x.size(), u.size(), f.size(), w.size(), torque.size(), rotation.size(),
                        r.size(), m.size(), inertia.size()})
    if (k != n) a.fail("per-particle arrays of different lengths");
  if (built_ && x_at_build_.size() != n)
    a.fail("the neighbour list's reference has other particles");
  resort_ = false;
  rebuild_due_ = -1;
  unbalance_.valid = false;  // recomputed from the loaded pairs and forces when asked
  power_valid_ = false;
  a.section("pairs");
  pairs_.resize(a.count());
  for (Pair<D>& p : pairs_) {
    pair_fields(p, get);
    if (p.i < 0 || p.j < 0 || static_cast<std::size_t>(p.i) >= n ||
        static_cast<std::size_t>(p.j) >= n)
      a.fail("a pair names particle index " + std::to_string(p.i) + " or " + std::to_string(p.j) +
             " of " + std::to_string(n));
  }
}

template class System<2>;
template class System<3>;

}  // namespace granpipe::sim::dem
