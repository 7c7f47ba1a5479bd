#include "granpipe_io/finite_difference_source.hpp"

#include <map>

#include "granpipe/error.hpp"
#include "granpipe_io/kinematics.hpp"

namespace granpipe::io {

namespace {

bool sorted_by_id(const Table& t) {
  const auto id = t.column(particle_col::kId).values<std::int64_t>();
  for (std::size_t k = 1; k < id.size(); ++k)
    if (id[k] <= id[k - 1]) return false;
  return true;
}

}  // namespace

FiniteDifferenceSource::FiniteDifferenceSource(std::unique_ptr<TrajectorySource> inner,
                                               std::int64_t rate_interval, bool mid)
    : inner_(std::move(inner)), interval_(rate_interval), mid_(mid), info_(inner_->info()) {
  if (interval_ <= 0)
    throw InputError(info_.path + ": rate_interval must be a positive number of steps");
  std::map<std::int64_t, std::int64_t> by_step;
  for (std::int64_t k = 0; k < inner_->info().frames; ++k)
    by_step.emplace(inner_->read_info(k).step, k);
  for (const auto& [step, k] : by_step)
    if (auto it = by_step.find(step + interval_); it != by_step.end()) {
      frame_.push_back(k);
      partner_.push_back(it->second);
    }
  if (frame_.empty() && !by_step.empty()) {
    std::vector<std::int64_t> all;
    for (const auto& [st, k] : by_step) all.push_back(st);
    const std::string steps = steps_preview(all);
    throw InputError(info_.path + ": rates: finite_difference needs frames " +
                     std::to_string(interval_) +
                     " steps apart (rate_interval), and no frame has such a partner; the "
                     "file's steps: " +
                     steps);
  }
  info_.frames = static_cast<std::int64_t>(frame_.size());
  for (const auto& c : info_.particle_columns) spins_ |= c.name == particle_col::kRotation;
  info_.rates = "finite differences of positions" +
                std::string(spins_ ? " and accumulated rotations" : "") + " over " +
                std::to_string(interval_) + " steps (frame pairs)";
  if (info_.has_cell_velocity_gradient) info_.mean_field = "cell: its change over each frame pair";
  bool has_velocity = false;
  for (const auto& c : info_.particle_columns) has_velocity |= c.name == particle_col::kVelocity;
  if (!has_velocity)
    info_.particle_columns.push_back({particle_col::kVelocity, DType::kFloat64, Shape::kVector});
  bool has_spin = false;
  for (const auto& c : info_.particle_columns) has_spin |= c.name == particle_col::kAngularVelocity;
  if (spins_ && !has_spin)
    info_.particle_columns.push_back(
        {particle_col::kAngularVelocity, DType::kFloat64, Shape::kAxial});
}

FrameInfo FiniteDifferenceSource::read_info(std::int64_t index) {
  FrameInfo fi = inner_->read_info(frame_.at(static_cast<std::size_t>(index)));
  fi.index = index;
  return fi;
}

Frame FiniteDifferenceSource::read(std::int64_t index, const ColumnRequest& request) {
  const std::size_t k = static_cast<std::size_t>(index);
  ColumnRequest req = request;
  const bool rates = req.all || req.particle_columns.count(particle_col::kVelocity);
  // Spins by the same pair when the trajectory has accumulated rotations (a quasi-static
  // run's frames at rest have next to none of their own).
  const bool spins =
      spins_ && (req.all || req.particle_columns.count(particle_col::kAngularVelocity));
  if (rates) req.particle_columns.insert(particle_col::kPosition);
  if (spins) req.particle_columns.insert(particle_col::kRotation);
  Frame f = inner_->read(frame_.at(k), req);
  f.info.index = index;
  // The partner's cell and time always: the mean field is the pair's whatever columns were
  // asked for (a frame at rest has no cell motion of its own); its positions and rotations
  // for the rates asked for.
  Frame later;
  if (rates || spins) {
    ColumnRequest columns;
    columns.all = false;
    if (rates) columns.particle_columns.insert(particle_col::kPosition);
    if (spins) columns.particle_columns.insert(particle_col::kRotation);
    later = inner_->read(partner_[k], columns);
  } else {
    later.info = inner_->read_info(partner_[k]);
  }
  const std::string what = info_.path + " (steps " + std::to_string(f.info.step) + " and " +
                           std::to_string(later.info.step) + ")";
  const double dt = later.info.time - f.info.time;
  if (!(dt > 0))
    throw InputError(what + ": the paired state is not later in time (dt = " + std::to_string(dt) +
                     ")");
  if ((rates || spins) && (!sorted_by_id(f.particles) || !sorted_by_id(later.particles)))
    throw InputError(what + ": finite differences need the particles in increasing id order");
  if (spins) finite_difference_spin(f.particles, later.particles, dt, what);
  const Cell first = f.info.cell;
  if (rates) {
    Cell middle;
    finite_difference_velocity(f.particles, f.info.cell, later.particles, later.info.cell, dt,
                               false, what, mid_ ? &middle : nullptr);
    f.info.rates = RateSource::kFiniteDifference;
    f.info.rate_steps = later.info.step - f.info.step;
    if (mid_) f.info.cell = middle;
  }
  if (f.info.cell_velocity_gradient)
    f.info.cell_velocity_gradient = cell_rate(first, later.info.cell, dt, f.info.cell);
  set_mean_field(f);
  return f;
}

}  // namespace granpipe::io
