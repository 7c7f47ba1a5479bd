#include "report/html_report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "granpipe/error.hpp"
#include "granpipe/stats.hpp"
#include "report/number_text.hpp"
#include "report/report_profile.hpp"
#include "run_costs.hpp"

namespace fs = std::filesystem;

namespace granpipe::report {

namespace {

std::string esc(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// For the tables: a missing number shows as missing, not as 0 or nan.
std::string num(double v, int digits = 3) {
  return std::isfinite(v) ? significant(v, digits) : "—";
}

/// The reference sets of unit vectors (the paper's Table 4): aligned and uniformly spread unit
/// vectors against a unit mean, computed by the SDK's statistics (the derivation is in
/// tests/sdk_stats_test.cpp). Shown when a profile asks (reference_sets: true).
std::string reference_sets_table() {
  using V2 = Eigen::Vector2d;
  const V2 abar(1, 0);
  stats::RunningStats par, perp, align, rpar, rperp, ralign;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    par.add(stats::participation(abar, abar));
    perp.add(stats::nonconformity(abar, abar));
    align.add(stats::alignment(abar, abar));
    const double t = 2 * M_PI * (k + 0.5) / n;
    const V2 a(std::cos(t), std::sin(t));
    rpar.add(stats::participation(a, abar));
    rperp.add(stats::nonconformity(a, abar));
    ralign.add(stats::alignment(a, abar));
  }
  auto z = [](double v) { return num(std::abs(v) < 1e-12 ? 0.0 : v, 4); };
  std::ostringstream o;
  o << "<table class=\"cmp\" id=\"table4\"><tr><th>measure</th><th>aligned, paper</th>"
       "<th>aligned, granpipe</th><th>random, paper</th><th>random, granpipe</th></tr>\n"
    << "<tr><td>Mean(a∥ā)</td><td>1</td><td>" << z(par.mean()) << "</td><td>0</td><td>"
    << z(rpar.mean()) << "</td></tr>\n"
    << "<tr><td>Std(a∥ā)</td><td>0</td><td>" << z(par.std()) << "</td><td>1/2</td><td>"
    << z(rpar.std()) << " (1/√2)</td></tr>\n"
    << "<tr><td>Mean(a⊥ā)</td><td>0</td><td>" << z(perp.mean()) << "</td><td>2/π</td><td>"
    << z(rperp.mean()) << " (2/π = " << num(2 / M_PI, 4) << ")</td></tr>\n"
    << "<tr><td>Mean(a∘ā)</td><td>1</td><td>" << z(align.mean()) << "</td><td>0</td><td>"
    << z(ralign.mean()) << "</td></tr>\n</table>\n";
  return o.str();
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// A CSV as an HTML table (numbers shortened to 4 significant digits for reading; the CSV
/// itself, linked, keeps every digit).
std::string csv_table(const fs::path& csv) {
  std::istringstream in(read_text(csv));
  std::ostringstream o;
  o << "<table class=\"data\">";
  std::string line;
  bool head = true;
  while (std::getline(in, line)) {
    o << "<tr>";
    std::istringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) {
      if (head) {
        o << "<th>" << esc(c) << "</th>";
        continue;
      }
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      const bool number = end && *end == '\0' && !c.empty();
      const bool integer = number && std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e15;
      o << "<td>" << (integer ? c : number ? num(v, 4) : esc(c)) << "</td>";
    }
    o << "</tr>\n";
    head = false;
  }
  o << "</table>";
  return o.str();
}

/// The figures of a set, each with its files and script, then what was not drawn and why.
void figure_list(std::ostringstream& h, const FigureSet& figures, const char* none) {
  if (figures.drawn.empty()) h << "<p>" << none << "</p>\n";
  for (const auto& f : figures.drawn) {
    std::string png, svg;
    for (const auto& file : f.files)
      (file.size() > 4 && file.substr(file.size() - 4) == ".svg" ? svg : png) = file;
    const std::string shown = png.empty() ? svg : png;
    h << "<figure id=\"" << esc(f.stem) << "\"><img class=\"figure\" src=\"figures/" << esc(shown)
      << "\" alt=\"" << esc(f.label) << "\"><figcaption><b>" << esc(f.label) << ".</b> "
      << esc(f.caption);
    for (const auto& file : f.files)
      h << " <a href=\"figures/" << esc(file) << "\">" << esc(file) << "</a>";
    h << " <a href=\"figures/" << esc(f.stem) << ".gp\">script</a></figcaption></figure>\n";
  }
  for (const auto& why : figures.skipped) h << "<p>Not drawn: " << esc(why) << "</p>\n";
}

/// What each node cost per frame (provenance/timings), the reading first: the run's own
/// figures, so a slow node is seen where its results are.
std::string timings_section(const ResultsFile& results) {
  const auto read = results.read("provenance/timings/read_seconds");
  const auto nodes = results.children("provenance/timings/nodes");
  if (!read || nodes.empty()) return "";
  struct Row {
    std::string name;
    CostStats s;
  };
  std::vector<Row> rows{{"(reading the frame)", cost_stats(read->values, {})}};
  if (const auto write = results.read("provenance/timings/write_seconds"))
    rows.push_back({"(writing its record)", cost_stats(write->values, {})});
  double total = 0;
  bool any_peak = false;
  for (const auto& n : nodes) {
    const std::string g = "provenance/timings/nodes/" + n;
    const auto t = results.read(g + "/seconds");
    const auto p = results.read(g + "/peak_bytes");
    if (!t) continue;
    std::vector<std::int64_t> peaks;
    if (p)
      for (double v : p->values) peaks.push_back(static_cast<std::int64_t>(v));
    rows.push_back({n, cost_stats(t->values, peaks)});
    total += rows.back().s.frames ? rows.back().s.total : 0;
    any_peak |= rows.back().s.peak_max >= 0;
  }
  std::ostringstream h;
  h << "<h2>Timings</h2>\n<p>Wall time per frame of reading each frame, of writing its "
       "record (its results, kept for --resume and results.h5) and of each node "
       "(its compute and the host's checks of its outputs), over the frames this run computed "
       "or resumed; the share is of all nodes' time.";
  if (any_peak)
    h << " Peak memory: the most the process held during the node beyond what it held when "
         "the node began (measured with one worker, -j 1).";
  else
    h << " Peak memory is measured with one worker only (-j 1).";
  h << "</p>\n<table><tr><th>node</th><th>frames</th><th>median</th><th>mean</th><th>max</th>"
       "<th>share</th>"
    << (any_peak ? "<th>largest peak</th>" : "") << "</tr>\n";
  for (const Row& r : rows) {
    h << "<tr><td>" << esc(r.name) << "</td><td>" << r.s.frames << "</td><td>"
      << duration_text(r.s.median) << "</td><td>" << duration_text(r.s.mean) << "</td><td>"
      << duration_text(r.s.max) << "</td><td>";
    if (r.name.front() != '(' && total > 0) h << num(100 * r.s.total / total, 3) << "%";
    h << "</td>";
    if (any_peak) h << "<td>" << (r.s.peak_max >= 0 ? peak_text(r.s.peak_max) : "") << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
  return h.str();
}

}  // namespace

void write_html_report(const PipelineSpec& spec, const Dag& dag, const ReportProfile* profile,
                       const ResultsFile& results, io::TrajectorySource& source,
                       const FigureSet& declared, const FigureSet& profiled, const fs::path& dir) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
    << "<title>granpipe report: " << esc(spec.file.filename().string()) << "</title>\n"
    << "<style>body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 7px;"
       "text-align:right;font-size:90%}th{background:#eee}table.cmp td:first-child,"
       "table.cmp td:last-child,table.prov td{text-align:left}figure{margin:2em 0}"
       "figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:95%}"
       "details{margin:1em 0}.data{display:block;overflow-x:auto}</style>\n</head><body>\n";
  h << "<h1>granpipe report</h1>\n<p>Pipeline <code>" << esc(spec.file.string()) << "</code>, "
    << results.positions().size() << " frame(s); the run started "
    << esc(results.attribute("provenance", "start_time")) << " and ended "
    << esc(results.attribute("provenance", "end_time")) << ". The measures are defined in "
    << "granpipe's MEASURES.md; the results are in <code>results.h5</code> and "
       "<code>series/</code>.</p>\n";

