// LAMMPS data files (read_data / write_data) of granular particles, atom_style sphere
// (LIGGGHTS: sphere or granular, the same columns): one frame with its cell, so that a
// packing made by LAMMPS can be sheared by granpipe's DEM and granpipe's packing stepped by
// LAMMPS (io/LAMMPS_DUMPS.md, "Data files").
#pragma once

#include <filesystem>
#include <string>

#include "granpipe/frame.hpp"

namespace granpipe::io {

/// Reads the Atoms (`id type diameter density x y z [ix iy iz]`) and, when present, the
/// Velocities (`id vx vy vz wx wy wz`) of a data file into a frame of `dimension` (a data
/// file does not say; 2: every z must be 0). Positions are unwrapped by the image flags; the
/// cell is the header's box (orthogonal, or triclinic with `xy xz yz`), periodic on every
/// axis. Particles: id, radius, position, velocity and angular_velocity (the last two when
/// the file has Velocities), in the file's order.
/// @throws FileIOError "FILE:LINE: what, expected" for anything malformed: a missing
/// header count or box, an atom style other than sphere, a short row, a repeated id.
Frame read_lammps_data(const std::filesystem::path& path, int dimension);

/// Writes a frame as a data file LAMMPS's read_data takes with `atom_style sphere`: the
/// header, Atoms with `density` (per atom) and wrapped positions with image flags, and
/// Velocities (zero where the frame has none). A 2D frame writes z = 0 in a box of
/// [-0.5, 0.5] (LAMMPS's `dimension 2`). Numbers with 17 significant digits.
/// @throws InputError for a cell LAMMPS cannot hold (not upper triangular) or a frame
/// without radii; FileIOError when the file cannot be written.
void write_lammps_data(const std::filesystem::path& path, const Frame& frame, double density);

}  // namespace granpipe::io
