#include "granpipe_sim/dem/state_archive.hpp"

#include "granpipe/error.hpp"

namespace granpipe::sim::dem {

namespace {
constexpr std::uint64_t kFnvBasis = 1469598103934665603ULL, kFnvPrime = 1099511628211ULL;
// FNV-1a: each step is a bijection of the state for a given byte, so any change of one byte
// changes the result.
std::uint64_t fnv(std::uint64_t h, const void* p, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * kFnvPrime;
  return h;
}
}  // namespace

ArchiveWriter::ArchiveWriter(const std::filesystem::path& path)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc), hash_(kFnvBasis) {
  if (!out_) throw FileIOError(path.string(), "cannot create");
}

void ArchiveWriter::bytes(const void* p, std::size_t n) {
  hash_ = fnv(hash_, p, n);
  out_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
}

void ArchiveWriter::section() {
  const std::uint64_t sum = hash_;
  out_.write(reinterpret_cast<const char*>(&sum), sizeof sum);
  hash_ = kFnvBasis;
}

void ArchiveWriter::put(const std::string& s) {
  put(static_cast<std::uint64_t>(s.size()));
  bytes(s.data(), s.size());
}

void ArchiveWriter::close() {
  section();
  out_.flush();
  if (!out_) throw FileIOError(path_.string(), "write failed (disk full?)");
  out_.close();
}

ArchiveReader::ArchiveReader(const std::filesystem::path& path)
    : path_(path), in_(path, std::ios::binary), hash_(kFnvBasis) {
  if (!in_) throw FileIOError(path.string(), "cannot open");
  size_ = std::filesystem::file_size(path);
}

void ArchiveReader::fail(const std::string& why) const {
  throw FileIOError(path_.string(), "byte " + std::to_string(at_) + " (" + what_ + "): " + why);
}

void ArchiveReader::bytes(void* p, std::size_t n) {
  if (n > size_ - at_) fail("the file ends early (an interrupted or foreign checkpoint)");
  in_.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
  if (!in_) fail("read failed");
  hash_ = fnv(hash_, p, n);
  at_ += n;
}

void ArchiveReader::section(const std::string& what) {
  const std::uint64_t want = hash_;
  std::uint64_t sum = 0;
  bytes(&sum, sizeof sum);
  if (sum != want) {
    at_ = section_start_;
    fail(
        "the section's checksum does not match: the checkpoint is damaged between this byte "
        "and the next section (start afresh without --resume)");
  }
  hash_ = kFnvBasis;
  section_start_ = at_;
  what_ = what;
}

void ArchiveReader::finish() {
  section("end");
  if (at_ != size_) fail(std::to_string(size_ - at_) + " bytes follow the last section");
}

std::size_t ArchiveReader::count() {
  std::uint64_t n = 0;
  get(n);
  if (n > size_ - at_) fail("a length of " + std::to_string(n) + " exceeds the file");
  return static_cast<std::size_t>(n);
}

void ArchiveReader::get(std::string& s) {
  s.resize(count());
  bytes(s.data(), s.size());
}

}  // namespace granpipe::sim::dem
