// The granpipe command line.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <chrono>
#include <iostream>

#include "allocator_policy.hpp"
#include "collective.hpp"
#include "convert.hpp"
#include "directory_lock.hpp"
#include "exit_code.hpp"
#include "granpipe/version.hpp"
#include "granpipe_io/open_source.hpp"
#include "granpipe_io/unit_styles.hpp"
#include "pipeline_graph.hpp"
#include "plugin_loader.hpp"
#include "progress.hpp"
#include "ranks.hpp"
#include "report/declared_figures.hpp"
#include "report/html_report.hpp"
#include "report/report_profile.hpp"
#include "report/vtu_writer.hpp"
#include "runner.hpp"
#include "simulate_command.hpp"
#include "source_factory.hpp"

namespace fs = std::filesystem;
using namespace granpipe;

namespace {

/// `-j`: a whole number in [lo, hi], said plainly when it is not ("-j abc" printed CLI11's
/// range with a 300-digit bound once).
CLI::Validator thread_count(int lo, int hi) {
  return CLI::Validator(
      [lo, hi](std::string& v) -> std::string {
        int n = 0;
        const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
        if (ec != std::errc() || end != v.data() + v.size() || n < lo || n > hi)
          return "expected a whole number from " + std::to_string(lo) + " to " +
                 std::to_string(hi) + ", got '" + v + "'";
        return "";
      },
      "INT in [" + std::to_string(lo) + ".." + std::to_string(hi) + "]");
}

/// Edit distance, for "did you mean" on a mistyped subcommand.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

/// The first word that is not an option, when it names no subcommand: refused by name with
/// the nearest one (CLI11 alone says only "a subcommand is required").
std::optional<std::string> unknown_subcommand(const CLI::App& app, int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    const std::string w = argv[k];
    if (w.empty() || w[0] == '-') continue;
    std::string nearest;
    std::size_t best = std::string::npos;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (sub->get_name() == w) return std::nullopt;
      const std::size_t d = edit_distance(w, sub->get_name());
      if (d < best) best = d, nearest = sub->get_name();
    }
    if (w == "help") return std::nullopt;
    std::string msg = "unknown subcommand '" + w + "'";
    if (best <= 2) msg += "; did you mean '" + nearest + "'?";
    return msg + " (granpipe --help lists them)";
  }
  return std::nullopt;
}

void setup_logging(int verbose, bool quiet) {
  auto logger = spdlog::stderr_color_mt("granpipe");
  const Ranks& ranks = Ranks::world();
  // Under mpirun each line says its rank; the others than the root only warn unless -v (the
  // root speaks for the run).
  logger->set_pattern(ranks.many() ? "%^[%l]%$ [rank " + std::to_string(ranks.rank()) + "] %v"
                                   : "%^[%l]%$ %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(quiet || (!ranks.root() && verbose == 0) ? spdlog::level::warn
                    : verbose > 0                            ? spdlog::level::debug
                                                             : spdlog::level::info);
}

/// Writes a folder DIR/NAME whole: into NAME.partial, then renamed over the old one, so that
/// the folder never mixes two runs' files.
template <class Write>
void replace_folder(const fs::path& dir, const std::string& name, Write&& write) {
  const fs::path tmp = dir / (name + ".partial"), final_dir = dir / name;
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  write(tmp);
  fs::remove_all(final_dir);
  fs::rename(tmp, final_dir);
}

/// What is made from the finished results: every measure's figures, a report profile's, and
/// DIR/report.html (output.figures), VTU files (output.vtu).
void write_products(const PipelineSpec& spec, const Dag& dag, const report::ReportProfile* profile,
                    const fs::path& dir, io::TrajectorySource& source) {
  if (spec.output.figures.empty() && !spec.output.vtu && !profile) return;
  const report::ResultsFile results(dir / "results.h5");
  if (!spec.output.figures.empty() || profile) {
    report::FigureSet declared, profiled;
    if (!spec.output.figures.empty()) {
      replace_folder(dir, "figures", [&](const fs::path& tmp) {
        declared = report::write_declared_figures(dag, results, source, tmp, spec.output.figures);
        if (profile)
          profiled = report::write_profile_figures(*profile, dag, results, source, tmp,
                                                   spec.output.figures);
      });
      for (const auto* set : {&declared, &profiled})
        for (const auto& why : set->skipped) spdlog::info("figure not drawn: {}", why);
      spdlog::info("{} figure(s) in {}", declared.drawn.size() + profiled.drawn.size(),
                   (dir / "figures").string());
    }
    report::write_html_report(spec, dag, profile, results, source, declared, profiled, dir);
    spdlog::info("report: {}", (dir / "report.html").string());
  }
  if (spec.output.vtu) {
    report::VtuReport v;
    replace_folder(dir, "vtu", [&](const fs::path& tmp) {
      v = report::write_vtu(spec, dag, results, source, tmp);
    });
    spdlog::info("{} VTU file(s) of {} frame(s) in {} (open the .pvd files in ParaView)", v.files,
                 v.frames, (dir / "vtu").string());
  }
}

