// Byte access to a text file that may be gzip-compressed, with seek to an (uncompressed)
// offset. Plain files seek directly; .gz files seek by decompressing (zlib's gzseek), so
// random access into a .gz is O(offset) while streaming through it is not. Frames of plain
// files are viewed through a memory map: parsing reads the page cache with no copy.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace granpipe::io::lammps {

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
  /// The same into `out`, reusing its storage (no zeroing or page faults once it is big enough).
  void read_range(std::uint64_t offset, std::size_t n, std::string& out);
  /// [offset, offset + n) without a copy where possible: a plain file is memory-mapped and the
  /// view points into the mapping (valid until the next view() or the file's destruction); a
  /// .gz is decompressed into `scratch`. Fewer bytes at the end of the file.
  std::string_view view(std::uint64_t offset, std::size_t n, std::string& scratch);

 private:
  std::string path_;
  void* gz_ = nullptr;  // gzFile
  int fd_ = -1;
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
};

}  // namespace granpipe::io::lammps
