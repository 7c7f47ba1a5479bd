#include "report/plot_render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "component_names.hpp"
#include "granpipe/error.hpp"
#include "report/gnuplot.hpp"
#include "report/polygons.hpp"
#include "report/snapshot.hpp"

namespace fs = std::filesystem;

namespace granpipe::report {

std::string ValueRef::text() const {
  return node + "." + table + "." + column + (component.empty() ? "" : "." + component);
}

ValueRef parse_value_ref(const std::string& s) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t k = 0; k <= s.size(); ++k)
    if (k == s.size() || s[k] == '.') {
      parts.push_back(s.substr(start, k - start));
      start = k + 1;
    }
  const bool empty_part =
      std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); });
  if (parts.size() < 3 || parts.size() > 4 || empty_part)
    throw InputError("'" + s + "' is not NODE.TABLE.COLUMN or NODE.TABLE.COLUMN.COMPONENT");
  return {parts[0], parts[1], parts[2], parts.size() == 4 ? parts[3] : ""};
}

std::size_t FrameStrains::near(double target) const {
  if (values.empty()) return 0;
  std::size_t best = 0;
  bool found = false;
  for (int pass = 0; pass < 2 && !found; ++pass)
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (pass == 0 && std::abs(values[k]) < 0.5 * std::abs(target)) continue;
      if (!found || std::abs(values[k] - target) < std::abs(values[best] - target)) best = k;
      found = true;
    }
  return best;
}

FrameStrains frame_strains(const ResultsFile& results, const StrainAxis& axis) {
  FrameStrains out;
  const auto s = results.read("frames/strain");
  if (!s || s->rows() != results.positions().size() || s->rows() == 0) return out;
  const std::size_t d = s->width() == 9 ? 3 : 2;
  int comp = axis.component;
  if (comp < 0) {
    double moved = 0;
    for (std::size_t q = 0; q < d; ++q)
      if (const double m = std::abs(s->at(s->rows() - 1, q * d + q)); m > moved)
        moved = m, comp = static_cast<int>(q);
    if (comp < 0) return out;  // the cell does not deform
  }
  if (static_cast<std::size_t>(comp) >= d) return out;
  const auto q = static_cast<std::size_t>(comp);
  for (std::size_t k = 0; k < s->rows(); ++k) out.values.push_back(s->at(k, q * d + q));
  out.component = comp;
  const std::string ax(2, "xyz"[comp]);
  out.label = !axis.label.empty() ? axis.label
                                  : std::string(axis.negate ? "−" : "") + "strain ε_{" + ax +
                                        "} since the first frame  (–)";
  return out;
}

