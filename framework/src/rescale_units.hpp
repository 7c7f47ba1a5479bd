// granpipe convert --to-units: a frame's numbers taken from one unit style to another.
#pragma once

#include <set>
#include <string>

#include "granpipe/frame.hpp"
#include "granpipe_io/unit_styles.hpp"

namespace granpipe {

/// `f` with its numbers in `to` instead of `from`: the time, the cell (vectors and origin),
/// the velocity gradients, and every float column whose dimension unit_styles.hpp knows
/// (position, radius, velocity, force, angular velocity, torque, mass; contact force, point,
/// torque). Ids, steps and integer columns stay. A float column of unknown dimension is left
/// as it is and its name added to `kept` ("particles.x" / "contacts.x"), for the caller to say.
/// @pre from and to are physical (not reduced) styles.
Frame rescale_units(const Frame& f, const io::UnitStyle& from, const io::UnitStyle& to,
                    std::set<std::string>& kept);

}  // namespace granpipe
