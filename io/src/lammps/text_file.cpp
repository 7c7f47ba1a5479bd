#include "text_file.hpp"

#include <fcntl.h>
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
  if (gz_) gzclose(static_cast<gzFile>(gz_));
  if (fd_ >= 0) ::close(fd_);
}

std::size_t TextFile::read(char* out, std::size_t n) {
  if (gz_) {
    const z_off_t at = gztell(static_cast<gzFile>(gz_));
    const int got = gzread(static_cast<gzFile>(gz_), out, static_cast<unsigned>(n));
    if (got < 0) {
      int err = 0;
      std::string msg = gzerror(static_cast<gzFile>(gz_), &err);
      // zlib names the stream it was given, "<fd:4>: ...": the path is ours to name.
      if (msg.rfind("<fd:", 0) == 0 && msg.find(": ") != std::string::npos)
        msg.erase(0, msg.find(": ") + 2);
      // zlib drops all it decompressed in the failing call (up to its 2 MiB buffer): read the
      // same bytes again in small steps, so that what precedes the damage is not lost. The
      // stream is then opened afresh, since zlib's stays failed; a read that reaches the
      // damage again fails again.
      const std::size_t saved = salvage(static_cast<std::uint64_t>(at), out, n);
      gzclose(static_cast<gzFile>(gz_));
      gz_ = gzopen(path_.c_str(), "rb");
      if (!gz_) throw FileIOError(path_, "cannot open as gzip again after: " + msg);
      gzbuffer(static_cast<gzFile>(gz_), 1 << 20);
      seek(static_cast<std::uint64_t>(at) + saved);
      if (saved) return saved;
      throw FileIOError(path_, "the gzip stream is damaged: " + msg + " (at uncompressed byte " +
                                   std::to_string(at) + ")");
    }
    return static_cast<std::size_t>(got);
  }
  std::size_t total = 0;
  while (total < n) {
    const ssize_t got = ::pread(fd_, out + total, n - total, static_cast<off_t>(offset_));
    if (got < 0) {
      if (errno == EINTR) continue;
      throw FileIOError(path_, std::string("read failed: ") + std::strerror(errno));
    }
    if (got == 0) break;
    total += static_cast<std::size_t>(got);
    offset_ += static_cast<std::uint64_t>(got);
  }
  return total;
}

std::size_t TextFile::salvage(std::uint64_t at, char* out, std::size_t n) {
  gzFile g = gzopen(path_.c_str(), "rb");
  if (!g) return 0;
  gzbuffer(g, 4096);
  std::size_t total = 0;
  if (gzseek(g, static_cast<z_off_t>(at), SEEK_SET) >= 0)
    while (total < n) {
      const int got =
          gzread(g, out + total, static_cast<unsigned>(std::min<std::size_t>(n - total, 4096)));
      if (got <= 0) break;
      total += static_cast<std::size_t>(got);
    }
  gzclose(g);
  return total;
}

void TextFile::seek(std::uint64_t offset) {
  if (gz_) {
    if (gzseek(static_cast<gzFile>(gz_), static_cast<z_off_t>(offset), SEEK_SET) < 0)
      throw FileIOError(path_,
                        "cannot seek to byte " + std::to_string(offset) + " of the gzip stream");
    return;
  }
  offset_ = offset;
}

std::string TextFile::read_range(std::uint64_t offset, std::size_t n) {
  std::string out(n, '\0');
  seek(offset);
  out.resize(read(out.data(), n));
  return out;
}

// Why a copy and not a memory map of the frame (which this was): a fresh mapping costs a
// page-table entry per 4 KiB, built again for every frame. On the virtual machines where this
// was measured, those first touches made parsing a mapped 105 MB frame take 0.19 s against
// 0.13 s from a reused buffer, of which the copy out of the page cache is 0.02 s.
std::string_view TextFile::read_into(std::uint64_t offset, std::size_t n, Buffer& into) {
  if (into.capacity() < n) {  // grow without copying the old frame's bytes
    Buffer().swap(into);
    into.reserve(n);
  }
  into.resize(n);
  seek(offset);
  into.resize(read(into.data(), n));
  return {into.data(), into.size()};
}

}  // namespace granpipe::io::lammps
