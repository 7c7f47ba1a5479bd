// Byte access to a text file that may be gzip-compressed, with seek to an (uncompressed)
// offset. Plain files seek directly; .gz files seek by decompressing (zlib's gzseek), so
// random access into a .gz is O(offset) while streaming through it is not. A frame is read
// into a buffer the caller keeps from frame to frame (see read_into for why not a memory map).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "granpipe/table.hpp"

namespace granpipe::io::lammps {

/// Bytes recycled between frames: not zeroed, and on huge pages once large.
using ByteBuffer = LargeVector<char>;

class TextFile {
 public:
  /// @throws FileIOError when the file cannot be opened.
  explicit TextFile(std::string path);
  ~TextFile();
  TextFile(const TextFile&) = delete;
  TextFile& operator=(const TextFile&) = delete;

  const std::string& path() const { return path_; }
  bool compressed() const { return gz_ != nullptr; }
  /// Reads up to n bytes at the current offset; returns the count (0 at the end).
  std::size_t read(char* out, std::size_t n);
  void seek(std::uint64_t offset);
  /// Reads [offset, offset + n) (fewer at the end of the file).
  std::string read_range(std::uint64_t offset, std::size_t n);
  using Buffer = ByteBuffer;
  /// Reads [offset, offset + n) (fewer at the end of the file) into `into`, reusing its
  /// storage, and returns a view of it (valid until `into` changes).
  std::string_view read_into(std::uint64_t offset, std::size_t n, Buffer& into);

 private:
  /// After a gzip error: the bytes from uncompressed offset `at` that a fresh stream read in
  /// small steps still gives, up to n.
  std::size_t salvage(std::uint64_t at, char* out, std::size_t n);

  std::string path_;
  void* gz_ = nullptr;  // gzFile
  int fd_ = -1;
  std::uint64_t offset_ = 0;  // of the next read(), plain files
};

}  // namespace granpipe::io::lammps