  if (profile) {
    const PlotContext c = profile_context(*profile, dag, results, source);
    h << "<h2>" << esc(profile->title) << "</h2>\n";
    if (!profile->text.empty()) h << "<p>" << esc(profile->text) << "</p>\n";
    if (!profile->numbers.empty()) {
      if (!profile->numbers_text.empty()) h << "<p>" << esc(profile->numbers_text) << "</p>\n";
      h << "<table class=\"cmp\" id=\"comparison\"><tr><th>quantity</th><th>theirs</th>"
           "<th>granpipe</th><th>from</th></tr>\n";
      for (const auto& n : profile->numbers) {
        const NumberText t = number_text(n, c);
        h << "<tr><td>" << esc(n.quantity) << "</td><td>" << esc(n.theirs) << "</td><td>"
          << esc(t.ours) << "</td><td>" << esc(t.where)
          << (n.note.empty() ? "" : ". " + esc(n.note)) << "</td></tr>\n";
      }
      h << "</table>\n";
    }
    if (profile->reference_sets)
      h << "<p>The reference sets of unit vectors, beside the same statistics computed here by "
           "granpipe's SDK (granpipe/stats.hpp) on 100,000 evenly spaced directions. The 1/2 "
           "for Std(a∥ā) of random directions is the variance; the standard deviation is "
           "1/√2.</p>\n"
        << reference_sets_table();
    figure_list(h, profiled, "No figure was drawn (output.figures is off).");
  }

