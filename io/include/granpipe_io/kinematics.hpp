// Rates and the mean field, the same for every source: particle velocities by finite
// differences between two states, and the mean velocity gradient L-bar (the cell's when it
// deforms, else a least-squares fit to the velocities). See MEASURES.md, Kinematics.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "granpipe/frame.hpp"

namespace granpipe::io {

/// Sets f.info.mean_velocity_gradient and mean_field: the cell's gradient when there is one,
/// else the fit to the velocity column when there is one (granpipe/velocity_fit.hpp), else none.
void set_mean_field(Frame& f);

/// The first steps of a trajectory, space-separated and cut at about 80 characters ("..."),
/// for a message that says which steps a file has.
std::string steps_preview(const std::vector<std::int64_t>& sorted_steps);

/// Replaces (or adds) the velocity column of `now` with (x(later) - x(now)) / dt, particle by
/// particle matched by id (both tables sorted by id). A particle that crossed a periodic
/// boundary is followed through it: by image flags when the positions are wrapped and both
/// tables have an "image" column, else by the nearest image in each cell's fractional
/// coordinates (which needs motion under half a cell between the two states).
/// With `mid` set, the positions of `now` are moved to the interval's middle, x + disp/2, and
/// *mid receives the middle cell ((h1 + h2)/2 in h1's basis, (o1 + o2)/2): the configuration
/// at which a difference quotient is second-order accurate (rate_geometry: mid).
/// @throws InputError naming the id when a particle of `now` is missing from `later`.
void finite_difference_velocity(Table& now, const Cell& cell_now, const Table& later,
                                const Cell& cell_later, double dt, bool wrapped,
                                const std::string& what, Cell* mid = nullptr);

/// Replaces (or adds) the angular_velocity column of `now` with (rotation(later) -
/// rotation(now)) / dt, particle by particle matched by id (both tables sorted by id, every
/// particle of `now` in `later`, as finite_difference_velocity has checked): the pair's mean
/// spin, from the accumulated rotations a producer wrote (particle_col::kRotation).
/// @throws InputError naming the id when a particle of `now` is missing from `later`, or when
/// the two rotation columns differ in components.
void finite_difference_spin(Table& now, const Table& later, double dt, const std::string& what);

/// The cell velocity gradient over a frame pair, (h2 - h1)/dt h_at^-1 with h2 taken in h1's
/// basis (a tilt flip between them is no jump), evaluated at the cell `at` (h1's own for the
/// start geometry, the middle cell for the mid one).
Eigen::Matrix3d cell_rate(const Cell& first, const Cell& second, double dt, const Cell& at);

/// "start" or "mid": where finite-difference rates take the geometry (see above).
bool mid_geometry(const std::string& rate_geometry);

}  // namespace granpipe::io
