// The results directory. Per-frame results go to .partial/frame_NNNNNNNN.gpf (frame_record.hpp),
// each written under a temporary name and renamed, so a killed run leaves only complete
// frames; a resumed run skips them. assemble() builds results.h5 and series/*.csv the same
// way (temp + rename), reading one frame record at a time.
//
// results.h5:
//   /frames/{position,index,step,time}          one row per finished frame, in frame order
//   /frames/{cell,volume,strain,log_strain,mean_field}
//                                                the frame's cell and strain (frame_geometry.hpp)
//   /nodes/<node>/<output>/<column>              frame-kind outputs: series over frames
//   /nodes/<node>/<output>/frame_<position>/...  other outputs: one table per frame
//   /nodes/<node>/summary/<table>/...            cross-frame reductions
//   /provenance/...                              versions, plugins, inputs, pipeline, times
//   /provenance/timings/{position,read_seconds,write_seconds}
//                                                per frame: reading it, writing its record
//   /provenance/timings/nodes/<node>/{seconds,peak_bytes}
//                                                per frame: each node's wall time and the rise
//                                                of the process's peak memory (NaN / -1: not
//                                                computed there or not measured)
//   /failures/{position,index,step,node,plugin,message}
//                                                one row per (node, frame) that failed, and per
//                                                failure of the run itself (position -1)
#pragma once

#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "frame_record.hpp"
#include "granpipe/measure.hpp"
#include "run_costs.hpp"

namespace granpipe {

struct FrameRecord {
  std::int64_t position = 0;  ///< index within the run's frame selection
  FrameInfo info;
  /// The frame's particle ids (results.h5 gives every per-particle table an `id` column).
  std::span<const std::int64_t> ids;
  double read_seconds = std::numeric_limits<double>::quiet_NaN();  ///< reading the frame
};

/// A failure of the run: a node on a frame, or the run itself (a read error, a reduction), whose
/// position, index and step are then -1.
struct Failure {
  std::int64_t position = -1, index = -1, step = -1;
  std::string node, plugin, message;
};

struct Provenance {
  std::map<std::string, std::string> attrs;  ///< granpipe_version, host, start/end time, ...
  std::string pipeline_text;
  struct Input {
    std::string path, sha256;
    std::uint64_t size = 0;
  };
  std::vector<Input> inputs;
  struct Plugin {
    std::string node, id, version, library;
    std::map<std::string, std::string> params;
  };
  std::vector<Plugin> plugins;
};

struct NodeLayout {
  std::string node;
  std::vector<std::pair<std::string, RowKind>> written;  ///< output port and its row kind
  OutputTables summary;  ///< finished reduction tables (may be empty)
  /// The declarations of its outputs and summary tables, by name (units, docs; null-free).
  std::map<std::string, const TableSpec*> specs;
  const TableSpec* spec(const std::string& table) const {
    auto it = specs.find(table);
    return it == specs.end() ? nullptr : it->second;
  }
};

class ResultsStore {
 public:
  /// Opens dir/.partial. With resume, keeps finished frames when run_id matches (else
  /// throws InputError: the pipeline or input changed); without, clears it.
  ResultsStore(std::filesystem::path dir, const std::string& run_id, bool resume);

  /// With resume: results.h5 is there, complete and of this run (the run was killed while its
  /// products, figures, report and VTU, were made); only those are left to do.
  bool complete() const { return complete_; }
  std::set<std::int64_t> finished() const;
  /// Starts one frame's record under a temporary name (a kill leaves it unfinished, and it is
  /// ignored); finish_frame() completes it. Thread-safe (distinct files, no shared state).
  std::unique_ptr<FrameRecordWriter> start_frame(const FrameRecord& frame, std::size_t nodes) const;
  /// The record's trailer written and the file renamed to its final name: the frame counts
  /// as finished from here.
  void finish_frame(std::int64_t position, FrameRecordWriter& record) const;
  /// Reads back a finished frame (for --resume and for assembly).
  /// @throws FileIOError when the record is damaged.
  FrameRecordData read_frame(std::int64_t position) const;
  /// Builds results.h5 and series/<node>.csv from every finished frame. /failures holds the
  /// records' failed nodes and `run_failures`. Returns the frames' costs it wrote.
  RunCosts assemble(const std::vector<NodeLayout>& nodes, const Provenance& prov,
                    const std::vector<Failure>& run_failures, bool csv) const;
  /// Removes .partial (after a complete, successful run).
  void discard_partial() const;

 private:
  std::filesystem::path frame_file(std::int64_t position) const;
  /// Where the record is written until finished (finished() ignores it; a kill leaves it).
  std::filesystem::path unfinished_file(std::int64_t position) const;
  std::filesystem::path dir_, partial_;
  std::string run_id_;
  bool complete_ = false;
};

}  // namespace granpipe
