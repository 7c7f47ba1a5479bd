// The DEM state and its time stepping, for D = 2 (disks) or D = 3 (spheres), in a periodic
// cell that deforms homogeneously.
//
// Kinematics: x are continuous positions (never wrapped) and u the velocities relative to the
// cell's affine field, so a particle's total velocity is u + L (x - origin), L = hdot h^-1.
// The image of j displaced by the cell vectors h n moves with u_j + L (x_j + h n - origin):
// periodic images carry the cell's velocity field. A particle at rest in u is carried
// affinely; contacts see only relative motion.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "granpipe_sim/dem/contact_law.hpp"
#include "granpipe_sim/dem/fork_join.hpp"
#include "granpipe_sim/dem/material.hpp"
#include "granpipe_sim/dem/state_archive.hpp"
#include "granpipe_sim/dem/types.hpp"

namespace granpipe::sim::dem {

/// A pair within the neighbour cutoff: i, j and the image n of j (x_j + h n is i's
/// neighbour), with the contact's history and last force.
template <int D>
struct Pair {
  std::int32_t i = 0, j = 0;
  Eigen::Matrix<std::int32_t, D, 1> n = Eigen::Matrix<std::int32_t, D, 1>::Zero();
  Vec<D> xi = Vec<D>::Zero();     ///< tangential spring displacement
  Vec<D> force = Vec<D>::Zero();  ///< last force i exerted on j (zero when not touching)
  double overlap = 0.0;
};

/// A change of the velocities that step() makes before its kick (FIRE's, fire.hpp):
/// kMix turns them towards the forces, u <- keep u + scale f; kStop zeroes every velocity
/// and spin. In the step's own pass, so it costs no pass of its own.
struct VelocityMix {
  enum class Kind { kNone, kMix, kStop } kind = Kind::kNone;
  double keep = 1, scale = 0;
};

/// What FIRE decides by, at the current forces and velocities: P = sum f.u + torque.w,
/// sum |u|^2 and sum |f|^2.
struct PowerSums {
  double power = 0, vv = 0, ff = 0;
};

struct StepCounters {
  std::int64_t builds = 0;            ///< neighbour-list rebuilds
  std::int64_t dangerous_builds = 0;  ///< rebuilds that found a contact the old list lacked
};

template <int D>
class System {
 public:
  /// @param skin  Verlet skin (length): pairs within r_i + r_j + skin are listed, and the list
  ///              is rebuilt when motion since the last build could have closed the skin
  System(const Mat<D>& h, const Vec<D>& origin, const Material& material, double skin);

  /// Adds a particle at rest; mass and moment of inertia from the radius and the density
  /// (disks in 2D: per unit thickness). Returns its index.
  std::size_t add(std::int64_t id, const Vec<D>& x, double radius);

  /// Density scaling: every particle lighter than `mass` gets that mass, and its moment of
  /// inertia grows by the same factor (its m r^2 / I, and so its rolling, is kept). Returns
  /// how many particles were made heavier.
  std::size_t raise_masses_to(double mass);

  /// Threads for the force and integration loops. Thread t owns a contiguous range of
  /// particles and the pairs whose i it owns; what those pairs give a later thread's
  /// particle is added after, in thread order. The result depends on the thread count (the
  /// grouping of the sums) but, for a given count, not on scheduling: runs are reproducible
  /// bit for bit.
  void set_threads(int threads);
  int threads() const { return pool_ ? pool_->threads() : 1; }

  /// Keeps the particles sorted along a Morton (Z-order) curve of their wrapped positions,
  /// re-sorted at every neighbour-list build, so that a pair's two particles, and the pairs
  /// that follow it, lie near in memory (the pair loop then runs from cache instead of
  /// fetching each particle's state from far away). Off by default, and then an index stays
  /// the one add() returned; on, indices change at builds and `id` names each particle. The
  /// order is a function of the positions alone, so runs stay reproducible bit for bit.
  /// Turned on over a built list, it re-sorts (and rebuilds) at the next force computation;
  /// load_state does not re-sort (the loaded system steps exactly as the saved one).
  void set_spatial_order(bool on) {
    resort_ = on && !spatial_order_ && built_;
    spatial_order_ = on;
  }