struct RunCommand {
  fs::path pipeline, out;
  int jobs = 0;
  bool resume = false, quiet = false, wait = false;
  std::vector<std::string> plugin_paths;  ///< --plugin-path, searched before plugin_path:
  std::string cmdline;
};

int cmd_run(const RunCommand& c) {
  const fs::path& out = c.out;
  const Ranks& ranks = Ranks::world();
  try {
    // Every rank prepares the same run; a step that fails on one ends all (collective.hpp).
    std::optional<PipelineSpec> spec;
    std::optional<report::ReportProfile> profile;
    PluginRegistry registry;
    on_all_ranks(ranks, [&] {
      spec.emplace(parse_pipeline_file(c.pipeline));
      // Read before the first frame: a broken profile is found now, not after the run.
      if (!spec->output.profile.empty())
        profile.emplace(report::load_profile(spec->output.profile));
      std::vector<fs::path> dirs(c.plugin_paths.begin(), c.plugin_paths.end());
      dirs.insert(dirs.end(), spec->plugin_path.begin(), spec->plugin_path.end());
      registry.load_directories(plugin_search_path(dirs));
      build_dag(*spec, registry, nullptr);  // structural errors first: nothing is opened yet
    });
    // The root opens the trajectory first: a dump's frame index is built once, and the
    // other ranks read it from FILE.gpidx.
    std::unique_ptr<io::TrajectorySource> source;
    root_first(ranks, [&] { source = open_pipeline_source(*spec); });
    std::optional<Dag> dag;
    const fs::path out_dir = out.empty() ? spec->output.dir : out;
    on_all_ranks(ranks, [&] {
      dag.emplace(build_dag(*spec, registry, &source->info()));
      refuse_inputs_among_outputs(source->info().inputs, out_dir);
    });
    std::optional<DirectoryLock> lock;  // the root's, until the last product is written
    on_all_ranks(ranks, [&] {
      if (ranks.root()) lock.emplace(out_dir, c.wait, c.cmdline);
    });
    for (const auto& p : dag->pruned)
      spdlog::info("node '{}' is not needed by output.want; not run", p);
    if (ranks.many())
      spdlog::info("{} ranks share the frames; this is rank {}", ranks.size(), ranks.rank());
    RunOptions opt;
    opt.out_dir = out;
    opt.jobs = c.jobs;
    opt.resume = c.resume;
    opt.progress = !c.quiet && ranks.root();
    opt.command_line = c.cmdline;
    opt.ranks = &ranks;
    const RunReport r = run_pipeline(*spec, *dag, *source, opt);
    if (!ranks.root()) return r.exit_code;  // the root reports and makes the products
    const fs::path& dir = out_dir;
    if (r.exit_code == kExitInput) {
      spdlog::error("{}", r.error);
      spdlog::error("kept {} finished frame(s) of {} in {} (rerun with --resume to continue)",
                    r.frames_computed + r.frames_resumed, r.frames_total,
                    (dir / "results.h5").string());
      return r.exit_code;
    }
    if (r.exit_code != kExitOk) {
      spdlog::error(
          "{} (node, frame) result(s) failed in a run of {} frame(s); everything else "
          "is in {}, whose /failures lists what failed (rerun with --resume to compute "
          "only that)",
          r.node_failures, r.frames_total, (dir / "results.h5").string());
      return r.exit_code;
    }
    spdlog::info("{} frame(s) ({} computed, {} resumed); results in {}", r.frames_total,
                 r.frames_computed, r.frames_resumed, fs::absolute(dir).string());
    write_products(*spec, *dag, profile ? &*profile : nullptr, dir, *source);
    std::cout << fs::absolute(dir / "results.h5").string() << "\n";
    return kExitOk;
  } catch (const OtherRankFailed& e) {
    spdlog::debug("ending: another rank failed");
    return e.exit_code;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return exit_code_of(e);
  }
}

