#include "runner.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "granpipe/version.hpp"
#include "measure_instance.hpp"
#include "progress.hpp"
#include "results_store.hpp"
#include "sha256.hpp"

namespace fs = std::filesystem;

namespace granpipe {

namespace {

std::string now_iso() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string hostname() {
  char buf[256] = {};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

/// Each input's SHA-256 ("unreadable" when it cannot be read), computed once a run: it
/// identifies the run for --resume and goes into the provenance.
std::vector<std::string> input_hashes(const io::SourceInfo& info) {
  std::vector<std::string> h;
  for (const auto& path : info.inputs) {
    try {
      h.push_back(sha256_file(path));
    } catch (const std::exception&) {
      h.push_back("unreadable");
    }
  }
  return h;
}

/// Identifies a run for --resume: the pipeline text, each input's path and content (a touch
/// that changes only the mtime is the same run), and each node's plugin build (id, version and
/// the library's SHA-256: results of two builds are never mixed).
std::string run_id(const PipelineSpec& spec, const io::SourceInfo& info,
                   const std::vector<std::string>& hashes, const Dag& dag) {
  std::string key = spec.text;
  for (std::size_t k = 0; k < info.inputs.size(); ++k)
    key += "\n" + info.inputs[k] + "\n" + hashes[k];
  for (const auto& n : dag.nodes) {
    key += "\n" + n.name + " " + n.measure->spec.id + " " + n.measure->spec.version + " ";
    try {
      key += sha256_file(n.measure->library->path);
    } catch (const std::exception&) {
      key += "unreadable";
    }
  }
  return sha256_hex(key);
}

/// Checks a node's output table against the frame and against itself: a per-particle or
/// per-contact table has a row for each of the frame's, and every column as many rows as its
/// table and the components its shape has in the frame's dimension. A plugin can break
/// these (it owns the tables it makes); the host refuses them before they are stored.
void check_shape(const DagNode& node, const TableSpec& decl, const Table& t, const Frame& frame) {
  const std::string what = "plugin '" + node.measure->spec.id + "' output '" + decl.name + "'";
  const std::size_t want = decl.row_kind == RowKind::kParticle ? frame.particles.rows()
                           : decl.row_kind == RowKind::kContact && frame.contacts
                               ? frame.contacts->rows()
                               : t.rows();
  if (t.rows() != want)
    throw ComputeError(what + " has " + std::to_string(t.rows()) + " rows; the frame has " +
                       std::to_string(want) + " " + std::string(row_kind_name(decl.row_kind)) +
                       " rows");
  for (const Column& c : t.columns()) {
    if (c.rows() != t.rows() || c.size_bytes() != t.rows() *
                                                      static_cast<std::size_t>(c.components()) *
                                                      dtype_size(c.dtype()))
      throw ComputeError(what + " column '" + c.name() + "' has " + std::to_string(c.rows()) +
                         " rows (" + std::to_string(c.size_bytes()) + " bytes); its table has " +
                         std::to_string(t.rows()));
    if (c.shape() != Shape::kScalar &&
        c.components() != shape_components(c.shape(), frame.info.dim))
      throw ComputeError(what + " column '" + c.name() + "' has " + std::to_string(c.components()) +
                         " components; a " + std::string(shape_name(c.shape())) + " in " +
                         std::to_string(frame.info.dim) + "D has " +
                         std::to_string(shape_components(c.shape(), frame.info.dim)));
  }
}

/// Warns once per key (node and column) in a run: a statistic that is NaN by definition
/// (beyond a graph's diameter, at isotropy) would otherwise warn on every frame.
using WarnOnce = std::function<void(const std::string& key, const std::string& message)>;

/// NaN and inf in a float column: an error where the column is declared `finite`, else a
/// warning naming node, frame and column (the first frame it happens on).
void check_finite(const DagNode& node, const TableSpec& decl, const Table& t, const Frame& frame,
                  const WarnOnce& warn) {
  for (const Column& c : t.columns()) {
    if (c.dtype() != DType::kFloat64) continue;
    std::size_t bad = 0;
    for (const double v : c.values<double>()) bad += !std::isfinite(v);
    if (!bad) continue;
    bool finite = false;
    for (const auto& cs : decl.columns) finite |= cs.name == c.name() && cs.finite;
    const std::string msg = "node '" + node.name + "' (plugin '" + node.measure->spec.id +
                            "'), frame " + std::to_string(frame.info.index) + ": " +
                            std::to_string(bad) + " of " +
                            std::to_string(c.values<double>().size()) + " values of " + decl.name +
                            "." + c.name() + " are NaN or inf";
    if (finite) throw ComputeError(msg + " (the column is declared finite)");
    warn(node.name + "/" + decl.name + "." + c.name(), msg + " (said once per column)");
  }
}

/// Checks that a node produced every declared output with its declared columns.
void check_outputs(const DagNode& node, const OutputTables& out, const Frame& frame,
                   const WarnOnce& warn) {
  for (const auto& decl : node.measure->spec.outputs) {
    const Table* t = out.find(decl.name);
    if (!t)
      throw InternalError("plugin '" + node.measure->spec.id +
                          "' did not produce its declared output '" + decl.name + "'");
    if (t->row_kind() != decl.row_kind)
      throw InternalError("plugin '" + node.measure->spec.id + "' output '" + decl.name +
                          "' is a " + std::string(row_kind_name(t->row_kind())) +
                          " table, declared " + std::string(row_kind_name(decl.row_kind)));
    if (decl.row_kind == RowKind::kFrame && t->rows() != 1)
      throw InternalError("plugin '" + node.measure->spec.id + "' output '" + decl.name +
                          "' must have exactly one row");
    for (const auto& c : decl.columns) {
      const Column* col = t->find(c.name);
      if (!col) {
        if (c.required)
          throw InternalError("plugin '" + node.measure->spec.id + "' output '" + decl.name +
                              "' lacks declared column '" + c.name + "'");
        continue;
      }
      if (col->dtype() != c.dtype)
        throw InternalError("plugin '" + node.measure->spec.id + "' output '" + decl.name + "." +
                            c.name + "' is " + std::string(dtype_name(col->dtype())) +
                            ", declared " + std::string(dtype_name(c.dtype)));
    }
    check_shape(node, decl, *t, frame);
    check_finite(node, decl, *t, frame, warn);
  }
}

struct Task {
  std::int64_t position;
  Frame frame;
};

}  // namespace

RunReport run_pipeline(const PipelineSpec& spec, const Dag& dag, io::TrajectorySource& source,
                       const RunOptions& options) {
  RunReport report;
  const std::string started = now_iso();
  const auto& info = source.info();

  // The frame selection.
  std::vector<std::int64_t> selection;
  const std::int64_t stop = std::min(spec.source.stop.value_or(info.frames), info.frames);
  for (std::int64_t k = spec.source.start; k < stop; k += spec.source.step) selection.push_back(k);
  report.frames_total = static_cast<std::int64_t>(selection.size());

  const fs::path out_dir = options.out_dir.empty() ? spec.output.dir : options.out_dir;
  const std::vector<std::string> hashes = input_hashes(info);
  ResultsStore store(out_dir, run_id(spec, info, hashes, dag), options.resume);
  const auto already = store.finished();

  // What each node stores per frame: its written outputs, plus all outputs when it has a
  // reduction (a resumed run re-accumulates finished frames from them).
  std::vector<bool> has_reduction(dag.nodes.size(), false);
  std::vector<std::unique_ptr<MeasureInstance>> main_instances;
  for (size_t k = 0; k < dag.nodes.size(); ++k) {
    main_instances.push_back(
        std::make_unique<MeasureInstance>(*dag.nodes[k].measure, dag.nodes[k].params));
    has_reduction[k] = main_instances.back()->make_reduction() != nullptr;
  }
  auto stored_ports = [&](size_t k) {
    std::vector<std::string> ports = dag.nodes[k].written_outputs;
    if (has_reduction[k])
      for (const auto& o : dag.nodes[k].measure->spec.outputs)
        if (std::find(ports.begin(), ports.end(), o.name) == ports.end()) ports.push_back(o.name);
    return ports;
  };

  // Per-frame reductions, merged in frame order at the end.
  std::mutex mu;
  std::map<std::int64_t, std::vector<std::unique_ptr<ReductionHandle>>> reductions;
  std::vector<std::string> failures;
  std::atomic<bool> stop_reading{false};
  std::atomic<std::int64_t> done{static_cast<std::int64_t>(0)};

  for (auto pos : already) {
    if (pos >= report.frames_total) continue;
    ++report.frames_resumed;
    if (std::none_of(has_reduction.begin(), has_reduction.end(), [](bool b) { return b; }))
      continue;
    const FrameRecordData rec = store.read_frame(pos);
    auto& rs = reductions[pos];
    rs.resize(dag.nodes.size());
    for (size_t k = 0; k < dag.nodes.size(); ++k) {
      if (!has_reduction[k]) continue;
      auto it = std::find_if(rec.nodes.begin(), rec.nodes.end(),
                             [&](const auto& n) { return n.first == dag.nodes[k].name; });
      if (it == rec.nodes.end())
        throw InputError("resume: finished frame " + std::to_string(pos) + " lacks node '" +
                         dag.nodes[k].name + "'");
      rs[k] = main_instances[k]->make_reduction();
      rs[k]->accumulate(rec.info, it->second);
    }
  }
  if (report.frames_resumed > 0)
    spdlog::info("resume: {} of {} frames already finished", report.frames_resumed,
                 report.frames_total);

  const int jobs =
      options.jobs > 0 ? options.jobs : std::max(1u, std::thread::hardware_concurrency());
  std::deque<Task> queue;
  std::condition_variable cv_work, cv_space;
  bool no_more = false;
  const size_t max_queued = static_cast<size_t>(2 * jobs);
  Progress progress("frames", report.frames_total, options.progress);
  done = report.frames_resumed;
  progress.update(done);

  std::set<std::string> warned;
  const WarnOnce warn_once = [&](const std::string& key, const std::string& message) {
    std::lock_guard<std::mutex> lk(mu);
    if (warned.insert(key).second) spdlog::warn("{}", message);
  };
  auto worker = [&]() {
    std::vector<std::unique_ptr<MeasureInstance>> inst;
    for (const auto& n : dag.nodes)
      inst.push_back(std::make_unique<MeasureInstance>(*n.measure, n.params));
    while (true) {
      Task task;
      {
        std::unique_lock<std::mutex> lk(mu);
        cv_work.wait(lk, [&] { return !queue.empty() || no_more; });
        if (queue.empty()) return;
        task = std::move(queue.front());
        queue.pop_front();
      }
      cv_space.notify_one();
      // Frames already read are computed even after a failure: they are independent, and
      // every finished frame is kept. The failure only stops the reading of new frames.
      std::vector<OutputTables> outs(dag.nodes.size());
      std::vector<std::unique_ptr<ReductionHandle>> reds(dag.nodes.size());
      size_t k = 0;
      try {
        for (; k < dag.nodes.size(); ++k) {
          const DagNode& node = dag.nodes[k];
          InputTables in;
          for (const auto& ri : node.inputs) {
            if (ri.producer < 0) {
              if (ri.output == "particles")
                in.set(ri.port, &task.frame.particles);
              else if (task.frame.contacts)
                in.set(ri.port, &*task.frame.contacts);
              else
                throw ComputeError("the frame has no contact table");
            } else {
              in.set(ri.port, outs[ri.producer].find(ri.output));
            }
          }
          inst[k]->compute(task.frame.info, in, outs[k]);
          check_outputs(node, outs[k], task.frame, warn_once);
          if (has_reduction[k]) {
            reds[k] = inst[k]->make_reduction();
            reds[k]->accumulate(task.frame.info, outs[k]);
          }
        }
        std::vector<NodeOutputs> to_store;
        for (size_t n = 0; n < dag.nodes.size(); ++n)
          to_store.push_back({dag.nodes[n].name, &outs[n], stored_ports(n)});
        store.write_frame({task.position, task.frame.info}, to_store);
        std::lock_guard<std::mutex> lk(mu);
        reductions[task.position] = std::move(reds);
        ++report.frames_computed;
      } catch (const std::exception& e) {
        const std::string where = k < dag.nodes.size()
                                      ? "node '" + dag.nodes[k].name + "' (plugin '" +
                                            dag.nodes[k].measure->spec.id + "')"
                                      : std::string("writing results");
        const std::string msg =
            where + " failed on frame " + std::to_string(task.frame.info.index) + " (step " +
            std::to_string(task.frame.info.step) + ") of " + info.path + ": " + e.what();
        std::lock_guard<std::mutex> lk(mu);
        failures.push_back(msg);
        stop_reading = true;
      }
      ++done;
    }
  };

  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t) threads.emplace_back(worker);
  std::optional<std::string> read_error;
  for (std::int64_t pos = 0; pos < report.frames_total && !stop_reading; ++pos) {
    if (already.count(pos)) continue;
    Task task{pos, {}};
    try {
      task.frame = source.read(selection[pos], dag.columns);
    } catch (const std::exception& e) {
      read_error = e.what();
      stop_reading = true;
      break;
    }
    std::unique_lock<std::mutex> lk(mu);
    cv_space.wait(lk, [&] { return queue.size() < max_queued; });
    queue.push_back(std::move(task));
    lk.unlock();
    cv_work.notify_one();
    progress.update(done);
  }
  {
    std::lock_guard<std::mutex> lk(mu);
    no_more = true;
  }
  cv_work.notify_all();
  while (true) {  // keep the bar moving while workers drain the queue
    bool all_done;
    {
      std::lock_guard<std::mutex> lk(mu);
      all_done = queue.empty();
    }
    progress.update(done);
    if (all_done) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& t : threads) t.join();
  progress.update(done);
  progress.finish();

