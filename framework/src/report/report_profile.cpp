#include "report/report_profile.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "granpipe/error.hpp"
#include "report/number_text.hpp"
#include "yaml_checks.hpp"

namespace fs = std::filesystem;

namespace granpipe::report {

namespace {

struct Parser {
  YamlChecks c;

  ValueRef ref(const YAML::Node& n, const std::string& what) const {
    const std::string s = c.scalar(n, what);
    try {
      return parse_value_ref(s);
    } catch (const InputError& e) {
      c.fail(n, what + ": " + e.what());
    }
  }

  /// "first", "middle", "last", or a strain (a number).
  FrameChoice frame(const YAML::Node& n, const std::string& what) const {
    const std::string s = c.scalar(n, what);
    if (s == "first") return {FrameChoice::kFirst};
    if (s == "middle") return {FrameChoice::kMiddle};
    if (s == "last") return {FrameChoice::kLast};
    return {FrameChoice::kStrain, c.number(n, what + " (first, middle, last or a strain)")};
  }
  std::vector<FrameChoice> frames(const YAML::Node& n, const std::string& what) const {
    std::vector<FrameChoice> out;
    if (n.IsSequence())
      for (const auto& e : n) out.push_back(frame(e, what));
    else
      out.push_back(frame(n, what));
    return out;
  }

  Line line(const YAML::Node& n, const std::string& what) const {
    c.check_keys(n, what,
                 {"y", "x", "x_offset", "title", "where", "relative_to_first", "divide_by_first",
                  "mask", "heavy", "color"});
    Line l;
    if (!n["y"]) c.fail(n, what + ": missing required key 'y' (NODE.TABLE.COLUMN)");
    l.y = ref(n["y"], what + ".y");
    if (const auto x = n["x"]) {
      if (x.IsSequence())
        for (const auto& e : x) l.x.push_back(c.scalar(e, what + ".x"));
      else
        l.x.push_back(c.scalar(x, what + ".x"));
      if (l.x.size() > 2) c.fail(x, what + ".x: one column, or two (their midpoint)");
    }
    if (n["x_offset"]) l.x_offset = c.number(n["x_offset"], what + ".x_offset");
    if (n["title"]) l.title = c.scalar(n["title"], what + ".title");
    if (const auto w = n["where"]) {
      if (!w.IsMap()) c.fail(w, what + ".where must map a column to a value");
      for (const auto& kv : w)
        l.where.emplace_back(c.scalar(kv.first, what + ".where key"),
                             c.number(kv.second, what + ".where value"));
    }
    if (n["relative_to_first"])
      l.relative_to_first = c.flag(n["relative_to_first"], what + ".relative_to_first");
    if (n["divide_by_first"])
      l.divide_by_first = ref(n["divide_by_first"], what + ".divide_by_first");
    if (const auto m = n["mask"]) {
      c.check_keys(m, what + ".mask", {"of", "below", "times"});
      for (const char* k : {"of", "below", "times"})
        if (!m[k]) c.fail(m, what + ".mask: missing required key '" + k + "'");
      l.mask = Line::Mask{ref(m["of"], what + ".mask.of"), ref(m["times"], what + ".mask.times"),
                          c.number(m["below"], what + ".mask.below")};
    }
    if (n["heavy"]) l.heavy = c.flag(n["heavy"], what + ".heavy");
    if (n["color"]) l.color = c.scalar(n["color"], what + ".color");
    return l;
  }

  Panel panel(const YAML::Node& n, const std::string& what, bool in_figure) const {
    std::vector<std::string> keys = {"kind",  "at",    "title", "xlabel", "ylabel",
                                     "xtics", "lines", "value", "show",   "against"};
    if (in_figure)
      for (const char* k : {"name", "label", "caption", "size"}) keys.emplace_back(k);
    c.check_keys(n, what, keys);
    Panel p;
    if (!n["kind"]) c.fail(n, what + ": missing required key 'kind'");
    const std::string kind = c.scalar(n["kind"], what + ".kind");
    const std::vector<std::pair<std::string, PanelKind>> kinds = {
        {"series", PanelKind::kSeries},
        {"curve", PanelKind::kCurve},
        {"bars", PanelKind::kBars},
        {"histogram", PanelKind::kHistogram},
        {"particle_map", PanelKind::kParticleMap},
        {"cell_map", PanelKind::kCellMap}};
    bool known = false;
    for (const auto& [name, k] : kinds)
      if (name == kind) p.kind = k, known = true;
    if (!known)
      c.fail(n["kind"], what + ".kind: '" + kind +
                            "' is not one of series, curve, bars, histogram, particle_map, "
                            "cell_map");
    if (n["at"]) p.frames = frames(n["at"], what + ".at");
    if (p.frames.empty()) p.frames = {{FrameChoice::kLast}};
    if (n["title"]) p.title = c.scalar(n["title"], what + ".title");
    if (n["xlabel"]) p.xlabel = c.scalar(n["xlabel"], what + ".xlabel");
    if (n["ylabel"]) p.ylabel = c.scalar(n["ylabel"], what + ".ylabel");
    if (n["xtics"]) p.xtics = c.number(n["xtics"], what + ".xtics");
    if (n["against"]) {
      p.against = c.scalar(n["against"], what + ".against");
      if (p.against != "strain" && p.against != "step" && p.against != "time")
        c.fail(n["against"], what + ".against: strain, step or time");
    }
    if (const auto ls = n["lines"]) {
      if (!ls.IsSequence()) c.fail(ls, what + ".lines must be a list");
      for (std::size_t k = 0; k < ls.size(); ++k)
        p.lines.push_back(line(ls[k], what + ".lines[" + std::to_string(k) + "]"));
    }
    if (const auto v = n["value"]) {
      Line l;
      l.y = ref(v, what + ".value");
      p.lines.insert(p.lines.begin(), l);
    }
    if (n["show"]) p.show = ref(n["show"], what + ".show");
    if (p.lines.empty()) c.fail(n, what + ": give 'lines' (or 'value' for a map or histogram)");
    return p;
  }