  h << "<h2>Figures of each measure</h2>\n<p>What each node's measure declares of its "
       "outputs, drawn from results.h5.</p>\n";
  figure_list(h, declared, "No figure was drawn (output.figures is off).");

  h << "<h2>Per-frame tables</h2>\n";
  if (fs::is_directory(dir / "series"))
    for (const auto& n : spec.nodes) {
      const fs::path csv = dir / "series" / (n.name + ".csv");
      if (!fs::exists(csv)) continue;
      h << "<details><summary>" << esc(n.name) << " (" << esc(n.plugin) << ") — <a href=\"series/"
        << esc(n.name) << ".csv\">series/" << esc(n.name) << ".csv</a></summary>" << csv_table(csv)
        << "</details>\n";
    }

  h << timings_section(results);
  h << "<h2>Provenance</h2>\n<table class=\"prov\">";
  for (const char* a :
       {"granpipe_version", "command_line", "host", "pipeline_file", "source_format", "rates",
        "mean_field", "frames_selected", "start_time", "end_time"})
    h << "<tr><th>" << a << "</th><td>" << esc(results.attribute("provenance", a)) << "</td></tr>";
  for (const auto& in : results.children("provenance/inputs")) {
    const std::string p = "provenance/inputs/" + in;
    h << "<tr><th>input " << esc(in) << "</th><td>" << esc(results.attribute(p, "path")) << " ("
      << esc(results.attribute(p, "size")) << " bytes, sha256 "
      << esc(results.attribute(p, "sha256")) << ")</td></tr>";
  }
  for (const auto& node : results.children("provenance/nodes")) {
    const std::string p = "provenance/nodes/" + node;
    h << "<tr><th>node " << esc(node) << "</th><td>plugin " << esc(results.attribute(p, "plugin"))
      << " " << esc(results.attribute(p, "version")) << " (" << esc(results.attribute(p, "library"))
      << ")</td></tr>";
  }
  h << "</table>\n<details><summary>the pipeline file</summary><pre>"
    << esc(results.text("provenance/pipeline")) << "</pre></details>\n";
  // For a reader (and the headless-browser test): whether every figure loaded.
  h << "<p id=\"figure-status\" hidden>figures not checked (scripts off)</p>\n"
       "<script>window.addEventListener('load',function(){var im=document.querySelectorAll("
       "'img.figure'),ok=0;for(var i=0;i<im.length;i++)if(im[i].complete&&im[i].naturalWidth>0)"
       "ok++;document.getElementById('figure-status').textContent='figures loaded: '+ok+' of '+"
       "im.length;});</script>\n</body></html>\n";

  const fs::path tmp = dir / "report.html.partial", out = dir / "report.html";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << h.str();
    if (!f) throw FileIOError(tmp.string(), "cannot write the report");
  }
  fs::rename(tmp, out);
}

}  // namespace granpipe::report