void load_registry(PluginRegistry& registry, const std::vector<std::string>& extra) {
  std::vector<fs::path> dirs(extra.begin(), extra.end());
  registry.load_directories(plugin_search_path(dirs));
}

/// One line per measure (id, version, summary, library), then one per refused library
/// ("refused", its code, the file, why): a listing, so exit 0 either way.
int cmd_plugins(const std::vector<std::string>& extra) {
  PluginRegistry registry;
  load_registry(registry, extra);
  for (const auto* m : registry.all())
    std::cout << m->spec.id << "\t" << m->spec.version << "\t" << m->spec.summary << "\t"
              << m->library->path.string() << "\n";
  for (const auto& r : registry.refused())
    std::cout << "refused\t" << plugin_error_code_name(r.code) << "\t" << r.file.string() << "\t"
              << r.message << "\n";
  if (registry.all().empty()) {
    std::string where;
    for (const auto& d : registry.searched()) where += " " + d.string();
    spdlog::warn("no plugins found; searched:{}", where);
  }
  return kExitOk;
}

void print_table_spec(const TableSpec& t) {
  std::cout << "  " << t.name << " (" << row_kind_name(t.row_kind) << " table"
            << (t.optional ? ", optional" : "") << ")" << (t.doc.empty() ? "" : ": " + t.doc)
            << "\n";
  for (const auto& c : t.columns)
    std::cout << "    " << c.name << "  " << shape_name(c.shape) << " " << dtype_name(c.dtype)
              << (c.unit.empty() ? "" : " [" + c.unit + "]") << (c.required ? "" : " (optional)")
              << (c.doc.empty() ? "" : "  " + c.doc) << "\n";
}

int cmd_describe(const std::string& id, const std::vector<std::string>& extra) {
  PluginRegistry registry;
  load_registry(registry, extra);
  const PluginMeasure* m = nullptr;
  try {
    m = &registry.get(id);
  } catch (const PluginLoadError& e) {
    spdlog::error("{}", e.what());
    return kExitPluginLoad;  // README "Exit codes": a plugin not found at load time
  }
  const auto& s = m->spec;
  std::cout << s.id << " " << s.version << " by " << s.author << "\n"
            << s.summary << "\n\n"
            << s.doc << "\n\nlibrary: " << m->library->path.string() << "\n\nparameters:\n";
  for (const auto& p : s.params) {
    std::cout << "  " << p.name << "  " << param_type_name(p.type) << ", default "
              << param_value_text(p.default_value);
    if (!p.unit.empty()) std::cout << " [" << p.unit << "]";
    if (p.min || p.max)
      std::cout << ", range [" << (p.min ? param_value_text(*p.min) : "-inf") << ", "
                << (p.max ? param_value_text(*p.max) : "inf") << "]";
    if (!p.choices.empty()) {
      std::cout << ", one of";
      for (const auto& c : p.choices) std::cout << " " << c;
    }
    std::cout << "\n      " << p.doc << "\n";
  }
  if (s.params.empty()) std::cout << "  none\n";
  std::cout << "\ninputs:\n";
  for (const auto& t : s.inputs) print_table_spec(t);
  std::cout << "\noutputs:\n";
  for (const auto& t : s.outputs) print_table_spec(t);
  if (!s.summary_outputs.empty()) {
    std::cout << "\nsummary outputs (across frames):\n";
    for (const auto& t : s.summary_outputs) print_table_spec(t);
  }
  if (!s.figures.empty()) {
    std::cout << "\nfigures (drawn by the report):\n";
    for (const auto& f : s.figures) {
      std::string cols;
      for (const auto& c : f.columns) cols += (cols.empty() ? "" : ", ") + c;
      std::cout << "  " << f.name << "  " << figure_kind_name(f.kind) << " of " << f.table << ": "
                << cols << (f.x.empty() ? "" : " against " + f.x) << "\n      " << f.title << "\n";
    }
  }
  for (const auto& p : s.polygons)
    std::cout << "\npolygons: the rows of " << p.cells << " (corners in " << p.vertices << ")\n";
  return kExitOk;
}

