#include "granpipe_io/kinematics.hpp"

#include "granpipe/velocity_fit.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "fit_sums_avx512.hpp"
#include "granpipe/error.hpp"
#include "granpipe/ports.hpp"

namespace granpipe::io {

namespace {

/// fit_velocity_gradient(particles, d, false), its sums by AVX-512 where the CPU has it.
std::optional<VelocityFit> fitted(const Table& particles, int d) {
#if GRANPIPE_AVX512_DECIMALS
  const Column* xc = particles.find(particle_col::kPosition);
  const Column* vc = particles.find(particle_col::kVelocity);
  const std::size_t n = particles.rows();
  if (lammps::avx512::available() && xc && vc && n >= static_cast<std::size_t>(d) + 1)
    return with_dimension(d, [&](auto dim) {
      detail::VelocityFitSums<decltype(dim)::value> s;
      fit_sums_avx512(xc->values<double>().data(), vc->values<double>().data(), n, s);
      return s.fit();
    });
#endif
  return fit_velocity_gradient(particles, d, /*residual=*/false);
}

}  // namespace

void set_mean_field(Frame& f) {
  if (f.info.cell_velocity_gradient) {
    f.info.mean_velocity_gradient = f.info.cell_velocity_gradient;
    f.info.mean_field = MeanFieldSource::kCell;
  } else if (auto fit = fitted(f.particles, f.info.dim)) {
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

namespace {

template <int D>
void finite_difference_velocity(std::span<double> v, std::span<const std::int64_t> ids,
                                std::span<const std::int64_t> ids2, std::span<double> x,
                                std::span<const double> x2, const std::int32_t* im,
                                const std::int32_t* im2, const Cell& cell_now,
                                const Cell& later_as_given, double dt, const std::string& what,
                                bool mid) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  // Both states in one basis (a tilt flip in between changes the later cell's basis, and
  // LAMMPS changes the image flags with it): h2 = h2_given M, image = M^-1 image_given.
  const Eigen::Matrix3i m = later_as_given.basis_change_towards(cell_now);
  const Cell cell_later = later_as_given.in_basis_of(cell_now);
  const Eigen::Matrix<int, D, D> m_inv =
      Eigen::Matrix<double, D, D>(m.template topLeftCorner<D, D>().template cast<double>())
          .inverse()
          .array()
          .round()
          .matrix()
          .template cast<int>();
  const Mat h2 = cell_later.h().topLeftCorner<D, D>();
  const Mat h_inv = cell_now.h_inverse().topLeftCorner<D, D>();
  const Mat h2_inv = cell_later.h_inverse().topLeftCorner<D, D>();
  const Vec o = cell_now.origin().head<D>(), o2 = cell_later.origin().head<D>();
  std::size_t k2 = 0;
  for (std::size_t r = 0; r < ids.size(); ++r) {
    while (k2 < ids2.size() && ids2[k2] < ids[r]) ++k2;
    if (k2 == ids2.size() || ids2[k2] != ids[r])
      throw InputError(what + ": particle " + std::to_string(ids[r]) +
                       " is missing from the paired state, so it has no finite-difference rate");
    const Eigen::Map<const Vec> a(x.data() + r * D), b(x2.data() + k2 * D);
    Vec disp;
    if (im) {
      Eigen::Matrix<int, D, 1> given, now_image;
      for (int q = 0; q < D; ++q) given[q] = im2[k2 * D + q], now_image[q] = im[r * D + q];
      const Vec di = (m_inv * given - now_image).template cast<double>();
      // The copy of the particle that was at a, in the later cell: the image difference is
      // taken in the later cell (unwrapping both states with their own cells would add the
      // cell's motion h-dot * image, the velocity of a far image, not of this copy).
      disp = b + h2 * di - a;
    } else {
      // Fractional coordinates in each state's own cell: an affinely remapped particle keeps
      // its fractional position, so only a true crossing changes it by about one.
      const Vec s = h_inv * (a - o), s2 = h2_inv * (b - o2);
      Vec ds = s2 - s;
      for (int q = 0; q < D; ++q)
        if (cell_later.periodic(q)) ds[q] -= std::nearbyint(ds[q]);
      disp = (o2 + h2 * (s + ds)) - a;
    }
    for (int q = 0; q < D; ++q) v[r * D + q] = disp[q] / dt;
    if (mid) {
      for (int q = 0; q < D; ++q) x[r * D + q] += 0.5 * disp[q];
    }
  }
}

}  // namespace

Eigen::Matrix3d cell_rate(const Cell& first, const Cell& second, double dt, const Cell& at) {
  const int d = first.dim();
  const Cell b = second.in_basis_of(first);
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L.topLeftCorner(d, d) =
      (b.h() - first.h()).topLeftCorner(d, d) / dt * at.h_inverse().topLeftCorner(d, d);
  return L;
}

bool mid_geometry(const std::string& rate_geometry) {
  if (rate_geometry != "start" && rate_geometry != "mid")
    throw InputError("source: rate_geometry must be start or mid (got " + rate_geometry + ")");
  return rate_geometry == "mid";
}

void finite_difference_spin(Table& now, const Table& later, double dt, const std::string& what) {
  // Added first: adding a column may move the others.
  auto w = now.add(particle_col::kAngularVelocity, DType::kFloat64, Shape::kAxial).values<double>();
  const std::size_t c = w.size() / std::max<std::size_t>(now.rows(), 1);
  const Column& r1 = now.column(particle_col::kRotation);
  const Column& r2 = later.column(particle_col::kRotation);
  for (const Column* r : {&r1, &r2})
    if (static_cast<std::size_t>(r->components()) != c)
      throw InputError(what + ": the rotation column has " + std::to_string(r->components()) +
                       " components, a " + std::to_string(now.dim()) + "D spin " +
                       std::to_string(c));
  const auto a = r1.values<double>(), b = r2.values<double>();
  const auto ids = now.column(particle_col::kId).values<std::int64_t>();
  const auto ids2 = later.column(particle_col::kId).values<std::int64_t>();
  std::size_t k2 = 0;
  for (std::size_t r = 0; r < ids.size(); ++r) {
    while (k2 < ids2.size() && ids2[k2] < ids[r]) ++k2;
    if (k2 == ids2.size() || ids2[k2] != ids[r])
      throw InputError(what + ": particle " + std::to_string(ids[r]) +
                       " is missing from the paired state, so it has no finite-difference spin");
    for (std::size_t q = 0; q < c; ++q) w[r * c + q] = (b[k2 * c + q] - a[r * c + q]) / dt;
  }
}

void finite_difference_velocity(Table& now, const Cell& cell_now, const Table& later,
                                const Cell& cell_later, double dt, bool wrapped,
                                const std::string& what, Cell* mid) {
  if (!(dt > 0))
    throw InputError(what + ": the paired state is not later in time (dt = " + std::to_string(dt) +
                     ")");
  // Added first: adding a column may move the others.
  Column& vc = now.add(particle_col::kVelocity, DType::kFloat64, Shape::kVector);
  const Column* im = now.find("image");
  const Column* im2 = later.find("image");
  const bool images = wrapped && im && im2;
  with_dimension(now.dim(), [&](auto dim) {
    finite_difference_velocity<decltype(dim)::value>(
        vc.values<double>(), now.column(particle_col::kId).values<std::int64_t>(),
        later.column(particle_col::kId).values<std::int64_t>(),
        now.column(particle_col::kPosition).values<double>(),
        later.column(particle_col::kPosition).values<double>(),
        images ? im->values<std::int32_t>().data() : nullptr,
        images ? im2->values<std::int32_t>().data() : nullptr, cell_now, cell_later, dt, what,
        mid != nullptr);
  });
  if (mid) {
    const Cell b = cell_later.in_basis_of(cell_now);
    *mid = Cell(cell_now.dim(), 0.5 * (cell_now.h() + b.h()),
                0.5 * (cell_now.origin() + b.origin()), cell_now.periodic_flags());
  }
}

}  // namespace granpipe::io
