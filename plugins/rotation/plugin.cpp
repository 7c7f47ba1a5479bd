// Entry glue only: the measure lives in rotation.cpp.
#include <granpipe/plugin.hpp>

#include "rotation.hpp"

GRANPIPE_PLUGIN("rotation", granpipe::plugins::Rotation)
