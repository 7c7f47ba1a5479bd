// Finite-difference rates over frame pairs, for any source: the paper's way of measuring
// motion (positions differenced over 100 steps), on a trajectory that holds each frame with a
// second state rate_interval steps later (as `granpipe simulate` writes them).
#pragma once

#include <memory>
#include <vector>

#include "granpipe_io/source.hpp"

namespace granpipe::io {

/// Wraps `inner`: its frames are those of `inner` that have a partner exactly `rate_interval`
/// steps later (a frame that is only a partner is not one itself). A frame's velocity is
/// (x(partner) - x) / dt, particle by particle by id, through periodic boundaries; its cell
/// velocity gradient is the cell's change over the same pair, (h' h^-1 - I) / dt, so that the
/// mean field and the rates describe the same interval. When the trajectory has accumulated
/// rotations (particle_col::kRotation, as granpipe's DEM writes), a frame's angular velocity
/// is their change over the same pair, / dt, in place of its own. With `mid` (rate_geometry: mid)
/// the frame's positions and cell are those of the interval's middle (kinematics.hpp).
class FiniteDifferenceSource final : public TrajectorySource {
 public:
  /// @throws InputError when no frame has a partner (naming the steps found).
  FiniteDifferenceSource(std::unique_ptr<TrajectorySource> inner, std::int64_t rate_interval,
                         bool mid = false);

  const SourceInfo& info() const override { return info_; }
  Frame read(std::int64_t index, const ColumnRequest& request) override;
  FrameInfo read_info(std::int64_t index) override;

 private:
  std::unique_ptr<TrajectorySource> inner_;
  std::int64_t interval_;
  bool mid_;
  bool spins_ = false;  // the trajectory has accumulated rotations: spins by differences
  SourceInfo info_;
  std::vector<std::int64_t> frame_, partner_;  // inner indices of each frame and its partner
};

}  // namespace granpipe::io
