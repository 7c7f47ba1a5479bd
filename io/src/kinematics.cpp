#include "granpipe_io/kinematics.hpp"

#include "granpipe/velocity_fit.hpp"

#include <Eigen/LU>
#include <cmath>

#include "granpipe/error.hpp"

namespace granpipe::io {

void set_mean_field(Frame& f) {
  if (f.info.cell_velocity_gradient) {
    f.info.mean_velocity_gradient = f.info.cell_velocity_gradient;
    f.info.mean_field = MeanFieldSource::kCell;
  } else if (auto fit = granpipe::fit_velocity_gradient(f.particles, f.info.dim)) {
    f.info.mean_velocity_gradient = fit->L;
    f.info.mean_field = MeanFieldSource::kFit;
  } else {
    f.info.mean_velocity_gradient.reset();
    f.info.mean_field = MeanFieldSource::kNone;
  }
}

std::string steps_preview(const std::vector<std::int64_t>& sorted_steps) {
  std::string steps;
  for (std::int64_t st : sorted_steps) {
    if (steps.size() > 80) {
      steps += " ...";
      break;
    }
    steps += (steps.empty() ? "" : " ") + std::to_string(st);
  }
  return steps;
}

void finite_difference_velocity(Table& now, const Cell& cell_now, const Table& later,
                                const Cell& cell_later, double dt, bool wrapped,
                                const std::string& what) {
  if (!(dt > 0))
    throw InputError(what + ": the paired state is not later in time (dt = " + std::to_string(dt) +
                     ")");
  const int d = now.dim();
  const auto ids = now.column(particle_col::kId).values<std::int64_t>();
  const auto ids2 = later.column(particle_col::kId).values<std::int64_t>();
  const auto x = now.column(particle_col::kPosition).values<double>();
  const auto x2 = later.column(particle_col::kPosition).values<double>();
  const Column* im = now.find("image");
  const Column* im2 = later.find("image");
  const bool images = wrapped && im && im2;
  const Eigen::MatrixXd h = cell_now.h().topLeftCorner(d, d);
  const Eigen::MatrixXd h2 = cell_later.h().topLeftCorner(d, d);
  const Eigen::MatrixXd h_inv = cell_now.h_inverse().topLeftCorner(d, d);
  const Eigen::MatrixXd h2_inv = cell_later.h_inverse().topLeftCorner(d, d);
  const Eigen::VectorXd o = cell_now.origin().head(d), o2 = cell_later.origin().head(d);
  Column& vc = now.add(particle_col::kVelocity, DType::kFloat64, Shape::kVector);
  auto v = vc.values<double>();
  std::size_t k2 = 0;
  for (std::size_t r = 0; r < ids.size(); ++r) {
    while (k2 < ids2.size() && ids2[k2] < ids[r]) ++k2;
    if (k2 == ids2.size() || ids2[k2] != ids[r])
      throw InputError(what + ": particle " + std::to_string(ids[r]) +
                       " is missing from the paired state, so it has no finite-difference rate");
    Eigen::Map<const Eigen::VectorXd> a(x.data() + r * d, d), b(x2.data() + k2 * d, d);
    Eigen::VectorXd disp;
    if (images) {
      Eigen::VectorXd ia(d), ib(d);
      for (int q = 0; q < d; ++q) {
        ia[q] = im->values<std::int32_t>()[r * d + q];
        ib[q] = im2->values<std::int32_t>()[k2 * d + q];
      }
      // The copy of the particle that was at a, in the later cell: the image difference is
      // taken in the later cell (unwrapping both states with their own cells would add the
      // cell's motion h-dot * image, the velocity of a far image, not of this copy).
      disp = b + h2 * (ib - ia) - a;
    } else {
      // Fractional coordinates in each state's own cell: an affinely remapped particle keeps
      // its fractional position, so only a true crossing changes it by about one.
      const Eigen::VectorXd s = h_inv * (a - o), s2 = h2_inv * (b - o2);
      Eigen::VectorXd ds = s2 - s;
      for (int q = 0; q < d; ++q)
        if (cell_later.periodic(q)) ds[q] -= std::nearbyint(ds[q]);
      disp = (o2 + h2 * (s + ds)) - a;
    }
    for (int q = 0; q < d; ++q) v[r * d + q] = disp[q] / dt;
  }
}

}  // namespace granpipe::io
