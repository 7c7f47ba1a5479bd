// A binary archive of a run's state: what a checkpoint holds. Values are written as their
// bytes (doubles bit for bit, so a resumed run continues exactly), in named sections, each
// closed by a 64-bit FNV-1a checksum of its bytes: any changed byte (a flipped bit) is found,
// and a damaged or foreign file is refused with the section and byte where it stops making
// sense. Writer and reader open the same sections in the same order.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

namespace granpipe::sim::dem {

class ArchiveWriter {
 public:
  /// Creates (truncates) `path`. @throws FileIOError when it cannot.
  explicit ArchiveWriter(const std::filesystem::path& path);
  /// Closes the open section (the first is the header, open from the start) with its
  /// checksum, and opens the next.
  void section();
  /// Closes the last section, writes what is buffered and checks the stream.
  /// @throws FileIOError when it fails.
  void close();

  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof v);
  }
  void put(const std::string& s);
  template <class Scalar, int R, int C>
  void put(const Eigen::Matrix<Scalar, R, C>& m) {
    static_assert(R > 0 && C > 0, "fixed-size matrices only");
    bytes(m.data(), sizeof(Scalar) * R * C);
  }
  template <class T>
  void put(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    for (const T& e : v) put(e);
  }

 private:
  void bytes(const void* p, std::size_t n);
  std::filesystem::path path_;
  std::ofstream out_;
  std::uint64_t hash_;
};

class ArchiveReader {
 public:
  /// @throws FileIOError when `path` cannot be opened.
  explicit ArchiveReader(const std::filesystem::path& path);
  /// Checks the open section's checksum (a mismatch fails, naming it), then opens the next,
  /// named `what` for messages.
  void section(const std::string& what);
  /// Checks the last section's checksum, and that nothing follows it.
  void finish();

  template <class T>
  void get(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof v);
  }
  void get(std::string& s);
  template <class Scalar, int R, int C>
  void get(Eigen::Matrix<Scalar, R, C>& m) {
    bytes(m.data(), sizeof(Scalar) * R * C);
  }
  template <class T>
  void get(std::vector<T>& v) {
    v.resize(count());
    for (T& e : v) get(e);
  }
  /// A length, refused when larger than what is left of the file.
  std::size_t count();
  /// @throws FileIOError "PATH: byte B (WHAT): WHY".
  [[noreturn]] void fail(const std::string& why) const;

 private:
  void bytes(void* p, std::size_t n);
  std::filesystem::path path_;
  std::ifstream in_;
  std::uint64_t size_ = 0, at_ = 0;
  std::string what_ = "header";
  std::uint64_t hash_, section_start_ = 0;
};

}  // namespace granpipe::sim::dem
