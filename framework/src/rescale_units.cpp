#include "rescale_units.hpp"

namespace granpipe {

namespace {

void rescale_table(Table& t, const char* table, const io::UnitStyle& from, const io::UnitStyle& to,
                   io::Dimension (*dimension)(std::string_view), std::set<std::string>& kept) {
  for (Column& c : t.columns()) {
    if (c.dtype() != DType::kFloat64) continue;
    const io::Dimension d = dimension(c.name());
    if (d == io::Dimension::kNone) {
      kept.insert(std::string(table) + "." + c.name());
      continue;
    }
    const double k = io::unit_factor(from, to, d);
    for (double& v : c.values<double>()) v *= k;
  }
}

}  // namespace

Frame rescale_units(const Frame& f, const io::UnitStyle& from, const io::UnitStyle& to,
                    std::set<std::string>& kept) {
  using io::Dimension;
  Frame out = f;
  const double length = io::unit_factor(from, to, Dimension::kLength);
  const double rate = io::unit_factor(from, to, Dimension::kRate);
  out.info.time = f.info.time * io::unit_factor(from, to, Dimension::kTime);
  out.info.cell = Cell(f.info.dim, f.info.cell.h() * length, f.info.cell.origin() * length,
                       f.info.cell.periodic_flags());
  for (auto* L : {&out.info.cell_velocity_gradient, &out.info.mean_velocity_gradient})
    if (*L) **L *= rate;
  rescale_table(out.particles, "particles", from, to, io::particle_column_dimension, kept);
  if (out.contacts)
    rescale_table(*out.contacts, "contacts", from, to, io::contact_column_dimension, kept);
  return out;
}

}  // namespace granpipe