  Plot figure(const YAML::Node& n, const std::string& what) const {
    if (!n.IsMap()) c.fail(n, what + " must be a mapping");
    if (!n["name"]) c.fail(n, what + ": missing required key 'name' (the file's stem)");
    Plot p;
    p.stem = c.scalar(n["name"], what + ".name");
    if (p.stem.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos)
      c.fail(n["name"], what + ".name: [a-z0-9_-]+ (it names the files)");
    p.label = n["label"] ? c.scalar(n["label"], what + ".label") : p.stem;
    if (n["caption"]) p.caption = c.scalar(n["caption"], what + ".caption");
    if (const auto s = n["size"]) {
      if (!s.IsSequence() || s.size() != 2) c.fail(s, what + ".size: [width, height] in pixels");
      p.width = static_cast<int>(c.integer(s[0], what + ".size"));
      p.height = static_cast<int>(c.integer(s[1], what + ".size"));
      if (p.width < 100 || p.height < 100 || p.width > 8000 || p.height > 8000)
        c.fail(s, what + ".size: each between 100 and 8000 pixels");
    }
    if (const auto ps = n["panels"]) {
      c.check_keys(n, what, {"name", "label", "caption", "size", "panels"});
      if (!ps.IsSequence() || ps.size() == 0) c.fail(ps, what + ".panels must be a non-empty list");
      for (std::size_t k = 0; k < ps.size(); ++k)
        p.panels.push_back(panel(ps[k], what + ".panels[" + std::to_string(k) + "]", false));
    } else {
      p.panels.push_back(panel(n, what, true));
    }
    return p;
  }

  ProfileNumber::At at(const YAML::Node& n, const std::string& what) const {
    const std::string s = c.scalar(n, what);
    if (s == "min") return {ProfileNumber::At::kMin, {}};
    if (s == "max") return {ProfileNumber::At::kMax, {}};
    return {ProfileNumber::At::kFrame, frame(n, what)};
  }

