#include "results_store.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "granpipe_io/hdf5_util.hpp"
#include "granpipe/stats.hpp"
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
  if (!f.valid()) throw FileIOError(path.string(), "cannot create HDF5 file: " + io::hdf5_error_text());
  return f;
}

void fsync_path(const fs::path& p) {
  if (FILE* f = std::fopen(p.c_str(), "rb")) {
    fsync(fileno(f));
    std::fclose(f);
  }
}

std::string csv_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
}  // namespace

ResultsStore::ResultsStore(fs::path dir, const std::string& run_id, bool resume)
    : dir_(std::move(dir)), partial_(dir_ / ".partial") {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw FileIOError(dir_.string(), "cannot create results directory: " + ec.message());
  const fs::path idfile = partial_ / kRunId;
  if (resume && fs::exists(idfile)) {
    std::ifstream in(idfile);
    std::string old;
    std::getline(in, old);
    if (old != run_id)
      throw InputError("resume: " + partial_.string() +
                       " belongs to another run (the pipeline file or the input changed); rerun without --resume");
  } else {
    if (resume) spdlog::warn("resume: nothing to resume in {}; starting from the first frame", dir_.string());
    fs::remove_all(partial_, ec);
  }
  fs::create_directories(partial_, ec);
  if (ec) throw FileIOError(partial_.string(), "cannot create: " + ec.message());
  if (!fs::exists(idfile)) write_file_atomic(idfile, run_id + "\n");
}

fs::path ResultsStore::frame_file(std::int64_t position) const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%08lld.h5", static_cast<long long>(position));
  return partial_ / buf;
}

std::set<std::int64_t> ResultsStore::finished() const {
  std::set<std::int64_t> s;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(partial_, ec)) {
    const std::string name = e.path().filename().string();
    long long pos = 0;
    char tail[8] = {};
    // Only complete files count: a ".h5.tmp" left by a kill is ignored (and overwritten).
    if (std::sscanf(name.c_str(), "frame_%lld.%7s", &pos, tail) == 2 && std::string(tail) == "h5") s.insert(pos);
  }
  return s;
}

void ResultsStore::write_frame(const FrameRecord& frame, const std::vector<NodeOutputs>& outputs) {
  const fs::path final_path = frame_file(frame.position);
  const fs::path tmp = final_path.string() + ".tmp";
  {
    auto lock = io::hdf5_lock();
    io::hdf5_quiet();
    H5Id f = create_h5(tmp);
    H5Id g = io::ensure_group(f, "frame");
    io::write_attr_ints(g, "position", {static_cast<std::int32_t>(frame.position)});
    const std::int64_t meta[2] = {frame.info.index, frame.info.step};
    io::write_dataset(g, "index_step", DType::kInt64, {2}, meta);
    io::write_dataset(g, "time", DType::kFloat64, {}, &frame.info.time);
    for (const auto& no : outputs)
      for (const auto& port : no.ports)
        if (const Table* t = no.outputs->find(port)) write_table(f, "nodes/" + no.node + "/" + port, *t);
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) throw FileIOError(tmp.string(), "cannot flush: " + io::hdf5_error_text());
  }
  fsync_path(tmp);
  fs::rename(tmp, final_path);
}

