#include "source_factory.hpp"

#include "granpipe_io/finite_difference_source.hpp"
#include "granpipe_io/lammps_source.hpp"
#include "granpipe_io/open_source.hpp"
#include "plugin_loader.hpp"  // nearest_name

namespace granpipe {

namespace {

std::vector<std::string> strings(const YAML::Node& n, const PipelineSpec& spec, const std::string& what) {
  std::vector<std::string> out;
  if (n.IsScalar()) out.push_back(n.as<std::string>());
  else if (n.IsSequence())
    for (const auto& e : n) {
      if (!e.IsScalar()) pipeline_error(spec.file, mark_of(e), what + ": each entry must be a string");
      out.push_back(e.as<std::string>());
    }
  else pipeline_error(spec.file, mark_of(n), what + " must be a string or a list of strings");
  return out;
}

template <class T>
T scalar(const YAML::Node& n, const PipelineSpec& spec, const std::string& what, const char* expected) {
  try {
    if (n.IsScalar()) return n.as<T>();
  } catch (const YAML::Exception&) {
  }
  pipeline_error(spec.file, mark_of(n), what + " must be " + expected);
}

/// source.rate_geometry: start (the default) or mid, with rates: finite_difference only.
std::string rate_geometry(const PipelineSpec& spec, const std::string& rates) {
  const YAML::Node& s = spec.source.raw;
  if (!s["rate_geometry"]) return "start";
  const std::string g =
      scalar<std::string>(s["rate_geometry"], spec, "source.rate_geometry", "start or mid");
  if (g != "start" && g != "mid")
    pipeline_error(spec.file, mark_of(s["rate_geometry"]),
                   "source.rate_geometry must be start or mid (got '" + g + "')");
  if (rates != "finite_difference")
    pipeline_error(spec.file, mark_of(s["rate_geometry"]),
                   "source.rate_geometry applies to rates: finite_difference only");
  return g;
}

io::LammpsSourceOptions lammps_options(const PipelineSpec& spec) {
  const YAML::Node& s = spec.source.raw;
  io::LammpsSourceOptions o;
  o.format = spec.source.format;
  o.base_dir = spec.file.has_parent_path() ? spec.file.parent_path().string() : ".";
  o.atoms = strings(s["atoms"], spec, "source.atoms");
  if (s["contacts"]) o.contacts = strings(s["contacts"], spec, "source.contacts");
  if (s["dimension"]) {
    o.dimension = scalar<int>(s["dimension"], spec, "source.dimension", "2 or 3");
    if (o.dimension != 2 && o.dimension != 3) pipeline_error(spec.file, mark_of(s["dimension"]), "source.dimension must be 2 or 3");
  }
  if (s["timestep"]) {
    o.timestep = scalar<double>(s["timestep"], spec, "source.timestep", "a positive number (time per step)");
    if (!(o.timestep > 0)) pipeline_error(spec.file, mark_of(s["timestep"]), "source.timestep must be > 0");
  }
  if (s["velocity"]) {
    o.velocity = scalar<std::string>(s["velocity"], spec, "source.velocity", "total or peculiar");
    if (o.velocity != "total" && o.velocity != "peculiar")
      pipeline_error(spec.file, mark_of(s["velocity"]), "source.velocity must be total or peculiar (got '" + o.velocity + "')");
  }
  if (s["rates"]) {
    o.rates = scalar<std::string>(s["rates"], spec, "source.rates", "velocity or finite_difference");
    if (o.rates != "velocity" && o.rates != "finite_difference")
      pipeline_error(spec.file, mark_of(s["rates"]), "source.rates must be velocity or finite_difference (got '" + o.rates + "')");
  }
  if (s["rate_interval"]) {
    o.rate_interval = scalar<std::int64_t>(s["rate_interval"], spec, "source.rate_interval", "a positive number of steps");
    if (o.rate_interval <= 0) pipeline_error(spec.file, mark_of(s["rate_interval"]), "source.rate_interval must be a positive number of steps");
    if (!s["rates"] || o.rates != "finite_difference")
      pipeline_error(spec.file, mark_of(s["rate_interval"]), "source.rate_interval applies to rates: finite_difference only");
  }
  if (s["contact_tolerance"]) {
    o.contact_tolerance = scalar<double>(s["contact_tolerance"], spec, "source.contact_tolerance", "a number >= 0");
    if (!(o.contact_tolerance >= 0)) pipeline_error(spec.file, mark_of(s["contact_tolerance"]), "source.contact_tolerance must be >= 0");
  }
  o.rate_geometry = rate_geometry(spec, o.rates);
  if (s["repeated_steps"]) {
    o.repeated_steps = scalar<std::string>(s["repeated_steps"], spec, "source.repeated_steps",
                                           "refuse or keep_later");
    if (o.repeated_steps != "refuse" && o.repeated_steps != "keep_later")
      pipeline_error(
          spec.file, mark_of(s["repeated_steps"]),
          "source.repeated_steps must be refuse or keep_later (got '" + o.repeated_steps + "')");
  }
  if (s["detect_contacts"]) o.detect_contacts = scalar<bool>(s["detect_contacts"], spec, "source.detect_contacts", "true or false");
  if (const YAML::Node cols = s["columns"]) {
    if (!cols.IsMap()) pipeline_error(spec.file, mark_of(cols), "source.columns must map granpipe names to dump columns");
    for (const auto& kv : cols) {
      const std::string key = kv.first.as<std::string>();
      static const std::vector<std::string> known = {"id", "radius", "position", "velocity", "angular_velocity", "force", "image", "torque"};
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        const std::string near = nearest_name(key, known);
        pipeline_error(spec.file, mark_of(kv.first), "source.columns: unknown granpipe column '" + key + "'" +
                                                         (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      }
      o.columns[key] = strings(kv.second, spec, "source.columns." + key);
    }
  }
  if (const YAML::Node kw = s["contact_keywords"]) {
    if (s["contact_columns"]) pipeline_error(spec.file, mark_of(kw), "source: give contact_keywords (LIGGGHTS pair/gran/local) or contact_columns, not both");
    o.contact_keywords = strings(kw, spec, "source.contact_keywords");
    try {
      std::size_t n = 0;
      io::liggghts_contact_columns(o.contact_keywords, "c", n);
    } catch (const InputError& e) {
      pipeline_error(spec.file, mark_of(kw), e.what());
    }
  }
  if (const YAML::Node cc = s["contact_columns"]) {
    if (!cc.IsMap()) pipeline_error(spec.file, mark_of(cc), "source.contact_columns must be a mapping");
    for (const auto& kv : cc) {
      const std::string key = kv.first.as<std::string>();
      static const std::vector<std::string> known = {"id1", "id2", "force", "force_on", "point", "overlap"};
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        const std::string near = nearest_name(key, known);
        pipeline_error(spec.file, mark_of(kv.first), "source.contact_columns: unknown key '" + key + "'" +
                                                         (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      }
    }
    o.has_contact_columns = true;
    auto& c = o.contact_columns;
    if (!cc["id1"] || !cc["id2"]) pipeline_error(spec.file, mark_of(cc), "source.contact_columns needs id1 and id2");
    c.id1 = scalar<std::string>(cc["id1"], spec, "contact_columns.id1", "a dump column name");
    c.id2 = scalar<std::string>(cc["id2"], spec, "contact_columns.id2", "a dump column name");
    if (cc["force"]) c.force = strings(cc["force"], spec, "contact_columns.force");
    if (cc["point"]) c.point = strings(cc["point"], spec, "contact_columns.point");
    if (cc["overlap"]) c.overlap = scalar<std::string>(cc["overlap"], spec, "contact_columns.overlap", "a dump column");
    if (cc["force_on"]) {
      c.force_on = scalar<std::string>(cc["force_on"], spec, "contact_columns.force_on", "id1 or id2");
      if (c.force_on != "id1" && c.force_on != "id2")
        pipeline_error(spec.file, mark_of(cc["force_on"]), "contact_columns.force_on must be id1 or id2 (got '" + c.force_on + "')");
    }
  }
  return o;
}

}  // namespace

std::unique_ptr<io::TrajectorySource> open_pipeline_source(const PipelineSpec& spec) {
  if (spec.source.format == "lammps" || spec.source.format == "liggghts") return io::open_lammps(lammps_options(spec));
  auto source = io::open_source(spec.source.format, spec.source.path);
  const YAML::Node& s = spec.source.raw;
  std::string rates = "velocity";
  if (s["rates"]) {
    rates = scalar<std::string>(s["rates"], spec, "source.rates", "velocity or finite_difference");
    if (rates != "velocity" && rates != "finite_difference")
      pipeline_error(spec.file, mark_of(s["rates"]), "source.rates must be velocity or finite_difference (got '" + rates + "')");
  }
  std::int64_t interval = 100;
  if (s["rate_interval"]) {
    interval = scalar<std::int64_t>(s["rate_interval"], spec, "source.rate_interval", "a positive number of steps");
    if (interval <= 0) pipeline_error(spec.file, mark_of(s["rate_interval"]), "source.rate_interval must be a positive number of steps");
    if (rates != "finite_difference")
      pipeline_error(spec.file, mark_of(s["rate_interval"]), "source.rate_interval applies to rates: finite_difference only");
  }
  const std::string geometry = rate_geometry(spec, rates);
  if (rates == "finite_difference") {
    try {
      return std::make_unique<io::FiniteDifferenceSource>(std::move(source), interval,
                                                          geometry == "mid");
    } catch (const InputError& e) {
      pipeline_error(spec.file, mark_of(s["rates"]), e.what());
    }
  }
  return source;
}

}  // namespace granpipe