  // Reductions, merged in frame order (same result for any -j).
  std::vector<NodeLayout> layout;
  for (size_t k = 0; k < dag.nodes.size(); ++k) {
    NodeLayout nl;
    nl.node = dag.nodes[k].name;
    for (const auto& o : dag.nodes[k].written_outputs) {
      const auto& outs = dag.nodes[k].measure->spec.outputs;
      auto it =
          std::find_if(outs.begin(), outs.end(), [&](const TableSpec& t) { return t.name == o; });
      nl.written.emplace_back(o, it->row_kind);
    }
    if (has_reduction[k] && !dag.nodes[k].written_outputs.empty()) {
      std::unique_ptr<ReductionHandle> total;
      try {
        for (auto& [pos, rs] : reductions) {
          if (rs.size() <= k || !rs[k]) continue;
          if (!total)
            total = std::move(rs[k]);
          else
            total->merge(*rs[k]);
        }
        if (total) nl.summary = total->finish();
      } catch (const std::exception& e) {
        failures.push_back("node '" + nl.node + "' (plugin '" + dag.nodes[k].measure->spec.id +
                           "') failed in its reduction: " + e.what());
      }
    }
    layout.push_back(std::move(nl));
  }

  Provenance prov;
  prov.attrs["granpipe_version"] = GRANPIPE_VERSION_STRING;
  prov.attrs["host"] = hostname();
  prov.attrs["start_time"] = started;
  prov.attrs["end_time"] = now_iso();
  prov.attrs["pipeline_file"] = spec.file.string();
  prov.attrs["command_line"] = options.command_line;
  prov.attrs["source_format"] = info.format;
  prov.attrs["rates"] = info.rates;
  prov.attrs["mean_field"] = info.mean_field;
  prov.attrs["frames_selected"] = std::to_string(report.frames_total);
  prov.pipeline_text = spec.text;
  for (std::size_t k = 0; k < info.inputs.size(); ++k) {
    Provenance::Input in;
    in.path = fs::absolute(info.inputs[k]).string();
    std::error_code ec;
    in.size = fs::file_size(info.inputs[k], ec);
    in.sha256 = hashes[k];
    prov.inputs.push_back(in);
  }
  for (const auto& n : dag.nodes) {
    Provenance::Plugin p{
        n.name, n.measure->spec.id, n.measure->spec.version, n.measure->library->path.string(), {}};
    for (const auto& [k, v] : n.params.all()) p.params[k] = param_value_text(v);
    prov.plugins.push_back(p);
  }
  if (read_error) failures.insert(failures.begin(), *read_error);
  store.assemble(layout, prov, failures, spec.output.csv);

  if (read_error) {
    report.exit_code = kExitInput;
    report.error = *read_error;
  } else if (!failures.empty()) {
    report.exit_code = kExitNodeFailed;
    report.error = failures.front();
  } else {
    store.discard_partial();
  }
  return report;
}

}  // namespace granpipe
