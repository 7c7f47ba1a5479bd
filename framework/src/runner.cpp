#include "runner.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "allocator_policy.hpp"
#include "collective.hpp"
#include "granpipe/mean_field.hpp"
#include "granpipe/version.hpp"
#include "measure_instance.hpp"
#include "memory_probe.hpp"
#include "output_checks.hpp"
#include "progress.hpp"
#include "rank_status.hpp"
#include "ranks.hpp"
#include "results_store.hpp"
#include "run_costs.hpp"
#include "run_order.hpp"
#include "sha256.hpp"

namespace fs = std::filesystem;

namespace granpipe {

namespace {

/// UTC to the millisecond (ISO 8601): a run of under a second has a start and an end that
/// differ, as the report shows them.
std::string now_iso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()) % 1000;
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", std::gmtime(&t));
  char out[80];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms.count()));
  return out;
}

std::string hostname() {
  char buf[256] = {};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

/// Each input's SHA-256 ("unreadable" when it cannot be read), computed once a run: it
/// identifies the run for --resume and goes into the provenance.
std::string input_hash(const std::string& path) {
  try {
    return sha256_file(path);
  } catch (const std::exception&) {
    return "unreadable";
  }
}

/// The inputs' hashes, shared among the ranks: input k is hashed by rank k mod N (a 10 GB
/// input is read once for it, not once per rank, and two inputs take half the time on two
/// ranks); the root collects them and every rank gets all.
std::vector<std::string> shared_input_hashes(const io::SourceInfo& info, const Ranks& ranks) {
  const std::size_t n = info.inputs.size();
  std::vector<std::string> h(n, "unreadable");
  if (!ranks.many()) {
    for (std::size_t k = 0; k < n; ++k) h[k] = input_hash(info.inputs[k]);
    return h;
  }
  std::string mine;
  for (std::size_t k = 0; k < n; ++k)
    if (ranks.owns(static_cast<long long>(k)))
      mine += std::to_string(k) + " " + input_hash(info.inputs[k]) + "\n";
  std::string joined;
  for (const auto& part : ranks.gather(mine)) joined += part;
  joined = ranks.broadcast(joined);
  std::istringstream lines(joined);
  std::size_t k = 0;
  std::string hash;
  while (lines >> k >> hash)
    if (k < n) h[k] = hash;
  return h;
}

/// Identifies a run for --resume: the pipeline text and each input's path and content (a
/// touch that changes only the mtime is the same run). Plugin builds are not in it: they are
/// recorded per node and frame, and a resume recomputes what another build computed.
std::string run_id(const PipelineSpec& spec, const io::SourceInfo& info,
                   const std::vector<std::string>& hashes) {
  std::string key = spec.text;
  for (std::size_t k = 0; k < info.inputs.size(); ++k)
    key += "\n" + info.inputs[k] + "\n" + hashes[k];
  return sha256_hex(key);
}

/// Each node's plugin build: id, version and the library's SHA-256. Stored with every node's
/// result on every frame, so results of two builds are never mixed.
std::vector<std::string> node_builds(const Dag& dag) {
  std::map<std::string, std::string> library_hash;
  std::vector<std::string> builds;
  for (const auto& n : dag.nodes) {
    const std::string lib = n.measure->library->path.string();
    auto it = library_hash.find(lib);
    if (it == library_hash.end()) {
      std::string h;
      try {
        h = sha256_file(lib);
      } catch (const std::exception&) {
        h = "unreadable";
      }
      it = library_hash.emplace(lib, h).first;
    }
    builds.push_back(n.measure->spec.id + " " + n.measure->spec.version + " " + it->second);
  }
  return builds;
}

/// What --resume computes again on a finished frame: a node with no result there, a failed
/// one, one another plugin build computed, and every node fed by one of those.
std::vector<bool> nodes_to_redo(const Dag& dag, const std::vector<std::string>& builds,
                                const FrameRecordData& rec) {
  std::vector<bool> redo(dag.nodes.size());
  for (std::size_t k = 0; k < dag.nodes.size(); ++k) {
    const NodeRecord* nr = rec.find(dag.nodes[k].name);
    redo[k] = !nr || !nr->failure.empty() || nr->build != builds[k];
    for (const auto& ri : dag.nodes[k].inputs)
      if (ri.producer >= 0 && redo[static_cast<std::size_t>(ri.producer)]) redo[k] = true;
  }
  return redo;
}

/// The nodes to run for `redo`: those, and every node they take an input from.
std::vector<bool> nodes_to_run(const Dag& dag, std::vector<bool> redo) {
  for (std::size_t k = dag.nodes.size(); k-- > 0;)
    if (redo[k])
      for (const auto& ri : dag.nodes[k].inputs)
        if (ri.producer >= 0) redo[static_cast<std::size_t>(ri.producer)] = true;
  return redo;
}

struct Task {
  std::int64_t position;
  Frame frame;
  std::vector<bool> redo;  ///< resume: the nodes to compute again (empty: all of them)
  double read_seconds = std::numeric_limits<double>::quiet_NaN();
};

/// One frame through the DAG: runs the nodes `run` marks (all when empty), in `order`
/// (run_order.hpp). A node that throws or whose outputs the host refuses fails alone, and so
/// does every node fed by it; the rest go on. failure[k] says why node k has no result.
/// cost[k] is what node k took (memory measured only when `probe_memory`: one worker thread).
struct FrameResult {
  std::vector<OutputTables> outs;
  std::vector<std::string> failure;
  std::vector<NodeCost> cost;
};

/// Called after each node k in the run order, run or not, with what the frame has so far; it
/// may free the outputs of nodes no later node reads (freed_after, run_order.hpp).
using AfterNode = std::function<void(FrameResult&, std::size_t k)>;

void compute_frame(const Dag& dag, const std::vector<std::size_t>& order,
                   std::vector<std::unique_ptr<MeasureInstance>>& inst, const Frame& frame,
                   const std::vector<bool>& run, const std::string& source_path,
                   const FirstTime& first, bool probe_memory, const AfterNode& after) {
  FrameResult r{std::vector<OutputTables>(dag.nodes.size()),
                std::vector<std::string>(dag.nodes.size()),
                std::vector<NodeCost>(dag.nodes.size())};
  std::optional<Table> mean_field;  // the frame's `mean_field` table, made when asked for
  for (std::size_t q = 0; q < order.size(); after(r, order[q]), ++q) {
    const std::size_t k = order[q];
    if (!run.empty() && !run[k]) continue;
    const DagNode& node = dag.nodes[k];
    const std::string where = "node '" + node.name + "' (plugin '" + node.measure->spec.id +
                              "') failed on frame " + std::to_string(frame.info.index) + " (step " +
                              std::to_string(frame.info.step) + ") of " + source_path + ": ";
    for (const auto& ri : node.inputs)
      if (ri.producer >= 0 && !r.failure[static_cast<std::size_t>(ri.producer)].empty()) {
        r.failure[k] = where + "its input '" + ri.port + "' comes from node '" +
                       dag.nodes[static_cast<std::size_t>(ri.producer)].name +
                       "', which failed on this frame";
        break;
      }
    if (!r.failure[k].empty()) continue;
    const auto t0 = std::chrono::steady_clock::now();
    const std::int64_t base =
        probe_memory && memory::reset_peak() ? memory::resident_bytes() : std::int64_t{-1};
    try {
      InputTables in;
      for (const auto& ri : node.inputs) {
        if (ri.producer >= 0)
          in.set(ri.port, r.outs[static_cast<std::size_t>(ri.producer)].find(ri.output));
        else if (ri.output == "particles")
          in.set(ri.port, &frame.particles);
        else if (ri.output == kMeanFieldTable)
          in.set(ri.port,
                 &(mean_field ? *mean_field : mean_field.emplace(mean_field_table(frame.info))));
        else if (frame.contacts)
          in.set(ri.port, &*frame.contacts);
        else
          throw ComputeError("the frame has no contact table");
      }
      inst[k]->compute(frame.info, in, r.outs[k]);
      check_outputs(node, r.outs[k], frame, first);
    } catch (const std::exception& e) {
      r.failure[k] = where + e.what();
      r.outs[k] = OutputTables();
    }
    r.cost[k].seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (const std::int64_t peak = base >= 0 ? memory::peak_bytes() : -1; peak >= 0) {
      r.cost[k].peak_bytes = std::max<std::int64_t>(0, peak - base);
      r.cost[k].base_bytes = base;
    }
  }
}

}  // namespace

