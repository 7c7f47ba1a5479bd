// Declarations that many measures share: the standard particle columns, the particle graph
// port (coordination.graph), the attached-set port (coordination.particles), and calling a
// dimension-templated compute for a frame's dimension.
#pragma once

#include <string>
#include <type_traits>
#include <utility>

#include "granpipe/schema.hpp"

namespace granpipe::ports {

inline ColumnSpec position(bool required = true) {
  return {"position", DType::kFloat64, Shape::kVector, "length", "particle centre", required};
}
inline ColumnSpec velocity(bool required = true) {
  return {"velocity",
          DType::kFloat64,
          Shape::kVector,
          "length/time",
          "total velocity (the mean field's affine part included)",
          required};
}
inline ColumnSpec radius() {
  return {"radius", DType::kFloat64, Shape::kScalar, "length", "particle radius"};
}

/// The attached particle graph as coordination's `graph` output gives it: edges sorted by
/// src, with `shift` the image of dst; `contact` only when asked for.
inline TableSpec graph(bool with_contact = false) {
  TableSpec t{"graph",
              RowKind::kEdge,
              {{"src", DType::kInt64, Shape::kScalar, "", "particle row"},
               {"dst", DType::kInt64, Shape::kScalar, "", "particle row"},
               {"shift", DType::kInt32, Shape::kVector, "", "periodic image of dst"}},
              "the attached particle graph (coordination.graph)"};
  if (with_contact)
    t.columns.push_back({"contact", DType::kInt64, Shape::kScalar, "", "row in the contacts"});
  return t;
}

/// The optional `coordination` port: coordination.particles, whose `attached` column picks
/// the load-bearing particles; `without` says what the measure does when it is not wired.
inline TableSpec attached(const std::string& without) {
  return {"coordination",
          RowKind::kParticle,
          {{"attached", DType::kUInt8, Shape::kScalar, "", "1 on the load-bearing graph"}},
          "coordination.particles: " + without,
          true};
}

}  // namespace granpipe::ports

namespace granpipe {

/// Calls f(std::integral_constant<int, 2>{}) in 2D, else with 3: a measure written with the
/// dimension as a template parameter pays nothing in 2D for 3D.
template <class F>
decltype(auto) with_dimension(int dim, F&& f) {
  if (dim == 2) return std::forward<F>(f)(std::integral_constant<int, 2>{});
  return std::forward<F>(f)(std::integral_constant<int, 3>{});
}

}  // namespace granpipe
