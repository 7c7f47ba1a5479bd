// Entry glue only: the measure lives in mean_field.cpp.
#include <granpipe/plugin.hpp>

#include "mean_field.hpp"

GRANPIPE_PLUGIN("mean_field", granpipe::plugins::MeanField)
