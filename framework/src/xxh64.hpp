// XXH64 (Yann Collet's xxHash, 64-bit, seed 0), fed in pieces: the frame records' checksum.
// A record of a 10⁶-particle frame is about 900 MB; FNV-1a, a byte at a time, took about
// 1.5 s of each write and each read of one here, XXH64 takes a word of four lanes per step
// (~100 ms). It guards against truncation and damage, not against an adversary. Fed in any
// split, the digest is that of the concatenation (tested against xxHash's published values).
#pragma once

#include <cstdint>
#include <cstring>

namespace granpipe {

class Xxh64 {
 public:
  void update(const void* data, std::size_t n) {
    auto p = static_cast<const unsigned char*>(data);
    total_ += n;
    // held_ is below 32 always; the mask says so to GCC, whose -Warray-bounds could not tell.
    const std::size_t held = held_ & 31;
    if (n < 32 - held) {                       // not a whole stripe yet
      if (n) std::memcpy(tail_ + held, p, n);  // (data may be null when n is 0)
      held_ = held + n;
      return;
    }
    if (held) {  // complete the stripe held over from the last piece
      const std::size_t fill = 32 - held;
      std::memcpy(tail_ + held, p, fill);
      stripe(tail_);
      p += fill;
      n -= fill;
    }
    for (; n >= 32; p += 32, n -= 32) stripe(p);
    if (n) std::memcpy(tail_, p, n);
    held_ = n;
  }

  std::uint64_t digest() const {
    std::uint64_t h;
    if (total_ >= 32) {
      h = rotl(v_[0], 1) + rotl(v_[1], 7) + rotl(v_[2], 12) + rotl(v_[3], 18);
      for (std::uint64_t v : v_) h = (h ^ round(0, v)) * kP1 + kP4;
    } else {
      h = kP5;
    }
    h += total_;
    const unsigned char* p = tail_;
    std::size_t n = held_;
    for (; n >= 8; p += 8, n -= 8) h = rotl(h ^ round(0, load<std::uint64_t>(p)), 27) * kP1 + kP4;
    if (n >= 4) {
      h = rotl(h ^ (load<std::uint32_t>(p) * kP1), 23) * kP2 + kP3;
      p += 4;
      n -= 4;
    }
    for (; n; ++p, --n) h = rotl(h ^ (*p * kP5), 11) * kP1;
    h ^= h >> 33;
    h *= kP2;
    h ^= h >> 29;
    h *= kP3;
    h ^= h >> 32;
    return h;
  }

 private:
  static constexpr std::uint64_t kP1 = 0x9E3779B185EBCA87ull, kP2 = 0xC2B2AE3D27D4EB4Full,
                                 kP3 = 0x165667B19E3779F9ull, kP4 = 0x85EBCA77C2B2AE63ull,
                                 kP5 = 0x27D4EB2F165667C5ull;
  static std::uint64_t rotl(std::uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
  static std::uint64_t round(std::uint64_t acc, std::uint64_t in) {
    return rotl(acc + in * kP2, 31) * kP1;
  }
  template <class T>
  static T load(const unsigned char* p) {  // little-endian, as the records are
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  void stripe(const unsigned char* p) {
    for (int k = 0; k < 4; ++k) v_[k] = round(v_[k], load<std::uint64_t>(p + 8 * k));
  }

  std::uint64_t v_[4] = {kP1 + kP2, kP2, 0, 0 - kP1};
  unsigned char tail_[32] = {};
  std::size_t held_ = 0;
  std::uint64_t total_ = 0;
};

}  // namespace granpipe
