// One state of the assembly, as a trajectory source yields it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include "granpipe/cell.hpp"
#include "granpipe/table.hpp"

namespace granpipe {

/// Names of the frame's standard particle columns. Sources may add any other column.
///   id               int64   particle id, unique within a frame (not necessarily contiguous)
///   radius           float64 length
///   position         vector  length; wrapped or not, measures must not assume either
///   velocity         vector  length/time, total (affine part included)
///   angular_velocity axial   1/time, counter-clockwise positive in 2D
///   force            vector  the total force on the particle
///   rotation         axial   the accumulated rotation (the sum of angular_velocity dt since
///                            some start), when the producer integrates it (granpipe's DEM):
///                            finite-difference rates take angular velocities from its change
namespace particle_col {
inline constexpr const char* kId = "id";
inline constexpr const char* kRadius = "radius";
inline constexpr const char* kPosition = "position";
inline constexpr const char* kVelocity = "velocity";
inline constexpr const char* kAngularVelocity = "angular_velocity";
inline constexpr const char* kForce = "force";
inline constexpr const char* kRotation = "rotation";
}  // namespace particle_col

/// Names of the frame's standard contact columns.
///   i, j   int64   row indices into the frame's particle table (not ids), i != j or shift != 0
///   shift  int32 x d  integer image of j as i sees it: the contacting copy of j sits at
///                  x_j + h shift (positions as stored in the particle table)
///   force  vector  the force that particle i exerts on particle j (so j pushes i with -force)
///   point  vector  contact point, when the source knows it
namespace contact_col {
inline constexpr const char* kI = "i";
inline constexpr const char* kJ = "j";
inline constexpr const char* kShift = "shift";
inline constexpr const char* kForce = "force";
inline constexpr const char* kPoint = "point";
}  // namespace contact_col

/// How the particle table's velocity column was obtained.
enum class RateSource : std::uint8_t {
  kNone,              ///< no velocity column
  kVelocity,          ///< the source's own velocities (instantaneous)
  kFiniteDifference,  ///< (x(t + dt) - x(t)) / dt against a paired state rate_steps later
};
/// Where the mean field (the velocity gradient relative motion is compared with) came from.
enum class MeanFieldSource : std::uint8_t {
  kNone,  ///< unknown (no deforming cell and no velocities to fit)
  kCell,  ///< the deforming periodic cell: hdot h^-1
  kFit,   ///< a least-squares fit v = L x + c to the particle velocities (fixed box)
};

/// Frame metadata every measure sees, beside its declared input tables.
struct FrameInfo {
  std::int64_t index = 0;  ///< position of the frame in the source (0-based)
  std::int64_t step = 0;   ///< simulation time step
  double time = 0.0;       ///< simulation time
  int dim = 3;             ///< 2 or 3
  Cell cell;
  /// The cell's velocity gradient L = hdot h^-1 (row p, column q: dv_p/dx_q), when the source
  /// knows it (a deforming periodic cell). Only the top-left dim x dim block is meaningful.
  std::optional<Eigen::Matrix3d> cell_velocity_gradient;
  RateSource rates = RateSource::kNone;
  std::int64_t rate_steps = 0;  ///< finite differences: steps between the state and its pair
  /// The mean field L-bar (same layout as cell_velocity_gradient) and where it came from.
  std::optional<Eigen::Matrix3d> mean_velocity_gradient;
  MeanFieldSource mean_field = MeanFieldSource::kNone;
};

/// A frame: metadata, the particle table, and the contact table when the source has one.
struct Frame {
  FrameInfo info;
  Table particles{RowKind::kParticle, 0};
  std::optional<Table> contacts;
};

}  // namespace granpipe
