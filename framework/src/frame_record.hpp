// The on-disk record of one finished frame in results/.partial/: its FrameInfo and the
// stored output tables of each node, as raw column bytes. A private format (not HDF5) so
// that workers write it without the process-wide HDF5 lock and without HDF5's per-file
// set-up cost; a checksum trailer rejects a damaged record. results.h5 is built from these.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "granpipe/measure.hpp"

namespace granpipe {

struct FrameRecordData {
  std::int64_t position = 0;
  FrameInfo info;  ///< index, step, time (the cell is not stored)
  std::vector<std::pair<std::string, OutputTables>> nodes;
};

/// Serialises the record; `ports` picks, per node, which outputs to keep.
std::string encode_frame_record(
    std::int64_t position, const FrameInfo& info,
    const std::vector<std::pair<std::string, const OutputTables*>>& nodes,
    const std::vector<std::vector<std::string>>& ports);
/// @throws FileIOError naming the file when the bytes are not a complete record.
FrameRecordData decode_frame_record(const std::string& bytes, const std::filesystem::path& file);

}  // namespace granpipe
