// libFuzzer target for the LAMMPS dump parser: the bytes are a dump file; indexing and
// parsing every frame must either succeed or throw granpipe::Error, never crash, hang or
// misbehave under ASan/UBSan.
//   build: see tests/fuzz/CMakeLists.txt (clang, -DGRANPIPE_FUZZ=ON)
//   smoke: fuzz_dump_parser -max_total_time=30 CORPUS    (CI)
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "../../io/src/lammps/dump_frame.hpp"
#include "../../io/src/lammps/dump_index.hpp"
#include "granpipe/error.hpp"

namespace {

using namespace granpipe::io::lammps;

/// The frame's rows, even columns as integers and odd ones as finite floats, except columns
/// 1-3, a vector of finite floats stored together (as x y z are, converted row by row), parsed
/// whole or streamed through a window of `window` bytes read in pieces of up to `piece`;
/// returns the values as bits, or the error's message.
std::string rows_of(const std::string& frame, const DumpHeader& h, const FrameOrigin& at,
                    std::size_t window, std::size_t piece, std::vector<std::uint64_t>& out) {
  const std::size_t ncols = std::min<std::size_t>(h.columns.size(), 64);
  const auto rows = static_cast<std::size_t>(h.rows);
  out.assign(rows * h.columns.size(), 0);
  std::vector<ColumnSink> sinks(h.columns.size());
  for (std::size_t c = 0; c < ncols; ++c) {
    sinks[c].kind = c % 2 ? ColumnSink::Kind::kF64 : ColumnSink::Kind::kI64;
    sinks[c].base = out.data() + c * rows;
    sinks[c].finite = c % 2;
  }
  if (ncols >= 4)
    for (std::size_t q = 0; q < 3; ++q) {
      sinks[1 + q].kind = ColumnSink::Kind::kF64;
      sinks[1 + q].base = out.data() + rows + q;
      sinks[1 + q].stride = 3;
      sinks[1 + q].finite = true;
    }
  try {
    if (!window) {
      parse_rows(frame, h, at, sinks);
      return "";
    }
    ByteBuffer buffer(frame.begin(), frame.begin() + std::min(frame.size(), h.data_offset + 1));
    FrameStream stream;
    stream.buffer = &buffer;
    stream.filled = buffer.size();
    stream.complete = buffer.size() == frame.size();
    stream.window = window;
    stream.more = [&, at = buffer.size()](char* o, std::size_t n) mutable {
      n = std::min({n, frame.size() - at, piece});
      std::memcpy(o, frame.data() + at, n);
      at += n;
      return n;
    };
    parse_rows(stream, h, at, sinks);
  } catch (const granpipe::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = memfd_create("dump", 0);
  if (fd < 0) return 0;
  if (size && write(fd, data, size) != static_cast<ssize_t>(size)) {
    close(fd);
    return 0;
  }
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  try {
    const DumpIndex idx = index_dump(path, /*persist=*/false);
    const std::string text(reinterpret_cast<const char*>(data), size);
    for (std::size_t k = 0; k < idx.frames.size() && k < 8; ++k) {
      const auto& fr = idx.frames[k];
      if (fr.offset + fr.length > size) __builtin_trap();  // the index must stay inside the file
      const std::string frame = text.substr(fr.offset, fr.length);
      const FrameOrigin at{path, static_cast<std::int64_t>(k), fr.offset, fr.line};
      const DumpHeader h = parse_header(frame, at);
      // Even columns as integers, odd ones as finite floats: both conversions, and past 64
      // rows (the seed rows200.dump) the chunked path of parse_rows too.
      std::vector<std::size_t> floats, ints;
      for (std::size_t c = 0; c < h.columns.size() && c < 64; ++c)
        (c % 2 ? floats : ints).push_back(c);
      if (h.rows <= 100000) parse_data(frame, h, at, floats, ints, floats);
      // Streamed through a small window, the frame gives the same values or the same error.
      if (h.rows <= 20000) {
        std::vector<std::uint64_t> whole, streamed;
        const std::string a = rows_of(frame, h, at, 0, 0, whole);
        const std::string b = rows_of(frame, h, at, 64 + size % 300, 1 + size % 97, streamed);
        if (a != b || (a.empty() && whole != streamed)) __builtin_trap();
      }
    }
  } catch (const granpipe::Error&) {
    // A clear error is the expected answer to bad input.
  }
  close(fd);
  return 0;
}
