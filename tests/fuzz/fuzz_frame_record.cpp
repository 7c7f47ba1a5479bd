// libFuzzer target for the frame records of results/.partial (framework/src/frame_record.hpp):
// a file a kill, a full disk or another version can leave in any state. The bytes are the
// file; when the first byte is odd its last 16 are replaced by a valid trailer (XXH64 of the
// rest), so that bodies the checksum would refuse reach the parser's end too. Reading must
// return a record or throw granpipe::Error: never crash, hang, allocate more than the file
// holds or misbehave under ASan/UBSan.
//   build: see tests/fuzz/CMakeLists.txt (clang, -DGRANPIPE_FUZZ=ON)
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "frame_record.hpp"
#include "granpipe/error.hpp"
#include "xxh64.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (size >= 16 && (data[0] & 1)) {
    granpipe::Xxh64 h;
    h.update(bytes.data(), size - 16);
    const std::uint64_t sum = h.digest();
    std::memcpy(bytes.data() + size - 16, "GPFREND1", 8);
    std::memcpy(bytes.data() + size - 8, &sum, 8);
  }
  static const std::filesystem::path file =
      std::filesystem::temp_directory_path() /
      ("fuzz_frame_record_" + std::to_string(::getpid()) + ".gpf");
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  try {
    const granpipe::FrameRecordData d = granpipe::read_frame_record(file);
    for (const auto& n : d.nodes)
      for (const auto& [port, t] : n.tables.all())
        for (const auto& c : t.columns()) (void)c.size_bytes();
  } catch (const granpipe::Error&) {
  }
  return 0;
}
