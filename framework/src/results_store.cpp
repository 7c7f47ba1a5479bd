#include "results_store.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <deque>
#include <fstream>

#include "component_names.hpp"
#include "frame_geometry.hpp"
#include "granpipe/stats.hpp"
#include "granpipe_io/hdf5_util.hpp"
#include "table_h5.hpp"

namespace fs = std::filesystem;

namespace granpipe {

using io::H5Id;

namespace {
constexpr const char* kRunId = "run.id";

/// Writes text to path atomically: temp file in the same folder, fsync, rename.
void write_file_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FileIOError(tmp.string(), "cannot write");
    out << text;
    out.flush();
    if (!out) throw FileIOError(tmp.string(), "write failed (disk full?)");
  }
  if (FILE* f = std::fopen(tmp.c_str(), "rb")) {
    fsync(fileno(f));
    std::fclose(f);
  }
  fs::rename(tmp, path);
}

H5Id create_h5(const fs::path& path) {
  H5Id fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT));
  if (!f.valid())
    throw FileIOError(path.string(), "cannot create HDF5 file: " + io::hdf5_error_text());
  return f;
}

void fsync_path(const fs::path& p) {
  if (FILE* f = std::fopen(p.c_str(), "rb")) {
    fsync(fileno(f));
    std::fclose(f);
  }
}

std::string csv_number(double v);

/// A provenance column's `unit` and `description`, as a measure's columns carry theirs.
void describe(hid_t group, const char* name, const char* unit, const char* description) {
  H5Id ds(H5Dopen2(group, name, H5P_DEFAULT));
  const ColumnSpec spec{name, DType::kFloat64, Shape::kScalar, unit, description};
  describe_column(ds, Shape::kScalar, 1, 1, &spec);
}

/// An enumeration's values as labels: code k is labels[k]; NaN (no value) is empty, and a
/// value that is no code is written as the number.
std::vector<std::string> enum_labels(const std::vector<double>& v,
                                     const std::vector<std::string>& labels) {
  std::vector<std::string> out;
  for (double x : v) {
    const bool code = x >= 0 && x < static_cast<double>(labels.size()) && x == std::floor(x);
    out.push_back(code ? labels[static_cast<std::size_t>(x)] : std::isnan(x) ? "" : csv_number(x));
  }
  return out;
}

/// "0 unknown, 1 cell, 2 fit": the `codes` attribute of an enumeration's dataset.
std::string enum_codes(const std::vector<std::string>& labels) {
  std::string out;
  for (std::size_t k = 0; k < labels.size(); ++k)
    out += (k ? ", " : "") + std::to_string(k) + " " + labels[k];
  return out;
}

std::string csv_number(double v) {
  if (v == 0) v = 0;  // "-0" (a negated zero) reads as a sign where there is none
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
}  // namespace

namespace {
/// The run id results.h5 was assembled for ("" when there is no readable results.h5). Only
/// a successful run's results.h5 stands without a .partial beside it.
std::string assembled_run_id(const fs::path& results) {
  std::error_code ec;
  if (!fs::exists(results, ec)) return "";
  auto lock = io::hdf5_lock();
  io::hdf5_quiet();
  H5Id f(H5Fopen(results.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid() || !io::h5_exists(f, "provenance")) return "";
  H5Id p(H5Gopen2(f, "provenance", H5P_DEFAULT));
  return p.valid() ? io::read_attr_string(p, "run_id") : "";
}
}  // namespace

ResultsStore::ResultsStore(fs::path dir, const std::string& run_id, bool resume)
    : dir_(std::move(dir)), partial_(dir_ / ".partial"), run_id_(run_id) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw FileIOError(dir_.string(), "cannot create results directory: " + ec.message());
  const fs::path idfile = partial_ / kRunId;
  if (resume && !fs::exists(idfile) && assembled_run_id(dir_ / "results.h5") == run_id) {
    complete_ = true;
    return;
  }
  if (resume && fs::exists(idfile)) {
    std::ifstream in(idfile);
    std::string old;
    std::getline(in, old);
    if (old != run_id)
      throw InputError("resume: " + partial_.string() +
                       " belongs to another run (the pipeline file or an input's content "
                       "changed); rerun without --resume");
  } else {
    if (resume)
      spdlog::warn("resume: nothing to resume in {}; starting from the first frame", dir_.string());
    fs::remove_all(partial_, ec);
  }
  fs::create_directories(partial_, ec);
  if (ec) throw FileIOError(partial_.string(), "cannot create: " + ec.message());
  if (!fs::exists(idfile)) write_file_atomic(idfile, run_id + "\n");
}

