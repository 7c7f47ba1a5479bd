#include "text_file.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "granpipe/error.hpp"

namespace granpipe::io::lammps {

TextFile::TextFile(std::string path) : path_(std::move(path)) {
  const bool gz = path_.size() > 3 && path_.compare(path_.size() - 3, 3, ".gz") == 0;
  fd_ = ::open(path_.c_str(), O_RDONLY);
  if (fd_ < 0) throw FileIOError(path_, std::string("cannot open: ") + std::strerror(errno));
  if (gz) {
    gz_ = gzdopen(fd_, "rb");
    if (!gz_) throw FileIOError(path_, "cannot open as gzip");
    gzbuffer(static_cast<gzFile>(gz_), 1 << 20);
    fd_ = -1;  // owned by zlib now
  }
}

TextFile::~TextFile() {
  if (map_) ::munmap(map_, map_size_);
  if (gz_) gzclose(static_cast<gzFile>(gz_));
  if (fd_ >= 0) ::close(fd_);
}

std::size_t TextFile::read(char* out, std::size_t n) {
  if (gz_) {
    const int got = gzread(static_cast<gzFile>(gz_), out, static_cast<unsigned>(n));
    if (got < 0) {
      int err = 0;
      const char* msg = gzerror(static_cast<gzFile>(gz_), &err);
      throw FileIOError(path_, std::string("gzip stream is damaged: ") + (msg ? msg : "?"));
    }
    return static_cast<std::size_t>(got);
  }
  std::size_t total = 0;
  while (total < n) {
    const ssize_t got = ::read(fd_, out + total, n - total);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw FileIOError(path_, std::string("read failed: ") + std::strerror(errno));
    }
    if (got == 0) break;
    total += static_cast<std::size_t>(got);
  }
  return total;
}

void TextFile::seek(std::uint64_t offset) {
  if (gz_) {
    if (gzseek(static_cast<gzFile>(gz_), static_cast<z_off_t>(offset), SEEK_SET) < 0)
      throw FileIOError(path_,
                        "cannot seek to byte " + std::to_string(offset) + " of the gzip stream");
    return;
  }
  if (::lseek(fd_, static_cast<off_t>(offset), SEEK_SET) < 0)
    throw FileIOError(path_, "cannot seek to byte " + std::to_string(offset));
}

std::string TextFile::read_range(std::uint64_t offset, std::size_t n) {
  std::string s;
  read_range(offset, n, s);
  return s;
}

void TextFile::read_range(std::uint64_t offset, std::size_t n, std::string& out) {
  seek(offset);
  out.resize(n);
  out.resize(read(out.data(), n));
}

std::string_view TextFile::view(std::uint64_t offset, std::size_t n, std::string& scratch) {
  if (gz_) {
    read_range(offset, n, scratch);
    return scratch;
  }
  if (map_) ::munmap(map_, map_size_);
  map_ = nullptr;
  map_size_ = 0;
  // The file's size now, not at open: a dump may grow while it is read (a running simulation),
  // and a mapping past the end of a file that shrank would fault instead of reading short.
  struct stat st {};
  if (::fstat(fd_, &st) != 0)
    throw FileIOError(path_, std::string("cannot stat: ") + std::strerror(errno));
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (offset >= size || n == 0) return {};
  n = static_cast<std::size_t>(std::min<std::uint64_t>(n, size - offset));
  // Only this frame is mapped, so the pages it maps (counted in the resident set) do not
  // accumulate over a long file.
  const auto page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
  const std::uint64_t start = offset / page * page;
  const std::size_t len = static_cast<std::size_t>(offset + n - start);
  void* m =
      ::mmap(nullptr, len, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd_, static_cast<off_t>(start));
  if (m == MAP_FAILED) {  // e.g. a file system without mmap
    read_range(offset, n, scratch);
    return scratch;
  }
  map_ = m;
  map_size_ = len;
  return {static_cast<const char*>(m) + (offset - start), n};
}

}  // namespace granpipe::io::lammps