  /// Gathers what unbalanced_force_ratio() reads (every contact force's and every particle's
  /// net force's magnitude) in the force computation's own passes, for a caller that asks
  /// for the ratio after every step (a compaction's convergence test). Off, the ratio takes
  /// its own pass when asked. The ratio is the same bit for bit either way.
  void set_track_unbalance(bool on) { track_unbalance_ = on; }
  /// Likewise for power_sums(), which a FIRE relaxation asks for before every step.
  void set_track_power(bool on) { track_power_ = on; }
  /// The contact law a block of pairs at a time, vectorised (on, the default), or a pair at
  /// a time through contact_force (contact_law.hpp): the reference the blocks are tested
  /// against, bit for bit; slower.
  void set_contact_lanes(bool on) { contact_lanes_ = on; }
  /// FIRE's sums for the current forces and velocities: from the last force computation's
  /// pass when tracked, else taken when asked; either way each thread's range of particles
  /// in turn, so the two agree bit for bit (and equal a plain sum in particle order on one
  /// thread). Velocities changed outside step() after the last compute_forces() are not seen
  /// by the tracked sums.
  PowerSums power_sums() const;

  /// One step of length dt (leapfrog: kick with the current forces, then drift), the
  /// velocities first changed by `mix`.
  void step(double dt, const VelocityMix& mix);
  void step(double dt) { step(dt, VelocityMix{}); }
  /// Computes forces for the current positions (step() does this; call it once before
  /// reading forces of a fresh state).
  void compute_forces();

  // State (public: the producer reads and writes it, tests set it up).
  std::vector<std::int64_t> id;
  std::vector<Vec<D>> x, u, f;
  std::vector<Spin<D>> w, torque;
  /// Each particle's accumulated rotation, the sum of w dt over its steps (axial, as w): its
  /// change over a frame pair is the pair's mean spin, which a quasi-static loading's frames
  /// at rest (w near 0) need for their rates.
  std::vector<Spin<D>> rotation;
  std::vector<double> r, m, inertia;
  Mat<D> h;
  Vec<D> origin;
  Mat<D> L = Mat<D>::Zero();  ///< the cell's velocity gradient: hdot = L h
  Material material;
  double skin;
  double time = 0.0;
  std::int64_t steps = 0;

  // Derived quantities.
  double volume() const { return std::abs(h.determinant()); }
  /// sigma = (1/V) sum over contacts of f (x) l, f the force i exerts on j and l the branch
  /// from i to j: compression positive. Derived quantities are of the state at the last
  /// compute_forces (every step() ends with one).
  Mat<D> stress() const;
  /// Mean |sum of forces| on a particle over the mean contact force magnitude (0 when there
  /// are no contacts).
  double unbalanced_force_ratio() const;
  /// sum over contacts of k |l|^2 / (D V), k the normal tangent stiffness: about how much a small
  /// homogeneous strain e changes the stress (by K e); the stress servo's gain.
  double stiffness() const;
  double kinetic_energy() const;  ///< of the motion relative to the cell's field, with rotation
  /// normal springs only: sum kn delta^2 / 2 (Hertz: 8/15 Y* sqrt(R*) delta^5/2)
  double elastic_energy() const;
  std::size_t contacts() const;
  const std::vector<Pair<D>>& pairs() const { return pairs_; }
  const StepCounters& counters() const { return counters_; }
  /// The largest displacement of a particle relative to the cell's field in the last step
  /// (|u| dt; NaN when a velocity is not finite). Beyond the skin, contacts go unseen.
  double last_step_largest_move() const { return largest_move_; }
  /// The smallest critical time step of the current particles and material (without
  /// friction the tangential spring carries no force, and only kn counts). For Hertz, whose
  /// stiffness has no scale of its own, the smallest particle's Rayleigh time.
  double critical_time_step() const;

  /// The complete state, bit for bit (particles, cell, contact histories, the neighbour
  /// list and its reference, the forces of the last step): a system loaded from it steps
  /// exactly as the saved one would have. The thread count is not part of it.
  void save_state(ArchiveWriter& out) const;
  /// @throws FileIOError when the archive is damaged or of another dimension.
  void load_state(ArchiveReader& in);

