// Entry glue only: the measure lives in fabric.cpp.
#include <granpipe/plugin.hpp>

#include "fabric.hpp"

GRANPIPE_PLUGIN("fabric", granpipe::plugins::Fabric)
