#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "granpipe/error.hpp"
#include "granpipe_sim/dem/scene.hpp"

namespace granpipe::sim::dem {

namespace {

struct Ctx {
  std::filesystem::path file;
  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const {
    const auto m = n.Mark();
    throw InputError(file.string() + ":" + std::to_string(m.line + 1) + ":" +
                     std::to_string(m.column + 1) + ": " + what);
  }
  void keys(const YAML::Node& n, const std::string& what,
            const std::set<std::string>& known) const {
    if (!n.IsMap()) fail(n, what + " must be a mapping");
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(kv.first, "a key in " + what + " must be a scalar");
      const std::string k = kv.first.as<std::string>();
      if (!known.count(k)) {
        std::string list;
        for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
        fail(kv.first, what + ": unknown key '" + k + "' (known: " + list + ")");
      }
    }
  }
  template <class T>
  T get(const YAML::Node& n, const std::string& what, const char* expected) const {
    try {
      if (n.IsScalar()) return n.as<T>();
    } catch (const YAML::Exception&) {
    }
    fail(n, what + " must be " + expected);
  }
  /// A finite number in [lo, hi] ("(" / ")" with open_lo / open_hi): NaN and inf never pass,
  /// so no comparison downstream can be fooled by them.
  double number(const YAML::Node& n, const std::string& what, double lo, double hi,
                bool open_lo = false, bool open_hi = false) const {
    const double v = get<double>(n, what, "a number");
    const std::string range =
        std::string(open_lo ? "(" : "[") + text(lo) + ", " + text(hi) + (open_hi ? ")" : "]");
    if (!std::isfinite(v) || v < lo || v > hi || (open_lo && v == lo) || (open_hi && v == hi))
      fail(n, what + " must be a finite number in " + range + " (got " + text(v) + ")");
    return v;
  }
  double positive(const YAML::Node& n, const std::string& what, double hi = 1e300) const {
    return number(n, what, 0, hi, true);
  }
  std::int64_t integer(const YAML::Node& n, const std::string& what, std::int64_t lo,
                       std::int64_t hi) const {
    const auto v = get<std::int64_t>(n, what, "an integer");
    if (v < lo || v > hi)
      fail(n, what + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "] (got " + std::to_string(v) + ")");
    return v;
  }
  static std::string text(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }
  int axis(const YAML::Node& n, int dim) const {
    const std::string a = n.as<std::string>();
    static const std::map<std::string, int> axes = {{"xx", 0}, {"yy", 1}, {"zz", 2}};
    auto it = axes.find(a);
    if (it == axes.end() || it->second >= dim)
      fail(n, "unknown axis '" + a + "' (" + (dim == 2 ? "xx or yy" : "xx, yy or zz") + ")" +
                  (dim == 2 && a == "zz"
                       ? "; the scene is 2D (particles.dimension, 2 unless given, also for a "
                         "packing from a file): a 3D scene says particles: {dimension: 3}"
                       : ""));
    return it->second;
  }
};

// Bounds that keep every number physical and the arithmetic finite; each is far beyond what a
// DEM scene uses, so a value outside is a typo or a unit slip.
constexpr std::int64_t kMaxParticles = 2147483647;  // pairs hold particle indices as int32
constexpr std::int64_t kMaxSteps = 1'000'000'000'000;
constexpr double kMaxStiffness = 1e30;
constexpr double kMaxFriction = 100;
constexpr double kMaxDampingRatio = 100;
constexpr double kMaxSkin = 10;  // x mean diameter; the list's cost grows as (1 + skin)^D
constexpr double kMaxStrain = 100;
constexpr double kMaxStrainPerStep = 1e-2;

double local_damping(const Ctx& c, const YAML::Node& n, const std::string& where) {
  return c.number(n, where + ".local_damping", 0, 1, false, true);  // 1 stops every particle
}

}  // namespace

