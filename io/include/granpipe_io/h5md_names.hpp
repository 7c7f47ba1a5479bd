// Paths of the H5MD layout, in one place for the reader and the writer.
#pragma once

namespace granpipe::io::h5md_names {
inline constexpr const char* kParticles = "particles/all";
inline constexpr const char* kContacts = "connectivity/contacts";  ///< value: (T, M, 2) ids
inline constexpr const char* kCellVelocityGradient = "observables/cell_velocity_gradient";
}  // namespace granpipe::io::h5md_names