fs::path ResultsStore::frame_file(std::int64_t position) const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%08lld.gpf", static_cast<long long>(position));
  return partial_ / buf;
}

fs::path ResultsStore::unfinished_file(std::int64_t position) const {
  return frame_file(position).string() + ".tmp";
}

std::set<std::int64_t> ResultsStore::finished() const {
  std::set<std::int64_t> s;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(partial_, ec)) {
    const std::string name = e.path().filename().string();
    long long pos = 0;
    char tail[8] = {};
    // Only complete files count: a ".gpf.tmp" left by a kill is ignored (and overwritten).
    if (std::sscanf(name.c_str(), "frame_%lld.%7s", &pos, tail) == 2 && std::string(tail) == "gpf")
      s.insert(pos);
  }
  return s;
}

std::unique_ptr<FrameRecordWriter> ResultsStore::start_frame(const FrameRecord& frame,
                                                             std::size_t nodes) const {
  return std::make_unique<FrameRecordWriter>(unfinished_file(frame.position), frame.position,
                                             frame.info, frame.ids, frame.read_seconds, nodes);
}

void ResultsStore::finish_frame(std::int64_t position, FrameRecordWriter& record) const {
  const fs::path final_path = frame_file(position);
  record.finish();
  // No fsync: rename is atomic against a killed process, which is the contract; an fsync per
  // frame would buy power-loss durability for ~1 ms a frame. results.h5 is synced.
  fs::rename(unfinished_file(position), final_path);
}

FrameRecordData ResultsStore::read_frame(std::int64_t position) const {
  return read_frame_record(frame_file(position));
}

