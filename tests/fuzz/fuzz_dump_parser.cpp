// libFuzzer target for the LAMMPS dump parser: the bytes are a dump file; indexing and
// parsing every frame must either succeed or throw granpipe::Error, never crash, hang or
// misbehave under ASan/UBSan.
//   build: see tests/fuzz/CMakeLists.txt (clang, -DGRANPIPE_FUZZ=ON)
//   smoke: fuzz_dump_parser -max_total_time=30 CORPUS    (CI)
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <string>

#include "../../io/src/lammps/dump_frame.hpp"
#include "../../io/src/lammps/dump_index.hpp"
#include "granpipe/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace granpipe::io::lammps;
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
    }
  } catch (const granpipe::Error&) {
    // A clear error is the expected answer to bad input.
  }
  close(fd);
  return 0;
}
