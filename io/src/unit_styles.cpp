#include "granpipe_io/unit_styles.hpp"

#include "granpipe/error.hpp"

namespace granpipe::io {

namespace {

// LAMMPS's `units` page gives each style's units; the SI values use the 2019 exact constants.
constexpr double kAvogadro = 6.02214076e23;
constexpr double kKcal = 4184.0;                   // J (thermochemical calorie, as LAMMPS)
constexpr double kElectronVolt = 1.602176634e-19;  // J
constexpr double kGramPerMole = 1e-3 / kAvogadro;  // kg

// Order of each row: none, length, time, mass, velocity, force, torque, rate.
constexpr UnitStyle kStyles[] = {
    {"lj", true, {}, {1, 1, 1, 1, 1, 1, 1, 1}},
    {"real",
     false,
     {"", "Angstrom", "fs", "g mol-1", "Angstrom fs-1", "kcal mol-1 Angstrom-1", "kcal mol-1",
      "fs-1"},
     {1, 1e-10, 1e-15, kGramPerMole, 1e5, kKcal / kAvogadro / 1e-10, kKcal / kAvogadro, 1e15}},
    {"metal",
     false,
     {"", "Angstrom", "ps", "g mol-1", "Angstrom ps-1", "eV Angstrom-1", "eV", "ps-1"},
     {1, 1e-10, 1e-12, kGramPerMole, 1e2, kElectronVolt / 1e-10, kElectronVolt, 1e12}},
    {"si", false, {"", "m", "s", "kg", "m s-1", "N", "N m", "s-1"}, {1, 1, 1, 1, 1, 1, 1, 1}},
    {"cgs",
     false,
     {"", "cm", "s", "g", "cm s-1", "dyn", "dyn cm", "s-1"},
     {1, 1e-2, 1, 1e-3, 1e-2, 1e-5, 1e-7, 1}},
    // micro: picograms, micrometres, microseconds (H5MD strings are ASCII: u for the micro).
    {"micro",
     false,
     {"", "um", "us", "pg", "um us-1", "pg um us-2", "pg um2 us-2", "us-1"},
     {1, 1e-6, 1e-6, 1e-15, 1, 1e-9, 1e-15, 1e6}},
    // nano: attograms, nanometres, nanoseconds.
    {"nano",
     false,
     {"", "nm", "ns", "ag", "nm ns-1", "ag nm ns-2", "ag nm2 ns-2", "ns-1"},
     {1, 1e-9, 1e-9, 1e-21, 1, 1e-12, 1e-21, 1e9}},
};

}  // namespace

const UnitStyle* find_unit_style(std::string_view name) {
  for (const UnitStyle& s : kStyles)
    if (s.name == name) return &s;
  return nullptr;
}

std::string unit_style_names() {
  std::string out;
  for (const UnitStyle& s : kStyles) out += (out.empty() ? "" : ", ") + std::string(s.name);
  return out;
}

const UnitStyle& unit_style(std::string_view name, const std::string& what) {
  if (const UnitStyle* s = find_unit_style(name)) return *s;
  throw InputError(what + ": unknown unit style '" + std::string(name) + "' (one of " +
                   unit_style_names() + ", as LAMMPS names them)");
}

double unit_factor(const UnitStyle& from, const UnitStyle& to, Dimension d) {
  const auto k = static_cast<int>(d);
  return from.si[k] / to.si[k];
}

Dimension particle_column_dimension(std::string_view c) {
  if (c == "position" || c == "radius") return Dimension::kLength;
  if (c == "velocity") return Dimension::kVelocity;
  if (c == "force") return Dimension::kForce;
  if (c == "angular_velocity") return Dimension::kRate;
  if (c == "torque") return Dimension::kTorque;
  if (c == "mass") return Dimension::kMass;
  return Dimension::kNone;
}

Dimension contact_column_dimension(std::string_view c) {
  if (c == "point") return Dimension::kLength;
  if (c == "force") return Dimension::kForce;
  if (c == "torque") return Dimension::kTorque;
  return Dimension::kNone;
}

}  // namespace granpipe::io