FrameRecord ResultsStore::read_frame_info(std::int64_t position) const {
  auto lock = io::hdf5_lock();
  io::hdf5_quiet();
  const fs::path p = frame_file(position);
  H5Id f(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw FileIOError(p.string(), "cannot open finished frame: " + io::hdf5_error_text());
  FrameRecord r;
  r.position = position;
  std::int64_t meta[2] = {0, 0};
  H5Id ds(H5Dopen2(f, "frame/index_step", H5P_DEFAULT));
  H5Dread(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, meta);
  H5Id ts(H5Dopen2(f, "frame/time", H5P_DEFAULT));
  H5Dread(ts, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &r.info.time);
  r.info.index = meta[0];
  r.info.step = meta[1];
  return r;
}

OutputTables ResultsStore::read_frame_outputs(std::int64_t position, const std::string& node) const {
  auto lock = io::hdf5_lock();
  io::hdf5_quiet();
  const fs::path p = frame_file(position);
  H5Id f(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw FileIOError(p.string(), "cannot open finished frame: " + io::hdf5_error_text());
  OutputTables out;
  const std::string base = "nodes/" + node;
  if (!io::h5_exists(f, base)) return out;
  H5Id g(H5Gopen2(f, base.c_str(), H5P_DEFAULT));
  H5G_info_t gi;
  H5Gget_info(g, &gi);
  for (hsize_t k = 0; k < gi.nlinks; ++k) {
    char buf[512];
    if (H5Lget_name_by_idx(g, ".", H5_INDEX_CRT_ORDER, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) <= 0 &&
        H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) <= 0)
      continue;
    out.set(buf, read_table(f, base + "/" + buf));
  }
  return out;
}

void ResultsStore::assemble(const std::vector<NodeLayout>& nodes, const Provenance& prov,
                            const std::vector<std::string>& failures, bool csv) const {
  const auto done = finished();
  std::vector<FrameRecord> frames;
  for (auto pos : done) frames.push_back(read_frame_info(pos));

  const fs::path final_path = dir_ / "results.h5";
  const fs::path tmp = final_path.string() + ".tmp";
  std::map<std::string, std::string> csv_text;
  {
    auto lock = io::hdf5_lock();
    io::hdf5_quiet();
    H5Id out = create_h5(tmp);
    {
      H5Id g = io::ensure_group(out, "frames");
      const hsize_t T = frames.size();
      std::vector<std::int64_t> position(T), index(T), step(T);
      std::vector<double> time(T);
      for (size_t k = 0; k < T; ++k) {
        position[k] = frames[k].position;
        index[k] = frames[k].info.index;
        step[k] = frames[k].info.step;
        time[k] = frames[k].info.time;
      }
      io::write_dataset(g, "position", DType::kInt64, {T}, position.data());
      io::write_dataset(g, "index", DType::kInt64, {T}, index.data());
      io::write_dataset(g, "step", DType::kInt64, {T}, step.data());
      io::write_dataset(g, "time", DType::kFloat64, {T}, time.data());
    }
    for (const auto& nl : nodes) {
      // Per-frame scalars of this node, for the CSV: (column label -> values per frame).
      std::vector<std::pair<std::string, std::vector<double>>> series_cols;
      int frame_kind_outputs = 0;
      for (const auto& [port, kind] : nl.written) frame_kind_outputs += kind == RowKind::kFrame;
      for (const auto& [port, kind] : nl.written) {
        const std::string dst = "nodes/" + nl.node + "/" + port;
        if (kind == RowKind::kFrame) {
          // Concatenate the one-row tables into series.
          std::vector<Table> rows;
          for (const auto& fr : frames) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "frame_%08lld.h5", static_cast<long long>(fr.position));
            H5Id f(H5Fopen((partial_ / buf).c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
            if (f.valid() && io::h5_exists(f, dst)) rows.push_back(read_table(f, dst));
            else rows.emplace_back(RowKind::kFrame, 0);
          }
          H5Id g = io::ensure_group(out, dst);
          io::write_attr_string(g, "row_kind", "frame");
          const Table* first = nullptr;
          for (const auto& r : rows)
            if (r.rows() == 1) {
              first = &r;
              break;
            }
          if (!first) continue;
          for (const auto& col : first->columns()) {
            const int comps = col.components();
            std::vector<double> v(frames.size() * comps, stats::kNaN);
            for (size_t k = 0; k < rows.size(); ++k) {
              const Column* c = rows[k].find(col.name());
              if (!c || c->rows() != 1 || c->components() != comps) continue;
              for (int q = 0; q < comps; ++q) {
                switch (c->dtype()) {
                  case DType::kFloat64: v[k * comps + q] = c->values<double>()[q]; break;
                  case DType::kInt32: v[k * comps + q] = c->values<std::int32_t>()[q]; break;
                  case DType::kInt64: v[k * comps + q] = static_cast<double>(c->values<std::int64_t>()[q]); break;
                  case DType::kUInt8: v[k * comps + q] = c->values<std::uint8_t>()[q]; break;
                }
              }
            }
            std::vector<hsize_t> dims{frames.size()};
            if (comps > 1) dims.push_back(static_cast<hsize_t>(comps));
            io::write_dataset(g, col.name(), DType::kFloat64, dims, v.data());
            const std::string label = (frame_kind_outputs > 1 ? port + "." : std::string()) + col.name();
            for (int q = 0; q < comps; ++q) {
              std::vector<double> s(frames.size());
              for (size_t k = 0; k < frames.size(); ++k) s[k] = v[k * comps + q];
              series_cols.emplace_back(comps > 1 ? label + "[" + std::to_string(q) + "]" : label, std::move(s));
            }
          }
        } else {
          io::ensure_group(out, dst);
          for (const auto& fr : frames) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "frame_%08lld.h5", static_cast<long long>(fr.position));
            H5Id f(H5Fopen((partial_ / buf).c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
            if (!f.valid() || !io::h5_exists(f, dst)) continue;
            char name[64];
            std::snprintf(name, sizeof name, "/frame_%08lld", static_cast<long long>(fr.position));
            if (H5Ocopy(f, dst.c_str(), out, (dst + name).c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
              throw FileIOError(tmp.string(), "cannot copy " + dst + ": " + io::hdf5_error_text());
          }
        }
      }
      for (const auto& [name, t] : nl.summary.all()) write_table(out, "nodes/" + nl.node + "/summary/" + name, t);
      if (csv && !series_cols.empty()) {
        std::string text = "frame,step,time";
        for (const auto& [label, v] : series_cols) text += "," + label;
        text += "\n";
        for (size_t k = 0; k < frames.size(); ++k) {
          text += std::to_string(frames[k].info.index) + "," + std::to_string(frames[k].info.step) + "," +
                  csv_number(frames[k].info.time);
          for (const auto& [label, v] : series_cols) text += "," + csv_number(v[k]);
          text += "\n";
        }
        csv_text[nl.node] = std::move(text);
      }
    }
    // Provenance.
    H5Id p = io::ensure_group(out, "provenance");
    for (const auto& [k, v] : prov.attrs) io::write_attr_string(p, k, v);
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
    if (!failures.empty()) {
      H5Id g = io::ensure_group(out, "failures");
      for (size_t k = 0; k < failures.size(); ++k) io::write_string_dataset(g, std::to_string(k), failures[k]);
    }
    if (H5Fflush(out, H5F_SCOPE_GLOBAL) < 0) throw FileIOError(tmp.string(), "cannot flush: " + io::hdf5_error_text());
  }
  fsync_path(tmp);
  fs::rename(tmp, final_path);
  if (csv) {
    std::error_code ec;
    fs::create_directories(dir_ / "series", ec);
    for (const auto& [node, text] : csv_text) write_file_atomic(dir_ / "series" / (node + ".csv"), text);
  }
}

void ResultsStore::discard_partial() const {
  std::error_code ec;
  fs::remove_all(partial_, ec);
}

}  // namespace granpipe