RunReport run_pipeline(const PipelineSpec& spec, const Dag& dag, io::TrajectorySource& source,
                       const RunOptions& options) {
  RunReport report;
  const std::string started = now_iso();
  const auto& info = source.info();
  const std::size_t N = dag.nodes.size();

  // The frame selection.
  std::vector<std::int64_t> selection;
  const std::int64_t stop = std::min(spec.source.stop.value_or(info.frames), info.frames);
  for (std::int64_t k = spec.source.start; k < stop; k += spec.source.step) selection.push_back(k);
  report.frames_total = static_cast<std::int64_t>(selection.size());

  const Ranks one;
  const Ranks& ranks = options.ranks ? *options.ranks : one;
  const fs::path out_dir = options.out_dir.empty() ? spec.output.dir : options.out_dir;
  const std::vector<std::string> hashes = shared_input_hashes(info, ranks);
  const std::vector<std::string> builds = node_builds(dag);
  // The root clears .partial (or checks that it is this run's) before the others join it.
  std::optional<ResultsStore> opened;
  root_first(ranks, [&] {
    opened.emplace(out_dir, run_id(spec, info, hashes), options.resume || !ranks.root());
  });
  ResultsStore& store = *opened;
  if (store.complete()) {
    spdlog::info("resume: {} is complete; only its products are made again",
                 (out_dir / "results.h5").string());
    report.frames_resumed = report.frames_total;
    return report;
  }

  // What each node stores per frame: its written outputs, plus all outputs when it has a
  // reduction (a resumed run re-accumulates finished frames from them).
  std::vector<bool> has_reduction(N, false);
  std::vector<std::unique_ptr<MeasureInstance>> main_instances;
  on_all_ranks(ranks, [&] {  // a plugin that throws here ends every rank, not just this one
    for (size_t k = 0; k < N; ++k) {
      main_instances.push_back(
          std::make_unique<MeasureInstance>(*dag.nodes[k].measure, dag.nodes[k].params));
      has_reduction[k] = main_instances.back()->make_reduction() != nullptr;
    }
  });
  auto stored_ports = [&](size_t k) {
    std::vector<std::string> ports = dag.nodes[k].written_outputs;
    if (has_reduction[k])
      for (const auto& o : dag.nodes[k].measure->spec.outputs)
        if (std::find(ports.begin(), ports.end(), o.name) == ports.end()) ports.push_back(o.name);
    return ports;
  };
  // A node's reduction of one frame's outputs (each thread asks its own instances).
  auto reduce = [&](MeasureInstance& mi, std::size_t k, const FrameInfo& fi,
                    const OutputTables& o) {
    std::unique_ptr<ReductionHandle> red;
    if (has_reduction[k]) {
      red = mi.make_reduction();
      red->accumulate(fi, o);
    }
    return red;
  };

  // Per-frame reductions, merged in frame order at the end.
  std::mutex mu;
  std::map<std::int64_t, std::vector<std::unique_ptr<ReductionHandle>>> reductions;
  // A finished frame's reductions fed from its record (a resumed frame, or on rank 0 one
  // another rank computed): every node that has a result there.
  auto reduce_record = [&](std::int64_t pos, const FrameRecordData& rec) {
    auto& rs = reductions[pos];
    rs.resize(N);
    for (size_t k = 0; k < N; ++k)
      if (const NodeRecord* nr = rec.find(dag.nodes[k].name); nr && nr->failure.empty())
        rs[k] = reduce(*main_instances[k], k, rec.info, nr->tables);
  };
  std::vector<Failure> run_failures;  // the run's own: a frame record not written, a reduction
  std::map<std::string, std::int64_t> failed_frames;  // per node, on this run
  std::atomic<bool> stop_reading{false};
  std::atomic<std::int64_t> done{static_cast<std::int64_t>(0)};

  // Resume: a finished frame is kept node by node; what failed, what another plugin build
  // computed and what those feed is computed again (redo_at), and a damaged record in full.
  std::map<std::int64_t, std::vector<bool>> redo_at;
  std::map<std::string, std::int64_t> redo_count;
  const std::set<std::int64_t> finished = store.finished();
  for (auto pos : finished) {
    if (pos >= report.frames_total || !ranks.owns(pos)) continue;
    FrameRecordData rec;
    try {
      rec = store.read_frame(pos);
    } catch (const std::exception& e) {
      spdlog::warn("resume: {}; computing that frame again", e.what());
      redo_at[pos] = std::vector<bool>(N, true);
      continue;
    }
    std::vector<bool> redo = nodes_to_redo(dag, builds, rec);
    if (std::any_of(redo.begin(), redo.end(), [](bool b) { return b; })) {
      for (std::size_t k = 0; k < N; ++k) redo_count[dag.nodes[k].name] += redo[k];
      redo_at[pos] = std::move(redo);
      continue;
    }
    ++report.frames_resumed;
    reduce_record(pos, rec);
  }
  if (options.resume && report.frames_resumed + static_cast<std::int64_t>(redo_at.size()) > 0) {
    spdlog::info("resume: {} of {} frames already finished", report.frames_resumed,
                 report.frames_total);
    for (const auto& [node, n] : redo_count)
      if (n > 0)
        spdlog::info(
            "resume: node '{}' is computed again on {} finished frame(s): it failed there, "
            "its plugin build changed, or an input of it did",
            node, n);
  }

  // By default the machine's cores are shared among the ranks on it.
  const int jobs =
      options.jobs > 0
          ? options.jobs
          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / ranks.local_size());
  std::deque<Task> queue;
  std::condition_variable cv_work, cv_space;
  bool no_more = false;
  // Frames read ahead of the workers: one waiting per worker, and the next read only once
  // there is room for it, so the reader never holds a frame while it waits. With -j 1 that
  // is the frame computed and the one read beside it (a 10⁶-disk frame pair is 350 MB; the
  // reader had held up to three more).
  const size_t max_queued = static_cast<size_t>(jobs);
  std::int64_t mine = 0;  // the frames this rank owns (all of them, alone)
  for (std::int64_t pos = 0; pos < report.frames_total; ++pos) mine += ranks.owns(pos);
  Progress progress("frames", mine, options.progress);
  done = report.frames_resumed;
  progress.update(done);

  // A node's memory is its own only when it runs alone: with one worker (the reader thread
  // may still hold the next frame's tables, at most a frame's worth).
  const bool probe_memory = jobs == 1;
  std::set<std::string> said;
  const FirstTime first_time = [&](const std::string& key) {
    std::lock_guard<std::mutex> lk(mu);
    return said.insert(key).second;
  };
  const std::vector<std::size_t> order = run_order(dag);
  const std::vector<std::vector<std::size_t>> freed = freed_after(dag, order);
  auto process = [&](std::vector<std::unique_ptr<MeasureInstance>>& inst, Task& task) {
    std::optional<FrameRecordData> earlier;
    if (!task.redo.empty()) earlier = store.read_frame(task.position);
    const std::vector<bool> run = task.redo.empty() ? task.redo : nodes_to_run(dag, task.redo);
    std::span<const std::int64_t> ids;
    if (const Column* id = task.frame.particles.find("id"); id && id->dtype() == DType::kInt64)
      ids = id->values<std::int64_t>();
    // The record is written node by node as the frame goes, and a node's tables are freed
    // once written and read by every node downstream: the frame never holds all its outputs.
    const std::unique_ptr<FrameRecordWriter> record =
        store.start_frame({task.position, task.frame.info, ids, task.read_seconds}, N);
    std::vector<std::unique_ptr<ReductionHandle>> reds(N);
    std::vector<std::string> failure(N);  // what the record and the log say, per node
    std::vector<NodeRecordView> costs;    // for the log line: each node's name and cost
    const AfterNode after = [&](FrameResult& r, std::size_t k) {
      const NodeRecord* kept =
          earlier && !task.redo[k] ? earlier->find(dag.nodes[k].name) : nullptr;
      NodeRecordView view;
      if (kept) {  // run again only to feed a node redone, if at all: its record stands
        std::vector<std::string> ports;
        for (const auto& [port, t] : kept->tables.all()) ports.push_back(port);
        view = {kept->node, kept->build, kept->failure, &kept->tables, ports, kept->cost};
        reds[k] = reduce(*inst[k], k, task.frame.info, kept->tables);
      } else {
        failure[k] = r.failure[k];
        if (failure[k].empty()) {
          try {
            reds[k] = reduce(*inst[k], k, task.frame.info, r.outs[k]);
          } catch (const std::exception& e) {
            failure[k] = "node '" + dag.nodes[k].name + "' failed in its reduction on frame " +
                         std::to_string(task.frame.info.index) + ": " + e.what();
          }
        }
        const bool ok = failure[k].empty();
        view = {dag.nodes[k].name,
                builds[k],
                failure[k],
                ok ? &r.outs[k] : nullptr,
                ok ? stored_ports(k) : std::vector<std::string>(),
                r.cost[k]};
      }
      record->node(view);
      costs.push_back({view.node, "", "", nullptr, {}, view.cost});
      for (std::size_t u : freed[k]) r.outs[u] = OutputTables();
    };
    compute_frame(dag, order, inst, task.frame, run, info.path, first_time, probe_memory, after);
    if (spdlog::should_log(spdlog::level::debug))
      spdlog::debug("frame {} (step {}): {}", task.frame.info.index, task.frame.info.step,
                    frame_cost_text(task.read_seconds, costs));
    store.finish_frame(task.position, *record);
    spdlog::debug("frame {}: record written in {}", task.frame.info.index,
                  duration_text(record->seconds()));
    std::lock_guard<std::mutex> lk(mu);
    reductions[task.position] = std::move(reds);
    ++report.frames_computed;
    for (std::size_t k = 0; k < N; ++k) {
      if (failure[k].empty()) continue;
      if (report.error.empty()) report.error = failure[k];
      if (failed_frames[dag.nodes[k].name]++ == 0)
        spdlog::error("{}", failure[k]);
      else
        spdlog::debug("{}", failure[k]);
    }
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
      try {
        process(inst, task);
      } catch (const std::exception& e) {  // the record could not be written (or re-read)
        const std::string msg = "writing the results of frame " +
                                std::to_string(task.frame.info.index) + " failed: " + e.what();
        std::lock_guard<std::mutex> lk(mu);
        if (report.error.empty()) report.error = msg;
        run_failures.push_back(
            {task.position, task.frame.info.index, task.frame.info.step, "", "", msg});
        spdlog::error("{}", msg);
      }
      ++done;
    }
  };

  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t) threads.emplace_back(worker);
  std::optional<std::string> read_error;
  std::int64_t read_error_position = -1;
  for (std::int64_t pos = 0; pos < report.frames_total && !stop_reading; ++pos) {
    if (!ranks.owns(pos)) continue;  // every rank reads only its own frames
    auto redo = redo_at.find(pos);
    if (finished.count(pos) && redo == redo_at.end()) continue;
    Task task{pos, {}, redo == redo_at.end() ? std::vector<bool>() : redo->second};
    {
      std::unique_lock<std::mutex> lk(mu);
      cv_space.wait(lk, [&] { return queue.size() < max_queued; });
    }
    try {
      const auto t0 = std::chrono::steady_clock::now();
      task.frame = source.read(selection[pos], dag.columns);
      task.read_seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    } catch (const std::exception& e) {
      read_error = e.what();
      read_error_position = pos;
      stop_reading = true;
      break;
    }
    spdlog::debug("frame {}: read in {}", task.frame.info.index, duration_text(task.read_seconds));
    std::unique_lock<std::mutex> lk(mu);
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
  // On the root, the other ranks wait for the run's outcome: it is sent however this ends
  // (an exception on the way makes it a failure on them too).
  struct OutcomeToRanks {
    const Ranks& ranks;
    const RunReport& report;
    ~OutcomeToRanks() {
      if (!ranks.many() || !ranks.root()) return;
      RunReport sent = report;
      if (std::uncaught_exceptions() > 0 && sent.exit_code == kExitOk) sent.exit_code = kExitInput;
      try {
        ranks.broadcast(encode_report(sent));
      } catch (...) {  // MPI is failing: mpirun ends the others
      }
    }
  };
  std::optional<OutcomeToRanks> outcome;
  if (ranks.many()) {
    // The root takes every rank's account, and reduces the frames the others computed from
    // their records, as a resume does: in frame order, so the sums are those of one process.
    RankStatus mine{report.frames_computed, report.frames_resumed, failed_frames,
                    report.error,           run_failures,          read_error,
                    read_error_position};
    const std::vector<std::string> all = ranks.gather(mine.encode());
    if (!ranks.root()) return decode_report(ranks.broadcast(""));
    outcome.emplace(OutcomeToRanks{ranks, report});
    merge_rank_statuses(all, ranks.size(), report.frames_total, report, failed_frames, run_failures,
                        read_error);
    const auto t0 = std::chrono::steady_clock::now();
    std::int64_t reread = 0;
    for (auto pos : store.finished()) {
      if (pos >= report.frames_total || ranks.owns(pos)) continue;
      ++reread;
      reduce_record(pos, store.read_frame(pos));
    }
    spdlog::debug("reduced {} frame(s) of the other ranks from their records in {:.3f} s", reread,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  for (const auto& [node, n] : failed_frames) {
    spdlog::error(
        "node '{}' failed on {} of {} frame(s); its other frames and every node that "
        "does not depend on it are kept (/failures lists each)",
        node, n, report.frames_computed);
    report.node_failures += n;
  }

  // Reductions, merged in frame order (same result for any -j).
  std::vector<NodeLayout> layout;
  for (size_t k = 0; k < dag.nodes.size(); ++k) {
    NodeLayout nl;
    nl.node = dag.nodes[k].name;
    for (const auto& t : dag.nodes[k].measure->spec.outputs) nl.specs[t.name] = &t;
    for (const auto& t : dag.nodes[k].measure->spec.summary_outputs) nl.specs[t.name] = &t;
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
        const std::string msg = "node '" + nl.node + "' (plugin '" + dag.nodes[k].measure->spec.id +
                                "') failed in its reduction: " + e.what();
        spdlog::error("{}", msg);
        if (report.error.empty()) report.error = msg;
        run_failures.push_back({-1, -1, -1, nl.node, dag.nodes[k].measure->spec.id, msg});
      }
    }
    layout.push_back(std::move(nl));
  }

  Provenance prov;
  prov.attrs["granpipe_version"] = GRANPIPE_VERSION_STRING;
  prov.attrs["host"] = hostname();
  prov.attrs["memory_allocator"] = allocator_policy_summary();  // timings depend on it
  // The process's own peak, which the per-node probes' resets hide from getrusage.
  const std::int64_t frames_peak = memory::process_peak_bytes();
  if (frames_peak >= 0) prov.attrs["peak_resident_bytes"] = std::to_string(frames_peak);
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
  if (read_error) run_failures.insert(run_failures.begin(), {-1, -1, -1, "", "", *read_error});
  // No frame asks again for what the frames kept for reuse: given back before the assembly,
  // which reads every record (at 10⁶ disks, 90 MB above the frames' peak, 2026-12-25).
  give_back_kept_memory();
  const auto assembly_start = std::chrono::steady_clock::now();
  const RunCosts costs = store.assemble(layout, prov, run_failures, spec.output.csv);
  for (const std::string& line : run_cost_lines(costs)) spdlog::info("{}", line);
  if (const std::int64_t peak = memory::process_peak_bytes(); peak >= 0)
    spdlog::info("peak resident memory of the process: {:.4g} MB ({:.4g} MB through the frames)",
                 static_cast<double>(peak) / 1e6, static_cast<double>(frames_peak) / 1e6);
  // Outside the nodes: at 10⁶ particles a frame's outputs are about 900 MB, written once to
  // its record (run_cost_lines) and once more to results.h5.
  spdlog::info(
      "results.h5 assembled from {} frame record(s) in {}", report.frames_total,
      duration_text(std::chrono::duration<double>(std::chrono::steady_clock::now() - assembly_start)
                        .count()));

  if (read_error) {
    report.exit_code = kExitInput;
    report.error = *read_error;
  } else if (!run_failures.empty() || report.node_failures > 0) {
    report.exit_code = kExitNodeFailed;
  } else {
    store.discard_partial();
  }
  return report;
}

}  // namespace granpipe