namespace {
/// The material: the linear model's keys, or Hertz-Mindlin's (`model: hertz`); a key of the
/// other model is refused rather than ignored.
void parse_material(const Ctx& c, const YAML::Node& m, Material& mat) {
  c.keys(m, "material",
         {"model", "kn", "kt", "friction", "normal_damping", "tangential_damping", "local_damping",
          "density", "min_mass", "youngs_modulus", "poisson_ratio", "restitution"});
  if (m["model"]) {
    const auto model = c.get<std::string>(m["model"], "material.model", "linear or hertz");
    if (model == "hertz")
      mat.model = ContactModel::kHertz;
    else if (model != "linear")
      c.fail(m["model"], "material.model must be linear or hertz (got '" + model + "')");
  }
  const bool hertz = mat.model == ContactModel::kHertz;
  for (const char* k :
       hertz ? std::vector<const char*>{"kn", "kt", "normal_damping"}
             : std::vector<const char*>{"youngs_modulus", "poisson_ratio", "restitution"})
    if (m[k])
      c.fail(m[k], std::string("material.") + k + " belongs to the " +
                       (hertz ? "linear model (material.model: linear)"
                              : "Hertz model (material.model: hertz)"));
  if (m["friction"]) mat.mu = c.number(m["friction"], "material.friction", 0, kMaxFriction);
  if (m["local_damping"]) mat.local_damping = local_damping(c, m["local_damping"], "material");
  if (m["density"]) mat.density = c.positive(m["density"], "material.density", 1e30);
  if (hertz) {
    if (!m["youngs_modulus"]) c.fail(m, "material: the Hertz model needs youngs_modulus (E)");
    mat.youngs_modulus = c.positive(m["youngs_modulus"], "material.youngs_modulus", kMaxStiffness);
    if (m["poisson_ratio"])
      mat.poisson_ratio = c.number(m["poisson_ratio"], "material.poisson_ratio", -1, 0.5, true);
    if (m["restitution"])
      mat.restitution = c.number(m["restitution"], "material.restitution", 0, 1, true);
    if (m["tangential_damping"])
      mat.hertz_tangential_damping =
          c.get<bool>(m["tangential_damping"], "material.tangential_damping (Hertz)",
                      "true or false (the tangential dashpot of the restitution, as LIGGGHTS's)");
    return;
  }
  mat.kn = 1e4;
  mat.kt = 1e4;
  if (m["kn"]) mat.kn = mat.kt = c.positive(m["kn"], "material.kn", kMaxStiffness);
  if (m["kt"]) mat.kt = c.number(m["kt"], "material.kt", 0, kMaxStiffness);
  if (m["normal_damping"])
    mat.gn = c.number(m["normal_damping"], "material.normal_damping", 0, kMaxDampingRatio);
  if (m["tangential_damping"])
    mat.gt = c.number(m["tangential_damping"], "material.tangential_damping", 0, kMaxDampingRatio);
}

Scene parse_scene_yaml(const std::string& text, const std::filesystem::path& file) {
  Ctx c{file};
  Scene s;
  s.file = file;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(file.string() + ":" + std::to_string(e.mark.line + 1) + ":" +
                     std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(file.string() + ":1:1: a scene is a mapping");
  c.keys(root, "the scene",
         {"particles", "initial", "material", "time_step", "skin", "threads", "stages", "output"});
  if (const auto in = root["initial"]) {
    c.keys(in, "initial", {"from", "frame", "format"});
    if (!in["from"]) c.fail(in, "initial: 'from' (the packing's file) is needed");
    InitialState init;
    init.from = c.get<std::string>(in["from"], "initial.from", "a path");
    if (init.from.empty()) c.fail(in["from"], "initial.from must be a path");
    if (init.from.is_relative()) init.from = file.parent_path() / init.from;
    if (in["frame"])
      init.frame = c.integer(in["frame"], "initial.frame (negative: from the end)", -kMaxParticles,
                             kMaxParticles);
    if (in["format"]) {
      init.format = c.get<std::string>(in["format"], "initial.format", "a format name");
      if (init.format != "auto" && init.format != "h5md" && init.format != "lammps" &&
          init.format != "liggghts" && init.format != "lammps_data")
        c.fail(in["format"],
               "initial.format must be auto, h5md, lammps, liggghts or lammps_data "
               "(got '" +
                   init.format + "')");
    }
    const auto m = in["from"].Mark();
    init.where =
        file.string() + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
    s.initial = std::move(init);
  }
  if (const auto p = root["particles"]) {
    if (s.initial)
      for (const char* k : {"count", "diameter", "seed", "solid_fraction"})
        if (p[k])
          c.fail(p[k], std::string("particles.") + k +
                           ": the particles come from initial.from (only particles.dimension "
                           "may be given, and must agree with the file)");
    c.keys(p, "particles", {"count", "dimension", "diameter", "seed", "solid_fraction"});
    if (p["count"]) {
      // The memory a count needs is checked against the machine before the run
      // (scene_memory.hpp); this bound only keeps the arithmetic far from overflow.
      s.particles = c.integer(p["count"], "particles.count", 1, kMaxParticles);
    }
    if (p["dimension"]) {
      s.dimension = c.get<int>(p["dimension"], "particles.dimension", "2 or 3");
      if (s.dimension != 2 && s.dimension != 3)
        c.fail(p["dimension"], "particles.dimension must be 2 or 3");
      s.dimension_given = true;
    }
    if (const auto d = p["diameter"]) {
      c.keys(d, "particles.diameter", {"min", "max"});
      if (d["min"]) s.d_min = c.positive(d["min"], "particles.diameter.min", 1e6);
      if (d["max"]) s.d_max = c.positive(d["max"], "particles.diameter.max", 1e6);
      if (s.d_max < s.d_min) c.fail(d, "particles.diameter: max is below min");
      if (s.d_max > 100 * s.d_min)
        c.fail(d,
               "particles.diameter: max is over 100 times min (the neighbour grid of the "
               "largest would hold thousands of the smallest)");
    }
    if (p["seed"])
      s.seed = c.get<std::uint64_t>(p["seed"], "particles.seed", "a non-negative integer");
    if (p["solid_fraction"]) {
      // Of the random sparse start: random sequential placement jams well below 0.5.
      s.solid_fraction = c.positive(p["solid_fraction"], "particles.solid_fraction", 0.5);
    }
  }
  if (const auto m = root["material"]) {
    parse_material(c, m, s.material);
    if (m["min_mass"]) {
      // Density scaling of the light particles, which set the critical step. Hertz's step is
      // the Rayleigh time of the smallest radius, which masses do not change.
      if (s.material.model == ContactModel::kHertz)
        c.fail(m["min_mass"],
               "material.min_mass: the Hertz model's step is the Rayleigh time of the smallest "
               "radius, which a particle's mass does not set");
      s.min_mass = c.positive(m["min_mass"], "material.min_mass (x the mean particle mass)", 100);
    }
  } else
    s.material.kn = s.material.kt = 1e4;
  if (root["time_step"]) {
    // A fraction of the critical step: above it the integration blows up.
    s.time_step = c.positive(root["time_step"], "time_step (a fraction of the critical step)", 1);
  }
  if (root["skin"]) s.skin = c.positive(root["skin"], "skin (x mean diameter)", kMaxSkin);
  if (root["threads"]) {
    s.threads = static_cast<int>(c.integer(root["threads"], "threads", 1, 256));
    s.threads_given = true;
  }
  // Each quasi-static stage's relax_every, checked against the output's intervals at the end.
  std::vector<std::pair<std::size_t, YAML::Node>> relax_nodes;
  const auto st = root["stages"];
  if (!st || !st.IsSequence() || st.size() == 0)
    c.fail(st ? st : root, "stages: a list of at least one stage is needed");
  for (const auto& n : st) {
    c.keys(n, "stage",
           {"name", "type", "friction", "local_damping", "normal_damping", "mean_stress",
            "tolerance", "unbalanced", "steps", "strain", "stress", "max_rate", "relaxation",
            "fire_max_step", "relax_every", "relax_limit"});
    Stage g;
    g.name = n["name"] ? c.get<std::string>(n["name"], "stage.name", "a string")
                       : "stage" + std::to_string(s.stages.size());
    const std::string type =
        n["type"] ? c.get<std::string>(n["type"], "stage.type", "compaction or loading")
                  : "loading";
    if (type == "compaction")
      g.kind = Stage::Kind::kCompaction;
    else if (type != "loading")
      c.fail(n["type"], "stage.type must be compaction or loading (got '" + type + "')");
    if (n["friction"]) g.friction = c.number(n["friction"], "stage.friction", 0, kMaxFriction);
    if (n["local_damping"]) g.local_damping = local_damping(c, n["local_damping"], "stage");
    if (n["normal_damping"]) {
      if (s.material.model == ContactModel::kHertz)
        c.fail(n["normal_damping"],
               "stage.normal_damping is the linear model's (Hertz's dashpots come from "
               "material.restitution)");
      g.normal_damping = c.number(n["normal_damping"], "stage.normal_damping", 0, kMaxDampingRatio);
    }
    // Stresses are x kn: 0.1 kn already means overlaps of a tenth of a diameter.
    if (n["mean_stress"]) g.mean_stress = c.positive(n["mean_stress"], "stage.mean_stress", 0.1);
    if (n["tolerance"]) g.tolerance = c.positive(n["tolerance"], "stage.tolerance", 1);
    if (n["unbalanced"]) g.unbalanced = c.positive(n["unbalanced"], "stage.unbalanced", 1);
    if (n["max_rate"]) g.max_rate = c.positive(n["max_rate"], "stage.max_rate");
    if (n["relaxation"]) {
      const auto r = c.get<std::string>(n["relaxation"], "stage.relaxation", "damping or fire");
      if (r == "fire")
        g.relaxation = Stage::Relaxation::kFire;
      else if (r != "damping")
        c.fail(n["relaxation"], "stage.relaxation must be damping or fire (got '" + r + "')");
      if (g.relaxation == Stage::Relaxation::kFire && n["local_damping"])
        c.fail(n["local_damping"], "stage.local_damping: FIRE relaxes without local damping");
    }
    if (n["fire_max_step"]) {
      // A fraction of the critical step, as time_step; above 1 leapfrog is unstable.
      g.fire_max_step =
          c.number(n["fire_max_step"], "stage.fire_max_step (x the critical step)", 0, 1, true);
      if (g.relaxation != Stage::Relaxation::kFire)
        c.fail(n["fire_max_step"], "stage.fire_max_step needs relaxation: fire");
    }
    if (n["steps"]) g.steps = c.integer(n["steps"], "stage.steps", 1, kMaxSteps);
    if (n["relax_every"]) {
      if (g.kind != Stage::Kind::kLoading)
        c.fail(n["relax_every"],
               "stage.relax_every is a loading stage's (a compaction relaxes "
               "until its targets are met)");
      g.relax_every =
          c.integer(n["relax_every"], "stage.relax_every (loading steps)", 1, kMaxSteps);
      relax_nodes.push_back({s.stages.size(), n["relax_every"]});
    }
    if (n["relax_limit"])
      g.relax_limit = c.integer(n["relax_limit"], "stage.relax_limit (steps)", 1, kMaxSteps);
    // A dynamic loading never comes to rest: the keys of resting are a compaction's or a
    // quasi-static loading's.
    if (g.kind == Stage::Kind::kLoading && g.relax_every == 0)
      for (const char* k : {"relaxation", "unbalanced", "tolerance", "relax_limit"})
        if (n[k])
          c.fail(n[k], std::string("stage.") + k +
                           " is a compaction's, or a quasi-static loading's (with relax_every)");
    if (g.kind == Stage::Kind::kLoading) {
      if (!n["steps"]) c.fail(n, "stage '" + g.name + "': a loading stage needs steps");
      if (const auto e = n["strain"]) {
        if (!e.IsMap()) c.fail(e, "stage.strain maps axes (xx, yy, zz) to strains");
        for (const auto& kv : e) {
          const double v = c.number(kv.second, "stage.strain", -1, kMaxStrain, true);
          // The cell moves by the strain per step times its size, which the neighbour list's
          // skin must absorb; beyond ~1e-2 a step the list is rebuilt each step and still
          // misses contacts (-0.9 in 20 steps hung in the neighbour build).
          const double per_step = std::abs(std::log1p(v)) / static_cast<double>(g.steps);
          if (per_step > kMaxStrainPerStep)
            c.fail(kv.second, "stage.strain " + Ctx::text(v) + " in " + std::to_string(g.steps) +
                                  " steps is " + Ctx::text(per_step) +
                                  " of (log) strain a step; at most " +
                                  Ctx::text(kMaxStrainPerStep) + ": give the stage more steps");
          g.strain[c.axis(kv.first, s.dimension)] = v;
        }
      }
      if (const auto e = n["stress"]) {
        if (!e.IsMap())
          c.fail(e, "stage.stress maps axes (xx, yy, zz) to targets (x kn) or 'initial'");
        for (const auto& kv : e) {
          const int a = c.axis(kv.first, s.dimension);
          if (g.strain.count(a)) c.fail(kv.first, "axis both strain- and stress-controlled");
          if (kv.second.IsScalar() && kv.second.as<std::string>() == "initial")
            g.stress[a] = std::nullopt;
          else
            g.stress[a] = c.positive(kv.second, "stage.stress", 0.1);
        }
      }
    }
    s.stages.push_back(g);
  }
  if (const auto o = root["output"]) {
    c.keys(o, "output",
           {"trajectory", "thermo", "thermo_every", "frames_every", "rate_interval",
            "checkpoint_every"});
    if (o["trajectory"])
      s.trajectory = c.get<std::string>(o["trajectory"], "output.trajectory", "a path");
    if (o["thermo"]) s.thermo = c.get<std::string>(o["thermo"], "output.thermo", "a path");
    if (o["thermo_every"])
      s.thermo_every = c.integer(o["thermo_every"], "output.thermo_every", 1, kMaxSteps);
    if (o["frames_every"])
      s.frames_every = c.integer(o["frames_every"], "output.frames_every", 1, kMaxSteps);
    if (o["rate_interval"]) {
      s.rate_interval =
          c.get<std::int64_t>(o["rate_interval"], "output.rate_interval", "an integer >= 0");
      if (s.rate_interval < 0 || s.rate_interval >= s.frames_every)
        c.fail(o["rate_interval"], "output.rate_interval must be in [0, frames_every)");
    }
    if (o["checkpoint_every"])
      s.checkpoint_every =
          c.integer(o["checkpoint_every"], "output.checkpoint_every (0: none)", 0, kMaxSteps);
  }
  // A quasi-static loading takes its frames and their pairs at rest: at the ends of increments.
  for (const auto& [k, node] : relax_nodes) {
    const Stage& g = s.stages[k];
    const std::int64_t r = g.relax_every;
    if (g.steps % r != 0 || s.frames_every % r != 0 || s.rate_interval % r != 0)
      c.fail(node, "stage.relax_every " + std::to_string(r) + " must divide the stage's steps (" +
                       std::to_string(g.steps) + "), output.frames_every (" +
                       std::to_string(s.frames_every) + ") and output.rate_interval (" +
                       std::to_string(s.rate_interval) +
                       "): frames and rate pairs are taken at rest, at the ends of increments");
  }
  return s;
}
}  // namespace

Scene parse_scene_text(const std::string& text, const std::filesystem::path& file) {
  // A YAML shape the checks did not foresee surfaces as yaml-cpp's exception: it becomes the
  // scene error it is, with its place.
  try {
    return parse_scene_yaml(text, file);
  } catch (const YAML::Exception& e) {
    throw InputError(file.string() + ":" + std::to_string(e.mark.line + 1) + ":" +
                     std::to_string(e.mark.column + 1) + ": unexpected YAML: " + e.msg);
  }
}

Scene parse_scene_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileIOError(file.string(), "cannot read the scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene_text(ss.str(), file);
}

}  // namespace granpipe::sim::dem