std::vector<double> histogram_edges(const std::vector<double>& values, bool integers) {
  std::vector<double> v;
  for (double e : values)
    if (std::isfinite(e)) v.push_back(e);
  std::sort(v.begin(), v.end());
  if (v.empty()) return {0, 1};
  if (integers && v.back() - v.front() <= 60) {
    std::vector<double> edges;
    for (double e = v.front() - 0.5; e <= v.back() + 0.5; e += 1) edges.push_back(e);
    return edges;
  }
  auto at = [&](double q) {
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  double lo = at(0.005), hi = at(0.995);
  if (!(hi > lo)) lo = v.front(), hi = v.back();
  if (!(hi > lo)) lo -= 0.5, hi += 0.5;
  std::vector<double> edges;
  for (int b = 0; b <= 30; ++b) edges.push_back(lo + (hi - lo) * b / 30.0);
  return edges;
}

namespace {

using Columns = std::vector<std::vector<double>>;

const char* kDiverging = "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')";
const char* kSequential =
    "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', "
    "1 '#fde725')";
constexpr int kAllComponents = -1, kMeanDiagonal = -2, kNoSuchComponent = -3;

/// Reads the results for a plot, knowing the DAG: which nodes exist, what they wrote, the
/// shapes of their columns.
class Reader {
 public:
  explicit Reader(const PlotContext& c) : c_(c), dim_(c.source.info().dim) {}

  const ResultsFile& res() const { return c_.results; }
  int dim() const { return dim_; }
  std::size_t frames() const { return c_.results.positions().size(); }

  /// Empty when `r` can be read; else why not.
  std::string missing(const ValueRef& r) const {
    const DagNode* n = node(r.node);
    if (!n) return "needs a node '" + r.node + "' (for " + r.text() + ")";
    if (std::find(n->written_outputs.begin(), n->written_outputs.end(), r.table) ==
        n->written_outputs.end())
      return "needs " + r.node + "." + r.table + ", which the run did not write";
    // A column the spec does not list may still be there (discrete_metric's flattened
    // <stat>_rho<k>): the read says whether it is.
    return "";
  }
  const ColumnSpec* column(const ValueRef& r) const {
    const DagNode* n = node(r.node);
    if (!n) return nullptr;
    for (const auto& t : n->measure->spec.outputs)
      if (t.name == r.table) return t.find(r.column);
    return nullptr;
  }
  std::string unit(const ValueRef& r) const {
    const ColumnSpec* cs = column(r);
    return cs && cs->unit != "1" ? cs->unit : "";
  }
  bool integers(const ValueRef& r) const {
    const ColumnSpec* cs = column(r);
    return cs && cs->dtype != DType::kFloat64;
  }
  /// The component's index into a row of `width` values, or kAllComponents / kMeanDiagonal /
  /// kNoSuchComponent.
  int component(const ValueRef& r, std::size_t width) const {
    if (r.component.empty()) return kAllComponents;
    if (r.component == "mean_diagonal") return kMeanDiagonal;
    char* end = nullptr;
    const long k = std::strtol(r.component.c_str(), &end, 10);
    if (end && *end == '\0')
      return k >= 0 && static_cast<std::size_t>(k) < width ? static_cast<int>(k) : kNoSuchComponent;
    const ColumnSpec* cs = column(r);
    const auto names =
        component_names(cs ? cs->shape : Shape::kScalar, dim_, static_cast<int>(width));
    for (std::size_t q = 0; q < names.size(); ++q)
      if (names[q] == r.component) return static_cast<int>(q);
    return kNoSuchComponent;
  }
  std::vector<std::string> component_names_of(const ValueRef& r, std::size_t width) const {
    const ColumnSpec* cs = column(r);
    return component_names(cs ? cs->shape : Shape::kScalar, dim_, static_cast<int>(width));
  }
  static double pick(const Array& a, std::size_t row, int comp) {
    if (comp >= 0) return a.at(row, static_cast<std::size_t>(comp));
    if (comp == kMeanDiagonal) {
      const auto d = static_cast<std::size_t>(std::lround(std::sqrt(a.width())));
      double s = 0;
      for (std::size_t q = 0; q < d; ++q) s += a.at(row, q * d + q);
      return s / static_cast<double>(d);
    }
    return a.at(row, 0);
  }
  /// A frame series (one row per frame), or nullopt.
  std::optional<Array> series(const ValueRef& r) const {
    if (!missing(r).empty()) return std::nullopt;
    auto a = c_.results.read("nodes/" + r.node + "/" + r.table + "/" + r.column);
    if (!a || a->rows() != frames()) return std::nullopt;
    return a;
  }
  /// One component of a frame series (empty when absent or the component is unknown).
  std::vector<double> series_values(const ValueRef& r) const {
    std::vector<double> out;
    const auto a = series(r);
    if (!a) return out;
    const int comp = component(r, a->width());
    if (comp == kNoSuchComponent || (comp == kAllComponents && a->width() != 1)) return out;
    for (std::size_t k = 0; k < a->rows(); ++k) out.push_back(pick(*a, k, comp));
    return out;
  }
  /// A per-frame table's column at frame k (nullopt when absent).
  std::optional<Array> at_frame(const ValueRef& r, std::size_t k) const {
    if (!missing(r).empty() || k >= frames()) return std::nullopt;
    return c_.results.frame_column(r.node, r.table, c_.results.positions()[k], r.column);
  }
  std::size_t frame(const FrameChoice& f) const {
    const std::size_t n = frames();
    switch (f.kind) {
      case FrameChoice::kFirst:
        return 0;
      case FrameChoice::kMiddle:
        return (n - 1) / 2;
      case FrameChoice::kLast:
        return n - 1;
      case FrameChoice::kStrain:
        return c_.strains.values.empty() ? n - 1 : c_.strains.near(f.strain);
    }
    return n - 1;
  }
  std::string frame_plain(std::size_t k) const {
    char buf[96];
    const auto step = static_cast<long long>(c_.results.steps()[k]);
    if (c_.strains.values.empty()) {
      std::snprintf(buf, sizeof buf, "step %lld", step);
    } else {
      const char a = "xyz"[c_.strains.component];
      std::snprintf(buf, sizeof buf, "ε_%c%c = %.4g (step %lld)", a, a, c_.strains.values[k], step);
    }
    return buf;
  }
  std::string frame_title(std::size_t k) const {
    if (c_.strains.values.empty()) return frame_plain(k);
    char buf[64];
    const char a = "xyz"[c_.strains.component];
    std::snprintf(buf, sizeof buf, "ε_{%c%c} = %.4g", a, a, c_.strains.values[k]);
    return buf;
  }
  /// The x of a series: the strain (negated when asked), else the step.
  std::pair<std::vector<double>, std::string> series_x(const std::string& against) const {
    std::vector<double> x;
    if (against == "time") return {c_.results.times(), "time"};
    if (against != "step" && !c_.strains.values.empty()) {
      for (double e : c_.strains.values) x.push_back(c_.negate ? -e : e);
      return {x, c_.strains.label};
    }
    for (std::int64_t s : c_.results.steps()) x.push_back(static_cast<double>(s));
    return {x, against == "step" ? "timestep" : "timestep (the cell does not deform)"};
  }
  const PlotContext& context() const { return c_; }

 private:
  const DagNode* node(const std::string& name) const {
    for (const auto& n : c_.dag.nodes)
      if (n.name == name) return &n;
    return nullptr;
  }
  const PlotContext& c_;
  int dim_;
};

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

std::string with_unit(const std::string& name, const std::string& unit) {
  return unit.empty() ? name : name + "  (" + unit + ")";
}

/// A legend that never sits on the x label: below the plot for a few lines, beside it for
/// more (the figure is then drawn wider).
std::string key_for(std::size_t lines) {
  return lines <= 4 ? "set key below maxrows 2 noenhanced"
                    : "set key outside right top vertical noenhanced";
}

std::string plot_command(const std::vector<std::string>& plots) {
  std::string plot = "plot ";
  for (std::size_t k = 0; k < plots.size(); ++k) plot += (k ? ", " : "") + plots[k];
  return plot;
}

std::string line_style(const Line& l, std::size_t index, std::size_t frame_index) {
  std::string s = l.heavy ? " with lines lw 4" : " with linespoints lw 1";
  s += l.color.empty() ? " lc " + std::to_string(index + 1) : " lc rgb '" + l.color + "'";
  return s + " dt " + std::to_string(frame_index + 1);
}

/// What a panel drawer adds besides its script lines.
struct PanelOut {
  std::vector<std::size_t> frames;  ///< the frames it shows
  std::size_t lines = 0;
};

bool series_panel(const Reader& rd, const Panel& p, const std::string& tag, GnuplotScript& g,
                  PanelOut& out, std::string& why) {
  const auto [x, default_xlabel] = rd.series_x(p.against);
  const std::string xlabel = p.xlabel.empty() ? default_xlabel : p.xlabel;
  Columns cols = {x};
  std::vector<std::string> plots, units, bands;
  for (std::size_t li = 0; li < p.lines.size(); ++li) {
    const Line& l = p.lines[li];
    const auto a = rd.series(l.y);
    if (!a) {
      if (why.empty()) why = rd.missing(l.y).empty() ? "no series " + l.y.text() : rd.missing(l.y);
      continue;
    }
    const int comp = rd.component(l.y, a->width());
    if (comp == kNoSuchComponent) {
      why = l.y.text() + ": no component '" + l.y.component + "'";
      continue;
    }
    std::vector<int> comps;
    if (comp == kAllComponents)
      for (std::size_t q = 0; q < a->width(); ++q) comps.push_back(static_cast<int>(q));
    else
      comps.push_back(comp);
    const auto names = rd.component_names_of(l.y, a->width());
    for (int q : comps) {
      std::vector<double> y;
      for (std::size_t k = 0; k < a->rows(); ++k) y.push_back(Reader::pick(*a, k, q));
      if (l.relative_to_first && !y.empty())
        for (double& v : y) v -= Reader::pick(*a, 0, q);
      if (l.divide_by_first) {
        const auto by = rd.series_values(*l.divide_by_first);
        const double v = by.empty() ? NAN : by[0];
        for (double& e : y) e /= v;
      }
      if (l.mask) {
        const auto of = rd.series_values(l.mask->of), times = rd.series_values(l.mask->times);
        for (std::size_t k = 0; k < y.size(); ++k)
          if (k >= of.size() || k >= times.size() ||
              !(std::abs(of[k]) >= l.mask->below * std::abs(times[k])))
            y[k] = NAN;
      }
      cols.push_back(y);
      const std::size_t y_col = cols.size();
      // A confidence interval beside the column (COLUMN_lo and COLUMN_hi, as a measure's
      // bootstrap writes them) is drawn as a band in the line's colour, under the lines.
      if (comps.size() == 1 && a->width() == 1 && !l.relative_to_first && !l.divide_by_first &&
          !l.mask) {
        ValueRef lo = l.y, hi = l.y;
        lo.column += "_lo";
        hi.column += "_hi";
        const auto lo_v = rd.series_values(lo), hi_v = rd.series_values(hi);
        if (lo_v.size() == y.size() && hi_v.size() == y.size() && !y.empty()) {
          cols.push_back(lo_v);
          cols.push_back(hi_v);
          const std::string colour = l.color.empty() ? " lc " + std::to_string(plots.size() + 1)
                                                     : " lc rgb '" + l.color + "'";
          bands.push_back("$" + tag + " using 1:" + std::to_string(cols.size() - 1) + ":" +
                          std::to_string(cols.size()) +
                          " with filledcurves fs transparent solid 0.2 noborder" + colour +
                          " notitle");
        }
      }
      std::string title = l.title.empty() ? l.y.column : l.title;
      if (comps.size() > 1) title += "_" + names[static_cast<std::size_t>(q)];
      plots.push_back("$" + tag + " using 1:" + std::to_string(y_col) +
                      line_style(l, plots.size(), 0) + " title " + gp_string(title));
    }
    units.push_back(rd.unit(l.y));
  }
  if (plots.empty()) return false;
  why.clear();
  g.data(tag, cols);
  const bool same_unit = std::all_of(units.begin(), units.end(),
                                     [&](const std::string& u) { return u == units.front(); });
  g << "set xlabel " + gp_string(xlabel)
    << (p.ylabel.empty()
            ? "set ylabel " +
                  gp_string(same_unit && !units.empty() && !units[0].empty() ? "(" + units[0] + ")"
                                                                             : "") +
                  " noenhanced"
            : "set ylabel " + gp_string(p.ylabel))
    << key_for(plots.size()) << "set grid"
    << "set autoscale xfix";
  std::vector<std::string> all = bands;
  all.insert(all.end(), plots.begin(), plots.end());
  g << plot_command(all);
  out.lines = plots.size();
  return true;
}

/// The rows of a per-frame table at frame k that pass `where`, and their x (one column, or
/// the midpoint of two) and width (the difference of two; 0 for one).
struct Rows {
  std::vector<std::size_t> index;
  std::vector<double> x, width;
};
std::optional<Rows> rows_of(const Reader& rd, const Line& l, std::size_t k, std::string& why) {
  Rows r;
  std::vector<Array> xs;
  for (const auto& name : l.x) {
    ValueRef ref = l.y;
    ref.column = name, ref.component.clear();
    auto a = rd.at_frame(ref, k);
    if (!a) {
      why = rd.missing(ref).empty() ? "no " + ref.text() + " at " + rd.frame_plain(k)
                                    : rd.missing(ref);
      return std::nullopt;
    }
    xs.push_back(*a);
  }
  std::vector<std::pair<Array, double>> filters;
  for (const auto& [name, value] : l.where) {
    ValueRef ref = l.y;
    ref.column = name, ref.component.clear();
    auto a = rd.at_frame(ref, k);
    if (!a) {
      why = "no " + ref.text() + " at " + rd.frame_plain(k);
      return std::nullopt;
    }
    filters.emplace_back(*a, value);
  }
  const std::size_t n = xs.empty() ? 0 : xs[0].rows();
  for (std::size_t row = 0; row < n; ++row) {
    bool keep = true;
    for (const auto& [a, v] : filters) keep = keep && row < a.rows() && a.at(row) == v;
    if (!keep) continue;
    double x = xs[0].at(row), w = 0;
    if (xs.size() == 2) {
      if (row >= xs[1].rows()) continue;
      const double hi = xs[1].at(row);
      if (!std::isfinite(x) || !std::isfinite(hi)) continue;  // open-ended (overflow) bins
      w = hi - x, x = 0.5 * (x + hi);
    }
    r.index.push_back(row);
    r.x.push_back(x + l.x_offset);
    r.width.push_back(w);
  }
  return r;
}

bool curve_or_bars_panel(const Reader& rd, const Panel& p, const std::string& tag, GnuplotScript& g,
                         PanelOut& out, std::string& why) {
  const bool bars = p.kind == PanelKind::kBars;
  std::vector<std::string> plots;
  std::vector<std::size_t> frames;  // each once: in a run of one frame the middle is the last
  for (const auto& fc : p.frames)
    if (const std::size_t k = rd.frame(fc);
        std::find(frames.begin(), frames.end(), k) == frames.end())
      frames.push_back(k);
  int block = 0;
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const std::size_t k = frames[fi];
    for (std::size_t li = 0; li < p.lines.size(); ++li) {
      const Line& l = p.lines[li];
      const auto y = rd.at_frame(l.y, k);
      if (!y) {
        why = rd.missing(l.y).empty() ? "no " + l.y.text() + " at " + rd.frame_plain(k)
                                      : rd.missing(l.y);
        continue;
      }
      const auto rows = rows_of(rd, l, k, why);
      if (!rows) continue;
      const int comp = rd.component(l.y, y->width());
      std::vector<double> yv;
      for (std::size_t row : rows->index)
        yv.push_back(row < y->rows() ? Reader::pick(*y, row, comp) : NAN);
      const std::string name = tag + "_" + std::to_string(block++);
      g.data(name, {rows->x, yv, rows->width});
      std::string title = l.title.empty() ? l.y.column : l.title;
      if (frames.size() > 1) title += ", " + rd.frame_plain(k);
      const bool widths = l.x.size() == 2;
      plots.push_back("$" + name +
                      (bars
                           ? (widths ? " using 1:2:3" : " using 1:2") + std::string(" with boxes") +
                                 (l.color.empty() ? "" : " lc rgb '" + l.color + "'")
                           : " using 1:2" + line_style(l, li, fi)) +
                      " title " + gp_string(title));
      out.frames.push_back(k);
    }
  }
  if (plots.empty()) return false;
  why.clear();
  const Line& l0 = p.lines.front();
  ValueRef xref = l0.y;
  if (!l0.x.empty()) xref.column = l0.x[0];
  g << (p.xlabel.empty()
            ? "set xlabel " + gp_string(with_unit(l0.x.empty() ? "" : l0.x[0], rd.unit(xref))) +
                  " noenhanced"
            : "set xlabel " + gp_string(p.xlabel))
    << (p.ylabel.empty()
            ? "set ylabel " + gp_string(rd.unit(l0.y).empty() ? "" : "(" + rd.unit(l0.y) + ")") +
                  " noenhanced"
            : "set ylabel " + gp_string(p.ylabel))
    << "set grid";
  if (bars)
    g << "set style fill solid 0.6 border -1"
      << "set boxwidth 0.8" << (plots.size() > 1 ? key_for(plots.size()) : "set key off");
  else
    g << key_for(plots.size()) << "set autoscale xfix";
  if (p.xtics > 0) g << "set xtics " + shortest(p.xtics);
  g << plot_command(plots);
  out.lines = plots.size();
  return true;
}

bool histogram_panel(const Reader& rd, const Panel& p, const std::string& tag, GnuplotScript& g,
                     PanelOut& out, std::string& why) {
  const ValueRef& v = p.lines.front().y;
  std::vector<std::pair<std::size_t, std::vector<double>>> frames;
  std::vector<double> pooled;
  for (const auto& fc : p.frames) {
    const std::size_t k = rd.frame(fc);
    if (std::any_of(frames.begin(), frames.end(), [&](const auto& f) { return f.first == k; }))
      continue;
    if (auto a = rd.at_frame(v, k)) {
      const int comp = rd.component(v, a->width());
      std::vector<double> vals;
      for (std::size_t r = 0; r < a->rows(); ++r)
        if (const double e = Reader::pick(*a, r, comp); std::isfinite(e)) vals.push_back(e);
      pooled.insert(pooled.end(), vals.begin(), vals.end());
      frames.emplace_back(k, std::move(vals));
    }
  }
  if (pooled.empty()) {
    why = rd.missing(v).empty() ? "the results hold no finite value of " + v.text() : rd.missing(v);
    return false;
  }
  const std::vector<double> edges = histogram_edges(pooled, rd.integers(v));
  const std::size_t bins = edges.size() - 1;
  std::vector<std::string> plots;
  std::size_t beyond = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    std::vector<double> mid(bins), share(bins, 0.0);
    for (std::size_t b = 0; b < bins; ++b) mid[b] = 0.5 * (edges[b] + edges[b + 1]);
    for (double e : frames[f].second) {
      if (e < edges.front() || e > edges.back()) ++beyond;
      const auto it = std::upper_bound(edges.begin(), edges.end(), e);
      const auto b = std::min<std::size_t>(
          bins - 1, it == edges.begin() ? 0 : static_cast<std::size_t>(it - edges.begin() - 1));
      share[b] += 1.0 / static_cast<double>(frames[f].second.size());
    }
    const std::string name = tag + "_" + std::to_string(f);
    g.data(name, {mid, share});
    plots.push_back("$" + name + " using 1:2 with histeps lw 2 lc " + std::to_string(f + 1) +
                    " title " + gp_string(rd.frame_plain(frames[f].first)));
    out.frames.push_back(frames[f].first);
  }
  g << (p.xlabel.empty()
            ? "set xlabel " + gp_string(with_unit(v.column, rd.unit(v))) + " noenhanced"
            : "set xlabel " + gp_string(p.xlabel))
    << "set ylabel 'share of the rows  (–)'" << key_for(plots.size()) << "set grid"
    << "set xrange [" + shortest(edges.front()) + ":" + shortest(edges.back()) + "]"
    << "set yrange [0:*]";
  g << plot_command(plots);
  out.lines = plots.size();
  if (beyond > 0)
    why = std::to_string(beyond) +
          " values beyond the 0.5th to 99.5th percentiles are counted in the end bins";
  return true;
}

