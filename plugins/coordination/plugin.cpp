// Entry glue only: the measure lives in coordination.cpp.
#include <granpipe/plugin.hpp>

#include "coordination.hpp"

GRANPIPE_PLUGIN("coordination", granpipe::plugins::Coordination)
