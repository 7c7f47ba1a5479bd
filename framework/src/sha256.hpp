// SHA-256 of a file, for provenance (FIPS 180-4). Small enough to keep in-tree rather than
// adding a crypto library dependency for one hash.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace granpipe {

/// Lowercase hex digest of the bytes of `data`.
std::string sha256_hex(const std::string& data);
/// Lowercase hex digest of a file's content. @throws FileIOError when unreadable.
std::string sha256_file(const std::filesystem::path& file);

}  // namespace granpipe
