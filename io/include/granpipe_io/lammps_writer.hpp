// Writes frames as LAMMPS text dumps: `dump custom` for the particles and, when the frame
// has contacts, `dump local` for them, so that LAMMPS (read_dump, rerun), OVITO and
// granpipe itself read what granpipe makes.
#pragma once

#include <cstdio>
#include <string>

#include "granpipe/frame.hpp"

namespace granpipe::io {

/// Column conventions (docs: io/LAMMPS_DUMPS.md, "Writing"):
/// - atoms: `id type radius x y z ix iy iz vx vy vz omegax omegay omegaz fx fy fz` then
///   every other column by its name (vectors as NAME[1] NAME[2] ...); only the columns the
///   frame has, but always a type (1 when the frame has none). A 2D frame
///   still writes z (= 0) and a z bound of [-0.5, 0.5], as LAMMPS's dimension 2 does.
/// - contacts: `id1 id2 fx fy fz [px py pz] [overlap]` (z = 0 in 2D), the force on id1 (LAMMPS
///   pair/local's convention; granpipe's own force is i's on j, so this is its negative).
///   Read back with contact_columns {id1: id1, id2: id2, force: [fx, fy, fz], force_on: id1}.
/// - numbers with 17 significant digits (exact round trip); boxes orthogonal or restricted
///   triclinic (bounding-box form); a cell that is not upper triangular is refused.
class LammpsDumpWriter {
 public:
  /// Creates (truncates) the files; `contacts_path` empty: no contact dump.
  /// @throws FileIOError when a file cannot be created.
  LammpsDumpWriter(std::string atoms_path, std::string contacts_path);
  ~LammpsDumpWriter();
  LammpsDumpWriter(const LammpsDumpWriter&) = delete;
  LammpsDumpWriter& operator=(const LammpsDumpWriter&) = delete;

  /// @throws InputError for a cell LAMMPS cannot represent; FileIOError on a write failure.
  void append(const Frame& frame);
  /// Flushes and closes; @throws FileIOError when the data did not reach the files.
  void close();

 private:
  std::string atoms_path_, contacts_path_;
  std::FILE* atoms_ = nullptr;
  std::FILE* contacts_ = nullptr;
};

}  // namespace granpipe::io
