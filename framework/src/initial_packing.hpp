// The packing a DEM scene starts from (`initial: {from: FILE, frame: K}`): one frame of our
// H5MD, a LAMMPS or LIGGGHTS dump, or a LAMMPS data file, read with the readers the
// pipeline uses, for sim::dem::run_scene.
#pragma once

#include "granpipe/frame.hpp"
#include "granpipe_sim/dem/scene.hpp"

namespace granpipe {

/// Reads frame initial.frame (negative: from the end) of initial.from. `dimension`: the
/// scene's particles.dimension, which a data file needs (it does not say) and any other
/// file must agree with when `dimension_given`.
/// @throws InputError "SCENE:LINE:COL: initial.from: FILE: what" for a frame out of range, a
/// format that cannot be told, a dimension that disagrees; the readers' FileIOError (file,
/// line or frame, field) for malformed data.
Frame read_initial_packing(const sim::dem::InitialState& initial, int dimension,
                           bool dimension_given);

}  // namespace granpipe