int cmd_inspect(const fs::path& file, const std::string& format) {
  std::unique_ptr<io::TrajectorySource> src;
  try {
    src = io::open_source(format, file);
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return kExitUsage;
  } catch (const Error& e) {
    spdlog::error("{}", e.what());
    return kExitInput;
  }
  const auto& info = src->info();
  std::cout << "file: " << info.path << "\nformat: " << info.format << "\ndimension: " << info.dim
            << "\nframes: " << info.frames << "\nparticle columns:";
  for (const auto& c : info.particle_columns)
    std::cout << " " << c.name << "(" << shape_name(c.shape) << " " << dtype_name(c.dtype) << ")";
  std::cout << "\ncontacts: " << (info.has_contacts ? "yes" : "no");
  for (const auto& c : info.contact_columns) std::cout << " " << c.name;
  std::cout << "\ncell velocity gradient: " << (info.has_cell_velocity_gradient ? "yes" : "no")
            << "\nunits: " << (info.units.empty() ? "not declared" : info.units) << "\n";
  try {
    io::ColumnRequest req;
    req.all = false;
    req.contacts = info.has_contacts;
    std::cout << "frame\tstep\ttime\tparticles\tcontacts\tcell (h row by row)\n";
    for (std::int64_t k = 0; k < info.frames; ++k) {
      const Frame f = src->read(k, req);
      std::cout << k << "\t" << f.info.step << "\t" << f.info.time << "\t" << f.particles.rows()
                << "\t" << (f.contacts ? std::to_string(f.contacts->rows()) : "-") << "\t";
      for (int p = 0; p < info.dim; ++p)
        for (int q = 0; q < info.dim; ++q)
          std::cout << f.info.cell.h()(p, q) << (p == info.dim - 1 && q == info.dim - 1 ? "" : " ");
      std::cout << "\n";
    }
  } catch (const Error& e) {
    spdlog::error("{}", e.what());
    return kExitInput;
  }
  return kExitOk;
}

int cmd_convert(const ConvertOptions& o) {
  try {
    const ConvertReport r = convert(o);
    spdlog::info("{} frames written to {}{}", r.frames, o.out.string(),
                 r.contacts_out.empty() ? "" : " and " + r.contacts_out.string());
    return kExitOk;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return exit_code_of(e);
  }
}

}  // namespace

