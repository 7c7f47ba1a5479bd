// Bitwise equality for the DEM tests that compare a vectorised loop with its reference.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstring>

namespace granpipe::sim::dem::test {

/// Bitwise equal, or both NaN (a NaN's payload may come from either operand of a vector
/// operation).
inline bool same(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Every coefficient the same (above).
template <class Derived>
bool same(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  for (Eigen::Index k = 0; k < a.size(); ++k)
    if (!same(a.coeff(k), b.coeff(k))) return false;
  return true;
}

}  // namespace granpipe::sim::dem::test
