// The unit styles a trajectory's numbers can be in: LAMMPS's names (`units real`, `si`, ...),
// each with its H5MD 1.1 unit strings and its factors to SI. A dump does not say its style
// (LAMMPS keeps it in the input script), so the user declares it; an H5MD file says it in
// /h5md/modules/units. `lj` is LAMMPS's reduced style, and granpipe's DEM's: its numbers have
// no physical unit, so they get no `unit` attribute and cannot be rescaled until a user
// declares what they stand for.
#pragma once

#include <string>
#include <string_view>

namespace granpipe::io {

/// The physical dimension of a stored quantity, as far as the unit styles go.
enum class Dimension {
  kNone,  ///< a count, an id, a dimensionless ratio, or a column granpipe does not know
  kLength,
  kTime,
  kMass,
  kVelocity,
  kForce,
  kTorque,  ///< also energy: LAMMPS gives both the same unit
  kRate,    ///< 1/time: angular velocity, velocity gradients
};
inline constexpr int kDimensions = 8;

struct UnitStyle {
  std::string_view name;  ///< as LAMMPS spells it after `units`
  bool reduced = false;   ///< lj: numbers without a unit
  /// H5MD 1.1 unit strings, by Dimension (empty: none).
  std::string_view h5md[kDimensions];
  /// One unit of the style in SI, by Dimension (1 for kNone and in reduced styles).
  double si[kDimensions];
};

/// The style named `name`, or nullptr.
const UnitStyle* find_unit_style(std::string_view name);
/// The style named `name`. @throws InputError "<what>: unknown unit style 'x' (one of ...)".
const UnitStyle& unit_style(std::string_view name, const std::string& what);
/// "lj, real, metal, si, cgs, micro, nano": for help texts and messages.
std::string unit_style_names();

/// The factor that takes a value in `from` to `to` (value_to = factor * value_from).
/// @pre neither style is reduced unless both are the same style.
double unit_factor(const UnitStyle& from, const UnitStyle& to, Dimension d);

/// The dimension of a standard particle or contact column (frame.hpp), or of the few extra
/// ones readers bring (torque, mass). Everything else is kNone.
Dimension particle_column_dimension(std::string_view column);
Dimension contact_column_dimension(std::string_view column);

}  // namespace granpipe::io