  ProfileNumber number(const YAML::Node& n, const std::string& what) const {
    c.check_keys(n, what, {"quantity", "theirs", "value", "at", "digits", "percent", "note"});
    for (const char* k : {"quantity", "theirs", "value", "at"})
      if (!n[k]) c.fail(n, what + ": missing required key '" + std::string(k) + "'");
    ProfileNumber r;
    r.quantity = c.scalar(n["quantity"], what + ".quantity");
    r.theirs = c.scalar(n["theirs"], what + ".theirs");
    r.value = ref(n["value"], what + ".value");
    const auto a = n["at"];
    if (a.IsSequence()) {
      for (const auto& e : a) r.at.push_back(at(e, what + ".at"));
      if (r.at.size() != 2) c.fail(a, what + ".at: one frame, or two (shown as a → b)");
    } else {
      r.at.push_back(at(a, what + ".at"));
    }
    if (n["digits"]) {
      r.digits = static_cast<int>(c.integer(n["digits"], what + ".digits"));
      if (r.digits < 1 || r.digits > 17) c.fail(n["digits"], what + ".digits: 1 to 17");
    }
    if (n["percent"]) r.percent = c.flag(n["percent"], what + ".percent");
    if (n["note"]) r.note = c.scalar(n["note"], what + ".note");
    return r;
  }
};

}  // namespace

ReportProfile load_profile(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw PipelineError(file.string() + ": cannot read the report profile");
  std::stringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::ParserException& e) {
    pipeline_error(file, {e.mark.line + 1, e.mark.column + 1}, "YAML syntax error: " + e.msg);
  }
  const Parser p{YamlChecks{file}};
  if (!root.IsMap()) pipeline_error(file, {1, 1}, "a report profile is a mapping");
  p.c.check_keys(
      root, "the profile",
      {"title", "text", "strain", "numbers", "numbers_text", "reference_sets", "figures"});
  ReportProfile r;
  r.file = file;
  if (!root["title"]) pipeline_error(file, {1, 1}, "missing required key 'title'");
  r.title = p.c.scalar(root["title"], "title");
  if (root["text"]) r.text = p.c.scalar(root["text"], "text");
  if (const auto s = root["strain"]) {
    p.c.check_keys(s, "strain", {"component", "negate", "label"});
    if (s["component"]) {
      const std::string comp = p.c.scalar(s["component"], "strain.component");
      const std::string axes[] = {"xx", "yy", "zz"};
      r.strain.component = -2;
      for (int k = 0; k < 3; ++k)
        if (comp == axes[k]) r.strain.component = k;
      if (r.strain.component == -2) p.c.fail(s["component"], "strain.component: xx, yy or zz");
    }
    if (s["negate"]) r.strain.negate = p.c.flag(s["negate"], "strain.negate");
    if (s["label"]) r.strain.label = p.c.scalar(s["label"], "strain.label");
  }
  if (root["numbers_text"]) r.numbers_text = p.c.scalar(root["numbers_text"], "numbers_text");
  if (const auto ns = root["numbers"]) {
    if (!ns.IsSequence()) p.c.fail(ns, "numbers must be a list");
    for (std::size_t k = 0; k < ns.size(); ++k)
      r.numbers.push_back(p.number(ns[k], "numbers[" + std::to_string(k) + "]"));
  }
  if (root["reference_sets"]) r.reference_sets = p.c.flag(root["reference_sets"], "reference_sets");
  if (const auto fs_ = root["figures"]) {
    if (!fs_.IsSequence()) p.c.fail(fs_, "figures must be a list");
    for (std::size_t k = 0; k < fs_.size(); ++k) {
      r.figures.push_back(p.figure(fs_[k], "figures[" + std::to_string(k) + "]"));
      for (std::size_t q = 0; q + 1 < r.figures.size(); ++q)
        if (r.figures[q].stem == r.figures.back().stem)
          p.c.fail(fs_[k]["name"], "figures[" + std::to_string(k) + "]: the name '" +
                                       r.figures.back().stem + "' is used twice");
    }
  }
  return r;
}

PlotContext profile_context(const ReportProfile& profile, const Dag& dag,
                            const ResultsFile& results, io::TrajectorySource& source) {
  return {dag, results, source, frame_strains(results, profile.strain), profile.strain.negate};
}

FigureSet write_profile_figures(const ReportProfile& profile, const Dag& dag,
                                const ResultsFile& results, io::TrajectorySource& source,
                                const fs::path& dir, const std::vector<std::string>& formats) {
  const PlotContext c = profile_context(profile, dag, results, source);
  FigureSet out;
  for (const Plot& plot : profile.figures) {
    Figure f;
    std::string why;
    if (render_plot(plot, c, dir, formats, f, why))
      out.drawn.push_back(std::move(f));
    else
      out.skipped.push_back(plot.label + ": " + why);
  }
  return out;
}

NumberText number_text(const ProfileNumber& n, const PlotContext& c) {
  NumberText out;
  std::string why;
  const std::vector<double> v = series_of(c, n.value, why);
  auto shown = [&](double x) {
    if (!std::isfinite(x)) return std::string("—");
    return n.percent ? significant(100 * x, n.digits) + "%" : significant(x, n.digits);
  };
  // A confidence interval beside the value (VALUE_lo, VALUE_hi: a measure's bootstrap) is
  // shown after it, "0.82 [0.79, 0.85]", at a chosen frame.
  ValueRef lo_ref = n.value, hi_ref = n.value;
  lo_ref.column += "_lo";
  hi_ref.column += "_hi";
  std::string unused;
  const std::vector<double> lo = series_of(c, lo_ref, unused), hi = series_of(c, hi_ref, unused);
  std::vector<std::string> values, frames;
  for (const auto& at : n.at) {
    double x = NAN;
    if (at.kind == ProfileNumber::At::kFrame) {
      const std::size_t k = frame_of(c, at.frame);
      if (k < v.size()) x = v[k];
      frames.push_back(frame_text(c, k));
      if (k < lo.size() && k < hi.size() && std::isfinite(x) && std::isfinite(lo[k]) &&
          std::isfinite(hi[k])) {
        values.push_back(shown(x) + " [" + shown(lo[k]) + ", " + shown(hi[k]) + "]");
        continue;
      }
    } else {
      for (double e : v)
        if (std::isfinite(e) &&
            (!std::isfinite(x) || (at.kind == ProfileNumber::At::kMin ? e < x : e > x)))
          x = e;
      frames.push_back(at.kind == ProfileNumber::At::kMin ? "the least of any frame"
                                                          : "the greatest of any frame");
    }
    values.push_back(shown(x));
  }
  out.ours = values.size() == 2 ? values[0] + " → " + values[1] : values[0];
  out.where =
      n.value.text() + ", " + (frames.size() == 2 ? frames[0] + " and " + frames[1] : frames[0]);
  if (v.empty()) out.where += " (" + why + ")";
  return out;
}

}  // namespace granpipe::report
