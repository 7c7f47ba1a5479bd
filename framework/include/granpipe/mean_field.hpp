// The mean field L-bar as a table, so that it is an input like any other. The host offers
// the frame table `mean_field` (the source's estimate, FrameInfo::mean_velocity_gradient:
// the deforming cell's hdot h^-1, or the fit to the velocities); rotation, discrete_metric
// and cell_gradient declare an input port `mean_field` that defaults to it. The DAG thus
// shows the dependency, and a pipeline may wire another estimate instead: any frame table
// with a tensor column `L`, e.g. `inputs: {mean_field: my_fit.scalars}`.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>

#include "granpipe/frame.hpp"
#include "granpipe/schema.hpp"
#include "granpipe/table.hpp"

namespace granpipe {

inline constexpr const char* kMeanFieldTable = "mean_field";

/// The input port the measures that need L-bar declare (its column `L`, a tensor).
inline TableSpec mean_field_port() {
  return {kMeanFieldTable,
          RowKind::kFrame,
          {{"L", DType::kFloat64, Shape::kTensor, "1/time",
            "L-bar (row p, column q: dv_p/dx_q); NaN when unknown"}},
          "the mean field L-bar: by default the source's estimate (frame.mean_field)"};
}

/// The host's frame table `mean_field`: L (NaN when the source knows none) and where it came
/// from (`source`: 0 unknown, 1 the cell, 2 the fit).
inline Table mean_field_table(const FrameInfo& f) {
  FrameRow row(f.dim);
  const int d = f.dim;
  Eigen::MatrixXd L = Eigen::MatrixXd::Constant(d, d, std::nan(""));
  if (f.mean_velocity_gradient) L = f.mean_velocity_gradient->topLeftCorner(d, d);
  row.add("L", L).add("source", static_cast<double>(f.mean_field));
  return row.take();
}

/// L-bar from the first row of such a table (any frame table with a tensor column `L`), in
/// the top-left D x D block of a 3 x 3 matrix; nullopt when a component is not finite.
inline std::optional<Eigen::Matrix3d> mean_field_from(const Table& t, int dim) {
  const Column* c = t.find("L");
  if (!c || t.rows() < 1 || c->components() != dim * dim) return std::nullopt;
  const auto v = c->values<double>();
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  for (int p = 0; p < dim; ++p)
    for (int q = 0; q < dim; ++q) {
      const double x = v[static_cast<std::size_t>(p * dim + q)];
      if (!std::isfinite(x)) return std::nullopt;
      L(p, q) = x;
    }
  return L;
}

}  // namespace granpipe