/// The colour range and palette of a map: symmetric about 0 when the values take both signs.
void map_palette(GnuplotScript& g, const std::vector<double>& values, const std::string& label,
                 bool enhanced) {
  std::vector<double> v;
  for (double e : values)
    if (std::isfinite(e)) v.push_back(e);
  std::sort(v.begin(), v.end());
  if (!v.empty() && v.front() < 0 && v.back() > 0) {
    const double lim = quantile_abs(values, 0.95);
    g << kDiverging << "set cbrange [" + shortest(-lim) + ":" + shortest(lim) + "]";
  } else {
    double a = v.empty() ? 0 : v[v.size() / 50],
           b = v.empty() ? 1 : v[v.size() - 1 - v.size() / 50];
    if (!(b > a)) a -= 0.5, b += 0.5;
    g << kSequential << "set cbrange [" + shortest(a) + ":" + shortest(b) + "]";
  }
  // The colour bar's label beside the bar, clear of its tick labels.
  g << "set cblabel " + gp_string(label) + (enhanced ? "" : " noenhanced") + " offset 1,0"
    << "set size ratio -1"
    << "set xlabel 'x  (length)'"
    << "set ylabel 'y  (length)'";
}

/// x and y ranges of the cell's outline, so that nothing outside it stretches the axes.
void cell_ranges(GnuplotScript& g, const Cell& cell) {
  const Eigen::Vector3d o = cell.origin();
  const Eigen::Matrix3d h = cell.h();
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (double a : {0.0, 1.0})
    for (double b : {0.0, 1.0}) {
      const Eigen::Vector3d v = o + h.col(0) * a + h.col(1) * b;
      x0 = std::min(x0, v[0]), x1 = std::max(x1, v[0]);
      y0 = std::min(y0, v[1]), y1 = std::max(y1, v[1]);
    }
  g << "set xrange [" + shortest(x0) + ":" + shortest(x1) + "]"
    << "set yrange [" + shortest(y0) + ":" + shortest(y1) + "]";
}

