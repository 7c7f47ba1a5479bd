#pragma once
// The 2D regular triangulation's power test with a semi-static filter in front of CGAL's.
//
// Why: Debian 12's CGAL 5.5 gives Epick a static filter for the 3D power test but none for the
// 2D one, so each 2D test goes through interval arithmetic (a rounding-mode switch and twice
// the operations) before it can answer. That was 43% of delaunay_cells' own time at the
// paper's 10,816 disks (perf). The filter below answers in plain doubles when an error bound
// certifies the sign, and otherwise asks CGAL's own filtered predicate. Either way the answer
// is the exact sign, so the triangulation is the one CGAL alone makes (tested against it).
//
// The bound is CGAL's: its 3D filter (Filtered_kernel/internal/Static_filters/
// Power_side_of_oriented_power_sphere_3.h, the 3+1-point case for coplanar points) begins with
// this very determinant, evaluated in the same order, with the z column zero. For the same
// doubles it is the same floating-point expression, so its bound, made by CGAL's filter
// generator for any z, holds with z = 0.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>

namespace granpipe::plugins {

/// Epick with the 2D power test filtered statically; everything else is Epick's.
struct EpickStaticPower2 : CGAL::Exact_predicates_inexact_constructions_kernel {
  using Base = CGAL::Exact_predicates_inexact_constructions_kernel;

  class Power_side_of_oriented_power_circle_2 : public Base::Power_side_of_oriented_power_circle_2 {
    using Exact = Base::Power_side_of_oriented_power_circle_2;
    using WP = Base::Weighted_point_2;

   public:
    using result_type = Exact::result_type;
    using Exact::operator();

    /// The side of t against the power circle of p, q, r: the sign of the determinant of rows
    /// (p - t, |p - t|^2 + w_t - w_p), the same for q and r (kernel_ftC2.h).
    result_type operator()(const WP& p, const WP& q, const WP& r, const WP& t) const {
      int sign = 0;
      if (certified_sign(p, q, r, t, sign))
        return sign > 0 ? CGAL::ON_POSITIVE_SIDE : CGAL::ON_NEGATIVE_SIDE;
      return Exact::operator()(p, q, r, t);
    }

    /// The filter alone: true, with the determinant's sign (+1 or -1), when doubles certify it;
    /// false when CGAL must decide (a zero or nearly zero determinant, or magnitudes outside
    /// the bound's range).
    static bool certified_sign(const WP& p, const WP& q, const WP& r, const WP& t, int& sign) {
      const double tx = t.x(), ty = t.y(), tw = t.weight();
      const double dpx = p.x() - tx, dpy = p.y() - ty, twp = tw - p.weight();
      const double dqx = q.x() - tx, dqy = q.y() - ty, twq = tw - q.weight();
      const double drx = r.x() - tx, dry = r.y() - ty, twr = tw - r.weight();
      // ((dx^2 + dy^2) + dz^2) + (w_t - w): CGAL's 3D order, with dz^2 = 0 added exactly.
      const double dpt = (dpx * dpx + dpy * dpy) + twp;
      const double dqt = (dqx * dqx + dqy * dqy) + twq;
      const double drt = (drx * drx + dry * dry) + twr;
      // CGAL::determinant's expansion (determinant.h), in its order.
      const double m01 = dpx * dqy - dqx * dpy;
      const double m02 = dpx * dry - drx * dpy;
      const double m12 = dqx * dry - drx * dqy;
      const double det = (m01 * drt - m02 * dqt) + m12 * dpt;

      const double max2 = std::max({std::abs(dpx), std::abs(dqx), std::abs(drx)});
      const double max3 = std::max({std::abs(dpy), std::abs(dqy), std::abs(dry)});
      const double max1 = std::max(max2, max3);
      const double max4 = std::max({std::abs(twp), std::abs(twq), std::abs(twr)});
      const double lower = std::min(max2, max3);
      // Outside these ranges the bound could underflow or overflow (CGAL's constants); a NaN
      // fails every comparison and is left to CGAL as well.
      const bool in_range = lower >= 2.92391967062015793913e-74 &&
                            !(max4 < 8.54930624023949352313e-148 && max4 != 0) &&
                            max1 <= 7.23700557733225980357e+75 &&
                            max4 <= 5.23742497263382350320e+151;
      if (!in_range) return false;
      const double eps = 3.04426660386257731823e-14 * ((max2 * max3) * std::max(max4, max1 * max1));
      if (det > eps) {
        sign = 1;
        return true;
      }
      if (det < -eps) {
        sign = -1;
        return true;
      }
      return false;
    }
  };

  Power_side_of_oriented_power_circle_2 power_side_of_oriented_power_circle_2_object() const {
    return {};
  }
};

}  // namespace granpipe::plugins
