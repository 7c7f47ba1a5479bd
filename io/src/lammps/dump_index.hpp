// The frame index of a LAMMPS/LIGGGHTS text dump (atom or local): where each frame starts,
// its line, timestep and row count. Built by one streaming pass that skips data lines
// without parsing them, and persisted beside the dump as FILE.gpidx (rebuilt when the dump's
// size or mtime changes), so that any frame of a 10 GB dump is one seek away.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace granpipe::io::lammps {

struct DumpFrame {
  std::uint64_t offset = 0;  ///< byte offset of the frame's first ITEM line (uncompressed)
  std::uint64_t length = 0;  ///< bytes up to the next frame (or the end)
  std::int64_t line = 0;     ///< 1-based line number of that first line
  std::int64_t step = 0;
  std::int64_t rows = 0;  ///< NUMBER OF ATOMS or NUMBER OF ENTRIES
};

/// Where and why the scan stopped early; frames before it are complete.
struct DumpDamage {
  std::uint64_t offset = 0;
  std::int64_t line = 0;
  std::string what;  ///< e.g. "frame 7 (step 700): 312 of 1000 atom lines, then end of file"
};

struct DumpIndex {
  std::vector<DumpFrame> frames;
  std::optional<DumpDamage> damage;
};

/// Scans `path` (plain or .gz). Uses or refreshes PATH.gpidx when `persist` is set.
DumpIndex index_dump(const std::string& path, bool persist = true);

}  // namespace granpipe::io::lammps
