// Entry glue only: the measure lives in void_cells.cpp.
#include <granpipe/plugin.hpp>

#include "void_cells.hpp"

GRANPIPE_PLUGIN("void_cells", granpipe::plugins::VoidCells)
