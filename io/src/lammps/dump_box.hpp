// The simulation box of one dump frame, as its ITEM: BOX BOUNDS lines give it.
#pragma once

#include <Eigen/Core>
#include <array>

namespace granpipe::io::lammps {

struct DumpBox {
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();  ///< cell vectors as columns
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::array<bool, 3> periodic{true, true, true};
  bool has_flags = true;  ///< false for old dumps without boundary flags
  bool triclinic = false;
  bool general = false;  ///< "abc origin" form: coordinates are in the general frame
};

}  // namespace granpipe::io::lammps
