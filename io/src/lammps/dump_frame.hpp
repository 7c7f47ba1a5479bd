// Parsing one frame of a LAMMPS/LIGGGHTS text dump (its bytes, located by the index): the
// header (timestep, time, units, box in any of LAMMPS's three forms, boundary flags) and the
// data lines, converting only the columns asked for.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dump_box.hpp"
#include "granpipe/table.hpp"
#include "text_file.hpp"

namespace granpipe::io::lammps {

struct DumpHeader {
  std::int64_t step = 0;
  std::optional<double> time;  ///< ITEM: TIME
  std::string units;           ///< ITEM: UNITS
  std::int64_t rows = 0;
  DumpBox box;
  std::vector<std::string> columns;  ///< names after ITEM: ATOMS / ITEM: ENTRIES
  int box_digits = 0;                ///< most significant digits of a box bound (%g: 6)
  bool local = false;                ///< ITEM: ENTRIES (a dump local), not ITEM: ATOMS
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
DumpHeader parse_header(std::string_view text, const FrameOrigin& at);

/// Where the values of one dump column go: row r is written to base[r * stride], so a sink
/// can be one component of an interleaved vector column. Kind kSkip columns are not converted.
struct ColumnSink {
  enum class Kind : std::uint8_t { kSkip, kF64, kI64, kI32 };
  Kind kind = Kind::kSkip;
  void* base = nullptr;
  std::size_t stride = 1;
  bool finite = false;    ///< NaN and inf are refused
  int* digits = nullptr;  ///< receives the max significant digits of the first rows
};

/// Converts every data row of the frame into the sinks (one per header column), in the file's
/// row order. Integer columns accept exact integers written as floats ("3.0").
/// @throws FileIOError: wrong token count, non-numeric token, a value that does not fit,
///         each naming the line, byte offset and column.
void parse_rows(std::string_view text, const DumpHeader& h, const FrameOrigin& at,
                std::span<const ColumnSink> sinks);

/// A frame read in pieces as its rows are converted, so that only a window of it is in
/// memory (a frame of 10^6 atoms is 100 MB of text).
struct FrameStream {
  ByteBuffer* buffer;  ///< holds the frame's first `filled` bytes; reused, and grown if need be
  std::size_t filled = 0;
  bool complete = false;                      ///< those are all of the frame
  std::size_t window = std::size_t{1} << 20;  ///< bytes read on at a time
  /// Reads up to n of the frame's next bytes into out; returns the count, 0 at its end.
  std::function<std::size_t(char* out, std::size_t n)> more;
};

/// parse_rows over a streamed frame whose first bytes hold its header (h).
void parse_rows(FrameStream& stream, const DumpHeader& h, const FrameOrigin& at,
                std::span<const ColumnSink> sinks);

/// The data as numbers: for each wanted column index, rows values (row order of the file).
/// Integer-looking columns parse exactly up to 2^53.
struct DumpData {
  /// Storage every value of which parse_rows writes: not zeroed first (a contact dump's
  /// columns are tens of MB), and large buffers recycled between frames.
  template <class T>
  using Values = LargeVector<T>;
  std::map<std::size_t, Values<double>> values;
  std::map<std::size_t, Values<std::int64_t>> ints;
  /// Max significant digits seen per float column (for the low-precision warning).
  std::map<std::size_t, int> digits;
};

/// parse_rows into freshly allocated vectors.
/// @param float_cols, int_cols  column indices to convert (others are skipped)
/// @param finite_cols  columns where NaN and inf are refused
DumpData parse_data(std::string_view text, const DumpHeader& h, const FrameOrigin& at,
                    const std::vector<std::size_t>& float_cols,
                    const std::vector<std::size_t>& int_cols,
                    const std::vector<std::size_t>& finite_cols);
/// The same over a streamed frame.
DumpData parse_data(FrameStream& stream, const DumpHeader& h, const FrameOrigin& at,
                    const std::vector<std::size_t>& float_cols,
                    const std::vector<std::size_t>& int_cols,
                    const std::vector<std::size_t>& finite_cols);

}  // namespace granpipe::io::lammps
