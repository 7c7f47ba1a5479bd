// Parsing one frame of a LAMMPS/LIGGGHTS text dump (its bytes, located by the index): the
// header (timestep, time, units, box in any of LAMMPS's three forms, boundary flags) and the
// data lines, converting only the columns asked for.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace granpipe::io::lammps {

struct DumpBox {
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();  ///< cell vectors as columns
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::array<bool, 3> periodic{true, true, true};
  bool has_flags = true;  ///< false for old dumps without boundary flags
  bool triclinic = false;
  bool general = false;  ///< "abc origin" form: coordinates are in the general frame
};

struct DumpHeader {
  std::int64_t step = 0;
  std::optional<double> time;  ///< ITEM: TIME
  std::string units;           ///< ITEM: UNITS
  std::int64_t rows = 0;
  DumpBox box;
  std::vector<std::string> columns;  ///< names after ITEM: ATOMS / ITEM: ENTRIES
  std::size_t data_offset = 0;       ///< byte of the first data line within the frame text
  std::int64_t data_line = 0;        ///< its line number in the file
};

/// Where the frame's text came from, for messages.
struct FrameOrigin {
  std::string path;
  std::int64_t frame = 0;    ///< index within the source
  std::uint64_t offset = 0;  ///< byte offset of the frame in the file
  std::int64_t line = 0;     ///< line number of the frame's first line
};

/// @throws FileIOError naming file, frame, line and byte offset.
DumpHeader parse_header(const std::string& text, const FrameOrigin& at);

/// The data as numbers: for each wanted column index, rows values (row order of the file).
/// Integer-looking columns parse exactly up to 2^53; ids and flags use parse_int_columns.
struct DumpData {
  std::map<std::size_t, std::vector<double>> values;
  std::map<std::size_t, std::vector<std::int64_t>> ints;
  /// Max significant digits seen per float column (for the low-precision warning).
  std::map<std::size_t, int> digits;
};

/// @param float_cols, int_cols  column indices to convert (others are skipped)
/// @throws FileIOError: wrong token count, non-numeric token, non-finite value in a column
///         listed in `finite_cols`, each naming the line, byte offset and column.
DumpData parse_data(const std::string& text, const DumpHeader& h, const FrameOrigin& at,
                    const std::vector<std::size_t>& float_cols,
                    const std::vector<std::size_t>& int_cols,
                    const std::vector<std::size_t>& finite_cols);
/// The same into `d`, reusing its vectors' storage across frames (columns not asked for are
/// dropped from it).
void parse_data(const std::string& text, const DumpHeader& h, const FrameOrigin& at,
                const std::vector<std::size_t>& float_cols,
                const std::vector<std::size_t>& int_cols,
                const std::vector<std::size_t>& finite_cols, DumpData& d);

}  // namespace granpipe::io::lammps
