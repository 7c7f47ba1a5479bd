#include "granpipe_sim/dem/state_archive.hpp"

#include "granpipe/error.hpp"

namespace granpipe::sim::dem {

ArchiveWriter::ArchiveWriter(const std::filesystem::path& path)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc) {
  if (!out_) throw FileIOError(path.string(), "cannot create");
}

void ArchiveWriter::bytes(const void* p, std::size_t n) {
  out_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
}

void ArchiveWriter::put(const std::string& s) {
  put(static_cast<std::uint64_t>(s.size()));
  bytes(s.data(), s.size());
}

void ArchiveWriter::close() {
  out_.flush();
  if (!out_) throw FileIOError(path_.string(), "write failed (disk full?)");
  out_.close();
}

ArchiveReader::ArchiveReader(const std::filesystem::path& path)
    : path_(path), in_(path, std::ios::binary) {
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
  at_ += n;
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
