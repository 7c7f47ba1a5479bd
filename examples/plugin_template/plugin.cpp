// Entry glue only.
#include <granpipe/plugin.hpp>

#include "contact_forces.hpp"

GRANPIPE_PLUGIN("contact_forces_example", example::ContactForces)
