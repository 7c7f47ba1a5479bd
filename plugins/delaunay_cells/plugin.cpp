// Entry glue only: the measure lives in delaunay_cells.cpp.
#include <granpipe/plugin.hpp>

#include "delaunay_cells.hpp"

GRANPIPE_PLUGIN("delaunay_cells", granpipe::plugins::DelaunayCells)