bool map_panel(const Reader& rd, const Panel& p, const std::string& tag, GnuplotScript& g,
               PanelOut& out, std::string& why) {
  if (rd.dim() != 2) {
    why = "maps are drawn in 2D only (the VTU export shows 3D)";
    return false;
  }
  const ValueRef& v = p.lines.front().y;
  const std::size_t k = rd.frame(p.frames.empty() ? FrameChoice{} : p.frames.front());
  const auto values = rd.at_frame(v, k);
  if (!values) {
    why = rd.missing(v).empty() ? "no " + v.text() + " at " + rd.frame_plain(k) : rd.missing(v);
    return false;
  }
  const int comp = rd.component(v, values->width());
  std::vector<double> val;
  for (std::size_t r = 0; r < values->rows(); ++r) val.push_back(Reader::pick(*values, r, comp));
  auto& drawn = *rd.context().particles;
  const std::int64_t position = rd.res().positions()[k];
  auto at = drawn.find(position);
  if (at == drawn.end())
    at = drawn.emplace(position, particles_of(rd.context().source, position)).first;
  const Particles& pt = at->second;
  const std::string label = p.ylabel.empty() ? v.column : p.ylabel;
  if (p.kind == PanelKind::kParticleMap) {
    if (val.size() != pt.x.size()) {
      why = v.text() + " has " + std::to_string(val.size()) + " rows, the frame " +
            std::to_string(pt.x.size()) + " particles";
      return false;
    }
    std::optional<Array> show;
    if (p.show && !(show = rd.at_frame(*p.show, k))) {
      why = "no " + p.show->text() + " at " + rd.frame_plain(k);
      return false;
    }
    Columns on(4), off(3);
    for (std::size_t q = 0; q < pt.x.size(); ++q) {
      const bool shown = !show || (q < show->rows() && show->at(q) != 0);
      auto& dst = shown ? on : off;
      dst[0].push_back(pt.x[q]), dst[1].push_back(pt.y[q]), dst[2].push_back(pt.r[q]);
      if (shown) on[3].push_back(val[q]);
    }
    map_palette(g, on[3], label, !p.ylabel.empty());
    g.data(tag + "_on", on);
    g.data(tag + "_off", off);
    g << "set title " + gp_string(replace_all(p.title.empty() ? "{frame}" : p.title, "{frame}",
                                              rd.frame_title(k)))
      << cell_outline(pt.cell);
    cell_ranges(g, pt.cell);
    g << "plot $" + tag + "_off using 1:2:3 with circles lc rgb '#dddddd' fs solid notitle, $" +
             tag + "_on using 1:2:3:4 with circles lc palette fs solid noborder notitle";
  } else {
    const auto poly = polygons_for(rd.context().dag, v.node, v.table);
    if (!poly) {
      why = "no node of the pipeline gives the polygons of " + v.node + "." + v.table;
      return false;
    }
    const auto cells =
        read_polygons(rd.res(), *poly, rd.res().positions()[k], pt.raw, 2, pt.cell.h());
    if (!cells || cells->size() != val.size()) {
      why = v.text() + " and the polygons of " + poly->node + "." + poly->cells +
            " do not have the same rows at " + rd.frame_plain(k);
      return false;
    }
    map_palette(g, val, label, !p.ylabel.empty());
    g << "set title " + gp_string(replace_all(p.title.empty() ? "{frame}" : p.title, "{frame}",
                                              rd.frame_title(k)))
      << cell_outline(pt.cell);
    cell_ranges(g, pt.cell);
    int obj = 10;
    for (std::size_t c = 0; c < cells->size(); ++c) {
      if (!std::isfinite(val[c])) continue;
      const std::size_t a = cells->offsets[c], b = cells->offsets[c + 1];
      if (b - a < 3) continue;
      // Each polygon in the cell's own copy: shifted whole so that its first corner sits
      // where that corner's wrapped position is.
      Eigen::Vector2d c0 = cells->corners[a].head<2>();
      const Eigen::Vector2d before = c0;
      pt.cell.wrap<2>(c0);
      const Eigen::Vector2d shift = c0 - before;
      std::string cmd = "set object " + std::to_string(obj++) + " polygon";
      for (std::size_t q = a; q <= b; ++q) {
        const Eigen::Vector2d x = cells->corners[q == b ? a : q].head<2>() + shift;
        cmd += (q == a ? " from " : " to ") + shortest(x[0]) + "," + shortest(x[1]);
      }
      g << cmd + " fc palette cb " + shortest(val[c]) + " fs solid noborder back";
    }
    // Invisible points make it a palette plot, so that gnuplot draws the colour bar.
    g.data(tag, {pt.x, pt.y, std::vector<double>(pt.x.size(), 0.0)});
    g << "plot $" + tag + " using 1:2:3 with points pt -1 lc palette notitle";
  }
  out.frames.push_back(k);
  out.lines = 1;
  return true;
}

}  // namespace