 private:
  void build_pairs();
  /// Permutes every particle array (and the pairs' indices) into Morton order.
  void sort_spatially();
  bool needs_rebuild() const;
  bool rebuild_criterion(double worst_squared_move, const Mat<D>& F, double rmax) const;
  /// The state a checkpoint holds, field by field, for save_state and load_state alike.
  template <class Self, class Visit>
  static void state_fields(Self& s, Visit&& visit);
  template <class P, class Visit>
  static void pair_fields(P& p, Visit&& visit);

  std::vector<Pair<D>> pairs_;
  // Sums over the touching pairs, gathered by compute_forces (the loop that visits them
  // anyway): what stress(), stiffness(), contacts() and the energies read.
  struct ContactSums {
    Mat<D> stress = Mat<D>::Zero();
    double stiffness = 0, elastic = 0;
    double force = 0;  // contact forces' magnitudes, when tracked
    std::size_t contacts = 0;
  } sums_;
  // The sums of the contact forces' and of the particles' net forces' magnitudes, which only
  // the unbalanced-force ratio reads: gathered with the forces when tracked, else taken when
  // asked (square roots saved on the steps that do not ask). Either way each is summed over
  // the threads' ranges (of pairs, of particles), the ranges in thread order, so the two
  // ways agree bit for bit.
  struct UnbalanceSums {
    double contact = 0, particle = 0;
    bool valid = false;
  };
  const UnbalanceSums& unbalance_sums() const;
  mutable UnbalanceSums unbalance_;
  bool track_unbalance_ = false;
  std::vector<double> particle_force_part_;  // each thread's share of unbalance_.particle
  /// One range of particles' share of the power sums.
  PowerSums power_part(std::size_t lo, std::size_t hi) const;
  mutable PowerSums power_;
  mutable bool power_valid_ = false;
  bool track_power_ = false;
  bool contact_lanes_ = true;
  std::vector<PowerSums> power_parts_;  // each thread's share of power_
  // Threads > 1: what a thread's pairs give particles a later thread owns.
  struct LaterForce {
    std::size_t j;
    Vec<D> force;
    Spin<D> torque;
  };
  /// Pairs [lo, hi): their forces into f / torque (i's, and j's below own_end; with kSplit,
  /// those of j >= own_end appended to later in pair order), their contact sums into sums (one
  /// thread's share). Without kSplit every j is below own_end (one thread). A block of pairs
  /// at a time through contact_lanes (src/dem/contact_lanes.hpp), or with
  /// set_contact_lanes(false) a pair at a time through pair_force: the same bits.
  template <bool kTrack, bool kSplit>
  void force_range(std::size_t lo, std::size_t hi, std::size_t own_end, ContactSums& sums,
                   std::vector<LaterForce>& later);
  /// The force of one pair: i's share into fo / to (the caller's arrays), j's handed to
  /// to_j(j, force, torque), the pair's contact sums into sums (one thread's).
  template <bool kTrack, class ToJ>
  [[gnu::flatten]] void pair_force(Pair<D>& pr, Vec<D>* fo, Spin<D>* to, ContactSums& sums,
                                   ToJ&& to_j) const;
  /// Thread t of T's pairs: those whose i it owns.
  std::pair<std::size_t, std::size_t> pair_range(int t, int T) const;
  std::unique_ptr<ForkJoin> pool_;
  // Threads > 1: each thread's forces on particles a later thread owns, added after all
  // threads are done, in thread order.
  std::vector<std::vector<LaterForce>> later_part_;
  // Threads > 1: each thread's contact sums, added in thread order.
  std::vector<ContactSums> sums_part_;
  std::vector<double> move_part_;  // each thread's largest squared move of the last step
  // Each thread's largest squared displacement off the affine map since the build, and
  // largest radius; and what step() concluded from them for the compute_forces() it ends
  // with (-1: not known, needs_rebuild() computes it).
  std::vector<std::pair<double, double>> drift_part_;
  int rebuild_due_ = -1;
  double largest_move_ = 0.0;
  bool forces_valid_ = false;
  double last_dt_ = 0.0;  // the step the tangential history integrates over
  HertzConstants hertz_;  // of `material`, set by each force pass (Hertz model only)
  std::vector<Vec<D>> x_at_build_;
  Mat<D> h_at_build_;
  bool built_ = false;
  bool spatial_order_ = false;
  bool resort_ = false;  // spatial order turned on over a built list: rebuild at once
  StepCounters counters_;
};

extern template class System<2>;
extern template class System<3>;

}  // namespace granpipe::sim::dem