RunCosts ResultsStore::assemble(const std::vector<NodeLayout>& nodes, const Provenance& prov,
                                const std::vector<Failure>& run_failures, bool csv) const {
  const auto done = finished();
  const std::vector<std::int64_t> positions(done.begin(), done.end());
  const std::size_t T = positions.size();
  const fs::path final_path = dir_ / "results.h5";
  const fs::path tmp = final_path.string() + ".tmp";

  // Series of frame-kind outputs: (node, port) -> column -> (components, values per frame).
  struct Series {
    int comps = 1;
    Shape shape = Shape::kScalar;
    int dim = 2;
    std::vector<double> v;
  };
  std::map<std::pair<std::string, std::string>, std::vector<std::pair<std::string, Series>>> series;
  std::vector<std::int64_t> index(T), step(T);
  std::vector<double> time(T);
  std::vector<FrameInfo> infos(T);
  std::vector<Failure> failures;
  // Costs, per frame: reading it, and each node's time and peak memory (provenance/timings).
  RunCosts costs;
  costs.read_seconds.assign(T, stats::kNaN);
  costs.write_seconds.assign(T, stats::kNaN);
  for (const auto& nl : nodes)
    costs.nodes.push_back(
        {nl.node, std::vector<double>(T, stats::kNaN), std::vector<std::int64_t>(T, -1)});
  auto plugin_of = [&](const std::string& node) {
    for (const auto& p : prov.plugins)
      if (p.node == node) return p.id;
    return std::string();
  };

  auto lock = io::hdf5_lock();
  io::hdf5_quiet();
  {
    H5Id out = create_h5(tmp);
    for (std::size_t k = 0; k < T; ++k) {
      const FrameRecordData rec = read_frame(positions[k]);
      index[k] = rec.info.index;
      step[k] = rec.info.step;
      time[k] = rec.info.time;
      infos[k] = rec.info;
      costs.read_seconds[k] = rec.read_seconds;
      costs.write_seconds[k] = rec.write_seconds;
      for (NodeCosts& c : costs.nodes)
        if (const NodeRecord* nr = rec.find(c.node)) {
          c.seconds[k] = nr->cost.seconds;
          c.peak_bytes[k] = nr->cost.peak_bytes;
        }
      for (const NodeRecord& nr : rec.nodes)
        if (!nr.failure.empty())
          failures.push_back({positions[k], rec.info.index, rec.info.step, nr.node,
                              plugin_of(nr.node), nr.failure});
      for (const auto& nl : nodes) {
        const NodeRecord* nr = rec.find(nl.node);
        if (!nr) continue;
        for (const auto& [port, kind] : nl.written) {
          const Table* t = nr->tables.find(port);
          if (!t) continue;
          const std::string dst = "nodes/" + nl.node + "/" + port;
          if (kind != RowKind::kFrame) {
            char name[32];
            std::snprintf(name, sizeof name, "/frame_%08lld", static_cast<long long>(positions[k]));
            write_table(out, dst + name, *t, nl.spec(port));
            // Every per-particle table says whose rows it has, to join with other data.
            if (kind == RowKind::kParticle && !t->find("id") && !rec.ids.empty() &&
                rec.ids.size() == t->rows()) {
              H5Id tg(H5Gopen2(out, (dst + name).c_str(), H5P_DEFAULT));
              io::write_dataset(tg, "id", DType::kInt64, {rec.ids.size()}, rec.ids.data());
              H5Id ds(H5Dopen2(tg, "id", H5P_DEFAULT));
              io::write_attr_string(ds, "description", "the particle's id in the trajectory");
            }
            continue;
          }
          auto& cols = series[{nl.node, port}];
          for (const auto& c : t->columns()) {
            auto ci = std::find_if(cols.begin(), cols.end(),
                                   [&](const auto& s) { return s.first == c.name(); });
            if (ci == cols.end()) {
              cols.emplace_back(c.name(), Series{c.components(), c.shape(), t->dim(), {}});
              ci = cols.end() - 1;
              ci->second.v.assign(T * c.components(), stats::kNaN);
            }
            if (c.rows() != 1 || c.components() != ci->second.comps) continue;
            for (int q = 0; q < c.components(); ++q) {
              double v = stats::kNaN;
              switch (c.dtype()) {
                case DType::kFloat64:
                  v = c.values<double>()[q];
                  break;
                case DType::kInt32:
                  v = c.values<std::int32_t>()[q];
                  break;
                case DType::kInt64:
                  v = static_cast<double>(c.values<std::int64_t>()[q]);
                  break;
                case DType::kUInt8:
                  v = c.values<std::uint8_t>()[q];
                  break;
              }
              ci->second.v[k * c.components() + q] = v;
            }
          }
        }
      }
    }
    {
      H5Id g = io::ensure_group(out, "frames");
      io::write_dataset(g, "position", DType::kInt64, {T}, positions.data());
      io::write_dataset(g, "index", DType::kInt64, {T}, index.data());
      io::write_dataset(g, "step", DType::kInt64, {T}, step.data());
      io::write_dataset(g, "time", DType::kFloat64, {T}, time.data());
    }
    const FrameGeometry geometry = frame_geometry(infos);
    geometry.write(out);
    std::map<std::string, std::string> csv_text;
    for (const auto& nl : nodes) {
      int frame_kind_outputs = 0;
      for (const auto& [port, kind] : nl.written) frame_kind_outputs += kind == RowKind::kFrame;
      std::vector<std::pair<std::string, const std::vector<double>*>> csv_cols;
      // Enumerations (ColumnSpec::labels) go to the CSV as their labels, by column label.
      std::map<std::string, const std::vector<std::string>*> csv_labels;
      std::deque<std::vector<std::string>> label_text;
      // Components of vector series, for the CSV: a deque, since csv_cols points into it (a
      // vector reserved for 64 would move them past 64 components).
      std::deque<std::vector<double>> split;
      for (const auto& [port, kind] : nl.written) {
        const std::string dst = "nodes/" + nl.node + "/" + port;
        H5Id g = io::ensure_group(out, dst);
        io::write_attr_string(g, "row_kind", std::string(row_kind_name(kind)));
        if (kind != RowKind::kFrame) continue;
        for (const auto& [name, s] : series[{nl.node, port}]) {
          std::vector<hsize_t> dims{T};
          if (s.comps > 1) dims.push_back(static_cast<hsize_t>(s.comps));
          const TableSpec* ts = nl.spec(port);
          const ColumnSpec* cs = ts ? ts->find(name) : nullptr;
          const std::string label = (frame_kind_outputs > 1 ? port + "." : std::string()) + name;
          if (cs && !cs->labels.empty() && s.comps == 1) {
            // An enumeration: its labels, and the codes they stand for in an attribute.
            auto& text = label_text.emplace_back(enum_labels(s.v, cs->labels));
            io::write_string_array(g, name, text);
            H5Id ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT));
            describe_column(ds, s.shape, s.dim, s.comps, cs);
            io::write_attr_string(ds, "codes", enum_codes(cs->labels));
            csv_labels[label] = &text;
            csv_cols.emplace_back(label, &s.v);
            continue;
          }
          io::write_dataset(g, name, DType::kFloat64, dims, s.v.data());
          {
            H5Id ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT));
            describe_column(ds, s.shape, s.dim, s.comps, cs);
          }
          if (s.comps == 1) {
            csv_cols.emplace_back(label, &s.v);
            continue;
          }
          // A vector's or tensor's components by name: L_xy, not L[1].
          const auto names = component_names(s.shape, s.dim, s.comps);
          for (int q = 0; q < s.comps; ++q) {
            auto& part = split.emplace_back(T);
            for (std::size_t k = 0; k < T; ++k) part[k] = s.v[k * s.comps + q];
            csv_cols.emplace_back(label + "_" + names[static_cast<std::size_t>(q)], &part);
          }
        }
      }
      for (const auto& [name, t] : nl.summary.all())
        write_table(out, "nodes/" + nl.node + "/summary/" + name, t, nl.spec(name));
      if (csv && !csv_cols.empty()) {
        // Every series ends with the frame's cell, strain and mean field (FrameGeometry); a
        // label a node's column already has gets "frame_" before it, so no two columns of a
        // CSV share a name.
        std::set<std::string> taken;
        for (const auto& [label, v] : csv_cols) taken.insert(label);
        for (const auto& [label, v] : geometry.columns)
          csv_cols.emplace_back(taken.count(label) ? "frame_" + label : label, &v);
        std::string text = "frame,step,time";
        for (const auto& [label, v] : csv_cols) text += "," + label;
        text += "\n";
        for (std::size_t k = 0; k < T; ++k) {
          text +=
              std::to_string(index[k]) + "," + std::to_string(step[k]) + "," + csv_number(time[k]);
          for (const auto& [label, v] : csv_cols) {
            const auto e = csv_labels.find(label);
            text += "," + (e != csv_labels.end() ? (*e->second)[k] : csv_number((*v)[k]));
          }
          text += "\n";
        }
        csv_text[nl.node] = std::move(text);
      }
    }
    // Provenance.
    H5Id p = io::ensure_group(out, "provenance");
    for (const auto& [k, v] : prov.attrs) io::write_attr_string(p, k, v);
    io::write_attr_string(p, "run_id", run_id_);
    io::write_string_dataset(p, "pipeline", prov.pipeline_text);
    for (size_t k = 0; k < prov.inputs.size(); ++k) {
      H5Id g = io::ensure_group(p, "inputs/" + std::to_string(k));
      io::write_attr_string(g, "path", prov.inputs[k].path);
      io::write_attr_string(g, "sha256", prov.inputs[k].sha256);
      io::write_attr_string(g, "size", std::to_string(prov.inputs[k].size));
    }
    for (const auto& pl : prov.plugins) {
      H5Id g = io::ensure_group(p, "nodes/" + pl.node);
      io::write_attr_string(g, "plugin", pl.id);
      io::write_attr_string(g, "version", pl.version);
      io::write_attr_string(g, "library", pl.library);
      H5Id pg = io::ensure_group(g, "params");
      for (const auto& [k, v] : pl.params) io::write_attr_string(pg, k, v);
    }
    {
      H5Id g = io::ensure_group(p, "timings");
      io::write_dataset(g, "position", DType::kInt64, {T}, positions.data());
      io::write_dataset(g, "read_seconds", DType::kFloat64, {T}, costs.read_seconds.data());
      describe(g, "read_seconds", "s", "wall time reading the frame from the source");
      io::write_dataset(g, "write_seconds", DType::kFloat64, {T}, costs.write_seconds.data());
      describe(g, "write_seconds", "s",
               "wall time writing the frame's record (its results, for --resume and for "
               "results.h5), between and after its nodes");
      for (const NodeCosts& c : costs.nodes) {
        H5Id ng = io::ensure_group(g, "nodes/" + c.node);
        io::write_dataset(ng, "seconds", DType::kFloat64, {T}, c.seconds.data());
        describe(ng, "seconds", "s",
                 "wall time of the node's compute and of the host's checks of its outputs");
        io::write_dataset(ng, "peak_bytes", DType::kInt64, {T}, c.peak_bytes.data());
        describe(ng, "peak_bytes", "bytes",
                 "rise of the process's peak resident memory during the node over its size "
                 "when the node began; -1: not measured (-j > 1, or a kernel without "
                 "/proc/self/clear_refs)");
      }
    }
    failures.insert(failures.end(), run_failures.begin(), run_failures.end());
    if (!failures.empty()) {
      H5Id g = io::ensure_group(out, "failures");
      const hsize_t F = failures.size();
      std::vector<std::int64_t> pos, idx, stp;
      std::vector<std::string> node, plugin, message;
      for (const Failure& f : failures) {
        pos.push_back(f.position);
        idx.push_back(f.index);
        stp.push_back(f.step);
        node.push_back(f.node);
        plugin.push_back(f.plugin);
        message.push_back(f.message);
      }
      io::write_dataset(g, "position", DType::kInt64, {F}, pos.data());
      io::write_dataset(g, "index", DType::kInt64, {F}, idx.data());
      io::write_dataset(g, "step", DType::kInt64, {F}, stp.data());
      io::write_string_array(g, "node", node);
      io::write_string_array(g, "plugin", plugin);
      io::write_string_array(g, "message", message);
    }
    if (H5Fflush(out, H5F_SCOPE_GLOBAL) < 0)
      throw FileIOError(tmp.string(), "cannot flush: " + io::hdf5_error_text());
    out.reset();
    fsync_path(tmp);
    fs::rename(tmp, final_path);
    if (csv) {
      std::error_code ec;
      fs::create_directories(dir_ / "series", ec);
      for (const auto& [node, text] : csv_text)
        write_file_atomic(dir_ / "series" / (node + ".csv"), text);
    }
  }
  return costs;
}

void ResultsStore::discard_partial() const {
  std::error_code ec;
  fs::remove_all(partial_, ec);
}

}  // namespace granpipe