namespace {

int granpipe_main(int argc, char** argv) {
  CLI::App app{"granpipe: heterogeneity analysis of granular (DEM) trajectories", "granpipe"};
  app.set_version_flag("--version", std::string("granpipe ") + GRANPIPE_VERSION_STRING);
  app.require_subcommand(1);
  app.fallthrough();  // -v/-q may follow the subcommand
  int verbose = 0;
  bool quiet = false;
  app.add_flag("-v,--verbose", verbose, "More messages (debug)");
  app.add_flag("-q,--quiet", quiet, "Only warnings and errors; no progress");

  auto* run = app.add_subcommand("run", "Run a pipeline file");
  RunCommand rc;
  std::string pipeline, out;
  run->add_option("pipeline", pipeline, "The pipeline YAML file")->required();
  run->add_option("--out", out, "Results directory (overrides output.dir)");
  run->add_option("-j,--jobs", rc.jobs, "Frames in parallel (default: all cores; at most 1024)")
      ->check(thread_count(0, 1024));
  run->add_flag("--resume", rc.resume, "Continue an interrupted run, skipping finished frames");
  run->add_option("--plugin-path", rc.plugin_paths,
                  "Plugin directories searched before the pipeline's plugin_path (repeatable)");
  run->add_flag("--wait", rc.wait,
                "Wait for another granpipe writing into the same output directory, instead of "
                "refusing (exit 2)");

  std::vector<std::string> extra_paths;
  auto* plugins =
      app.add_subcommand("plugins", "List the plugins found (id, version, summary, file)");
  plugins->add_option("--plugin-path", extra_paths, "Extra plugin directories");
  auto* describe = app.add_subcommand("describe", "Describe a plugin: parameters, inputs, outputs");
  std::string plugin_id;
  describe->add_option("plugin", plugin_id, "Plugin id")->required();
  describe->add_option("--plugin-path", extra_paths, "Extra plugin directories");
  auto* inspect = app.add_subcommand("inspect", "Show a trajectory's frames, columns and cell");
  std::string file, format = "auto";
  inspect->add_option("file", file, "Trajectory file")->required();
  inspect->add_option("--format", format, "Format (default: from the extension)");

  auto* simulate = app.add_subcommand(
      "simulate", "Run a DEM scene (sim/README.md): writes its H5MD trajectory and thermo CSV");
  std::string scene_file, sim_out;
  simulate->add_option("scene", scene_file, "The scene YAML file")->required();
  simulate->add_option("--out", sim_out, "Folder for the outputs (default: the current one)");
  int sim_threads = 0;
  simulate
      ->add_option(
          "-j,--threads", sim_threads,
          "Threads (default: the scene's `threads`, else all cores as for run, at most one "
          "per 5,000 particles); "
          "results are reproducible for a given count")
      ->check(thread_count(1, 256));
  bool sim_resume = false, sim_wait = false;
  simulate->add_flag("--wait", sim_wait,
                     "Wait for another granpipe writing into the same folder, instead of "
                     "refusing (exit 2)");
  simulate->add_flag("--resume", sim_resume,
                     "Continue from the last checkpoint (output.checkpoint_every) of a run that "
                     "was stopped; the outputs equal an uninterrupted run's");
  auto* conv = app.add_subcommand(
      "convert",
      "Convert a trajectory: LAMMPS/LIGGGHTS dumps <-> H5MD (by OUT's extension: .h5/.h5md or "
      ".dump/.lammpstrj)");
  ConvertOptions copt;
  std::string conv_in, conv_out, conv_contacts;
  bool no_contacts = false;
  conv->add_option("in", conv_in,
                   "A trajectory file, or a YAML file with a source: block (contact dumps, "
                   "column maps, frames)")
      ->required();
  conv->add_option("out", conv_out, "The file to write")->required();
  conv->add_option("--contacts-out", conv_contacts,
                   "LAMMPS output: the dump local for contacts (default: OUT with .contacts "
                   "before the extension)");
  conv->add_option("--format", copt.format, "Format of IN (default: from the extension)");
  conv->add_flag("--no-contacts", no_contacts, "Write particles only");
  conv->add_option("--as-3d", copt.as_3d,
                   "Write a 2D trajectory as a 3D slab THICKNESS thick (z = 0, not periodic), "
                   "for readers that take only 3D boxes (MDAnalysis); THICKNESS in IN's units")
      ->check(CLI::PositiveNumber);
  conv->add_option("--units", copt.units,
                   "The unit style IN's numbers are in, as LAMMPS names it (" +
                       granpipe::io::unit_style_names() +
                       "), where IN does not say (a LAMMPS dump) or is reduced (lj); H5MD "
                       "output records it");
  conv->add_option("--to-units", copt.to_units,
                   "Rescale every dimensioned number into this unit style (real: what "
                   "MDAnalysis reads with its defaults)");

  // `granpipe help [SUBCOMMAND]`, as git and cargo have it: exactly `granpipe SUBCOMMAND --help`.
  std::vector<const char*> help_args;
  if (argc >= 2 && std::string(argv[1]) == "help") {
    if (argc > 2 && !unknown_subcommand(app, 2, argv + 1)) {
      help_args = {argv[0], argv[2], "--help"};
    } else if (argc > 2) {
      std::cerr << "granpipe help: no subcommand '" << argv[2]
                << "' (granpipe --help lists them)\n";
      return kExitUsage;
    } else {
      help_args = {argv[0], "--help"};
    }
    argc = static_cast<int>(help_args.size());
    argv = const_cast<char**>(help_args.data());
  }
  if (const auto unknown = unknown_subcommand(app, argc, argv)) {
    std::cerr << "granpipe: " << *unknown << "\n";
    return kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitUsage;
  }
  setup_logging(verbose, quiet);
  spdlog::debug("{}", allocator_policy_summary());
  std::string cmdline;
  for (int k = 0; k < argc; ++k) cmdline += (k ? " " : "") + std::string(argv[k]);
  if (*run) {
    rc.pipeline = pipeline;
    rc.out = out;
    rc.quiet = quiet;
    rc.cmdline = cmdline;
    return cmd_run(rc);
  }
  if (*plugins) return cmd_plugins(extra_paths);
  if (*describe) return cmd_describe(plugin_id, extra_paths);
  if (*inspect) return cmd_inspect(file, format);
  if (*simulate)
    return cmd_simulate({scene_file, sim_out, sim_threads, sim_resume, quiet, sim_wait, cmdline});
  if (*conv) {
    copt.in = conv_in;
    copt.out = conv_out;
    copt.contacts_out = conv_contacts;
    copt.contacts = !no_contacts;
    copt.progress = !quiet;
    return cmd_convert(copt);
  }
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  // The subcommands that go through frames start again with huge pages (an argument of that
  // name; a file called `run` costs one needless exec). Before MPI and threads.
  bool frames = false;
  for (int k = 1; k < argc; ++k)
    frames = frames || std::string(argv[k]) == "run" || std::string(argv[k]) == "simulate";
  apply_allocator_policy(argv, frames);
  Ranks::init(&argc, &argv);  // under mpirun: MPI, before anything reads argv
  const int rc = granpipe_main(argc, argv);
  Ranks::finalize();
  return rc;
}
