// The runs of the LIGGGHTS test scene (tests/liggghts/make_scenes.sh, Debian's liggghts 3.8),
// shared by the tests that read them. Needs LIGGGHTS_SCENES_DIR.
#pragma once

#include <memory>
#include <string>

#include "granpipe_io/lammps_source.hpp"

namespace granpipe::test {

/// The run `name` of gran3d.in ("all": its contact compute with every keyword, in the
/// documented order), as granpipe reads it.
inline std::unique_ptr<io::TrajectorySource> open_liggghts_scene(const std::string& name) {
  io::LammpsSourceOptions o;
  o.format = "liggghts";
  o.base_dir = LIGGGHTS_SCENES_DIR;
  o.atoms = {name + ".atoms.dump"};
  o.contacts = {name + ".contacts.dump"};
  o.contact_keywords = {
      "pos",    "vel",     "id",          "force",        "force_normal", "force_tangential",
      "torque", "history", "contactArea", "contactPoint", "delta"};
  o.timestep = 1e-6;
  return io::open_lammps(o);
}

}  // namespace granpipe::test
