// Entry glue only: the measure lives in cell_gradient.cpp.
#include <granpipe/plugin.hpp>

#include "cell_gradient.hpp"

GRANPIPE_PLUGIN("cell_gradient", granpipe::plugins::CellGradient)
