// SHA-256 of a file, for provenance (FIPS 180-4). Small enough to keep in-tree rather than
// adding a crypto library dependency for one hash.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace granpipe {

/// kBest: the x86 SHA extensions where the CPU has them, else the portable code.
enum class Sha256Engine { kBest, kPortable };

/// Lowercase hex digest of the bytes of `data`.
std::string sha256_hex(const std::string& data, Sha256Engine engine = Sha256Engine::kBest);
/// Whether kBest is the hardware one on this CPU.
bool sha256_uses_hardware();
/// Lowercase hex digest of a file's content. @throws FileIOError when unreadable.
std::string sha256_file(const std::filesystem::path& file);

}  // namespace granpipe
