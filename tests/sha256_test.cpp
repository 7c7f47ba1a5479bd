#include <gtest/gtest.h>

#include <random>

#include "sha256.hpp"

// FIPS 180-4 / NIST example vectors.
TEST(Sha256Test, KnownVectors) {
  EXPECT_EQ(granpipe::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(granpipe::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(granpipe::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(granpipe::sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// The SHA extensions' path (where the CPU has them) against the portable one, at every length
// around the block and buffer boundaries and on a few MB of random bytes.
TEST(Sha256Test, TheHardwarePathIsThePortableOne) {
  if (!granpipe::sha256_uses_hardware()) GTEST_SKIP() << "this CPU has no SHA extensions";
  std::mt19937_64 rng(9);
  std::string bytes(3 << 20, '\0');
  for (char& c : bytes) c = static_cast<char>(rng());
  for (std::size_t n = 0; n < 300; ++n)
    ASSERT_EQ(granpipe::sha256_hex(bytes.substr(0, n)),
              granpipe::sha256_hex(bytes.substr(0, n), granpipe::Sha256Engine::kPortable))
        << n << " bytes";
  EXPECT_EQ(granpipe::sha256_hex(bytes),
            granpipe::sha256_hex(bytes, granpipe::Sha256Engine::kPortable));
}