std::vector<double> series_of(const PlotContext& c, const ValueRef& r, std::string& why) {
  const Reader rd(c);
  auto v = rd.series_values(r);
  if (v.empty()) {
    why = rd.missing(r);
    if (why.empty()) why = "the results hold no series " + r.text();
  }
  return v;
}

std::size_t frame_of(const PlotContext& c, const FrameChoice& f) {
  return c.results.positions().empty() ? 0 : Reader(c).frame(f);
}

std::string frame_text(const PlotContext& c, std::size_t k) {
  return k < c.results.positions().size() ? Reader(c).frame_plain(k) : "no frame";
}

bool render_plot(const Plot& plot, const PlotContext& c, const fs::path& dir,
                 const std::vector<std::string>& formats, Figure& figure, std::string& why) {
  figure.stem = plot.stem;
  figure.label = plot.label;
  if (c.results.positions().empty()) {
    why = "the results hold no frame";
    return false;
  }
  const Reader rd(c);
  GnuplotScript g;
  std::vector<std::size_t> shown;
  std::size_t most_lines = 0;
  std::string note;
  if (plot.panels.size() > 1) g << "set multiplot layout 1," + std::to_string(plot.panels.size());
  for (std::size_t k = 0; k < plot.panels.size(); ++k) {
    const Panel& p = plot.panels[k];
    if (k > 0)  // what one panel set must not carry into the next
      g << "unset object"
        << "unset title"
        << "set autoscale"
        << "set xtics autofreq"
        << "unset key";
    if (!p.title.empty() && p.kind != PanelKind::kParticleMap && p.kind != PanelKind::kCellMap) {
      const std::size_t f = p.frames.empty() ? rd.frames() - 1 : rd.frame(p.frames.front());
      g << "set title " + gp_string(replace_all(p.title, "{frame}", rd.frame_title(f)));
    }
    PanelOut out;
    const std::string tag = "p" + std::to_string(k);
    std::string w;
    bool ok = false;
    if (p.lines.empty()) {
      w = "a panel with nothing to draw";
    } else {
      switch (p.kind) {
        case PanelKind::kSeries:
          ok = series_panel(rd, p, tag, g, out, w);
          break;
        case PanelKind::kCurve:
        case PanelKind::kBars:
          ok = curve_or_bars_panel(rd, p, tag, g, out, w);
          break;
        case PanelKind::kHistogram:
          ok = histogram_panel(rd, p, tag, g, out, w);
          if (ok && !w.empty()) note = w, w.clear();
          break;
        case PanelKind::kParticleMap:
        case PanelKind::kCellMap:
          ok = map_panel(rd, p, tag, g, out, w);
          break;
      }
    }
    if (!ok) {
      why = w.empty() ? "nothing to draw" : w;
      return false;
    }
    for (std::size_t f : out.frames)
      if (std::find(shown.begin(), shown.end(), f) == shown.end()) shown.push_back(f);
    most_lines = std::max(most_lines, out.lines);
  }
  if (plot.panels.size() > 1) g << "unset multiplot";
  std::string frames;
  for (std::size_t f : shown) frames += (frames.empty() ? "" : " and ") + rd.frame_plain(f);
  figure.caption = replace_all(plot.caption, "{frames}", frames);
  if (!note.empty()) figure.caption += " (" + note + ")";
  const bool side_key =
      plot.panels.size() == 1 && most_lines > 4 &&
      (plot.panels[0].kind == PanelKind::kSeries || plot.panels[0].kind == PanelKind::kCurve);
  render(g, dir, plot.stem, formats, side_key ? std::max(plot.width, 1250) : plot.width,
         plot.height);
  for (const auto& fmt : formats) figure.files.push_back(plot.stem + "." + fmt);
  return true;
}

}  // namespace granpipe::report
