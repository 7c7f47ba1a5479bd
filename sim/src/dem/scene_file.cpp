#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>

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
  double positive(const YAML::Node& n, const std::string& what) const {
    const double v = get<double>(n, what, "a number");
    if (!(v > 0)) fail(n, what + " must be > 0 (got " + std::to_string(v) + ")");
    return v;
  }
  int axis(const YAML::Node& n, int dim) const {
    const std::string a = n.as<std::string>();
    static const std::map<std::string, int> axes = {{"xx", 0}, {"yy", 1}, {"zz", 2}};
    auto it = axes.find(a);
    if (it == axes.end() || it->second >= dim)
      fail(n, "unknown axis '" + a + "' (" + (dim == 2 ? "xx or yy" : "xx, yy or zz") + ")");
    return it->second;
  }
};

}  // namespace

Scene parse_scene_text(const std::string& text, const std::filesystem::path& file) {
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
         {"particles", "material", "time_step", "skin", "threads", "stages", "output"});
  if (const auto p = root["particles"]) {
    c.keys(p, "particles", {"count", "dimension", "diameter", "seed", "solid_fraction"});
    if (p["count"]) {
      s.particles = c.get<std::int64_t>(p["count"], "particles.count", "an integer");
      if (s.particles < 1) c.fail(p["count"], "particles.count must be >= 1");
    }
    if (p["dimension"]) {
      s.dimension = c.get<int>(p["dimension"], "particles.dimension", "2 or 3");
      if (s.dimension != 2 && s.dimension != 3)
        c.fail(p["dimension"], "particles.dimension must be 2 or 3");
    }
    if (const auto d = p["diameter"]) {
      c.keys(d, "particles.diameter", {"min", "max"});
      if (d["min"]) s.d_min = c.positive(d["min"], "particles.diameter.min");
      if (d["max"]) s.d_max = c.positive(d["max"], "particles.diameter.max");
      if (s.d_max < s.d_min) c.fail(d, "particles.diameter: max is below min");
    }
    if (p["seed"])
      s.seed = c.get<std::uint64_t>(p["seed"], "particles.seed", "a non-negative integer");
    if (p["solid_fraction"]) {
      s.solid_fraction = c.positive(p["solid_fraction"], "particles.solid_fraction");
      if (s.solid_fraction > 0.5)
        c.fail(p["solid_fraction"],
               "particles.solid_fraction is of the random sparse start: at most 0.5");
    }
  }
  if (const auto m = root["material"]) {
    c.keys(m, "material",
           {"kn", "kt", "friction", "normal_damping", "tangential_damping", "local_damping",
            "density"});
    auto& mat = s.material;
    mat.kn = 1e4;
    mat.kt = 1e4;
    if (m["kn"]) mat.kn = mat.kt = c.positive(m["kn"], "material.kn");
    if (m["kt"]) mat.kt = c.get<double>(m["kt"], "material.kt", "a number >= 0");
    if (m["friction"]) mat.mu = c.get<double>(m["friction"], "material.friction", "a number >= 0");
    if (m["normal_damping"])
      mat.gn = c.get<double>(m["normal_damping"], "material.normal_damping", "a damping ratio");
    if (m["tangential_damping"])
      mat.gt =
          c.get<double>(m["tangential_damping"], "material.tangential_damping", "a damping ratio");
    if (m["local_damping"]) {
      mat.local_damping =
          c.get<double>(m["local_damping"], "material.local_damping", "a number in [0, 1)");
      if (mat.local_damping < 0 || mat.local_damping >= 1)
        c.fail(m["local_damping"], "material.local_damping must be in [0, 1)");
    }
    if (m["density"]) mat.density = c.positive(m["density"], "material.density");
    if (mat.kt < 0 || mat.mu < 0 || mat.gn < 0 || mat.gt < 0)
      c.fail(m, "material: kt, friction and dampings must be >= 0");
  } else {
    s.material.kn = s.material.kt = 1e4;
  }
  if (root["time_step"]) {
    s.time_step = c.positive(root["time_step"], "time_step");
    if (s.time_step > 1)
      c.fail(root["time_step"], "time_step is a fraction of the critical step; " +
                                    std::to_string(s.time_step) +
                                    " is above it, and the integration would blow up");
  }
  if (root["skin"]) s.skin = c.positive(root["skin"], "skin");
  if (root["threads"]) {
    s.threads = static_cast<int>(c.get<std::int64_t>(root["threads"], "threads", "an integer"));
    if (s.threads < 1 || s.threads > 256) c.fail(root["threads"], "threads must be 1-256");
  }
  const auto st = root["stages"];
  if (!st || !st.IsSequence() || st.size() == 0)
    c.fail(st ? st : root, "stages: a list of at least one stage is needed");
  for (const auto& n : st) {
    c.keys(n, "stage",
           {"name", "type", "friction", "local_damping", "mean_stress", "tolerance", "unbalanced",
            "steps", "strain", "stress", "max_rate"});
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
    if (n["friction"]) g.friction = c.get<double>(n["friction"], "stage.friction", "a number >= 0");
    if (n["local_damping"]) {
      g.local_damping =
          c.get<double>(n["local_damping"], "stage.local_damping", "a number in [0, 1)");
      if (!(*g.local_damping >= 0 && *g.local_damping < 1))
        c.fail(n["local_damping"], "stage.local_damping must be in [0, 1)");
    }
    if (n["mean_stress"]) g.mean_stress = c.positive(n["mean_stress"], "stage.mean_stress");
    if (n["tolerance"]) g.tolerance = c.positive(n["tolerance"], "stage.tolerance");
    if (n["unbalanced"]) g.unbalanced = c.positive(n["unbalanced"], "stage.unbalanced");
    if (n["max_rate"]) g.max_rate = c.positive(n["max_rate"], "stage.max_rate");
    if (n["steps"]) {
      g.steps = c.get<std::int64_t>(n["steps"], "stage.steps", "an integer");
      if (g.steps < 1) c.fail(n["steps"], "stage.steps must be >= 1");
    }
    if (g.kind == Stage::Kind::kLoading) {
      if (!n["steps"]) c.fail(n, "stage '" + g.name + "': a loading stage needs steps");
      if (const auto e = n["strain"]) {
        if (!e.IsMap()) c.fail(e, "stage.strain maps axes (xx, yy, zz) to strains");
        for (const auto& kv : e) {
          const double v = c.get<double>(kv.second, "stage.strain", "a number");
          if (v <= -1) c.fail(kv.second, "stage.strain must be > -1");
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
            g.stress[a] = c.positive(kv.second, "stage.stress");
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
      s.thermo_every =
          static_cast<std::int64_t>(c.positive(o["thermo_every"], "output.thermo_every"));
    if (o["frames_every"])
      s.frames_every =
          static_cast<std::int64_t>(c.positive(o["frames_every"], "output.frames_every"));
    if (o["rate_interval"]) {
      s.rate_interval =
          c.get<std::int64_t>(o["rate_interval"], "output.rate_interval", "an integer >= 0");
      if (s.rate_interval < 0 || s.rate_interval >= s.frames_every)
        c.fail(o["rate_interval"], "output.rate_interval must be in [0, frames_every)");
    }
    if (o["checkpoint_every"]) {
      s.checkpoint_every =
          c.get<std::int64_t>(o["checkpoint_every"], "output.checkpoint_every", "an integer >= 0");
      if (s.checkpoint_every < 0)
        c.fail(o["checkpoint_every"], "output.checkpoint_every must be >= 0 (0: none)");
    }
  }
  return s;
}

Scene parse_scene_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileIOError(file.string(), "cannot read the scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene_text(ss.str(), file);
}

}  // namespace granpipe::sim::dem
