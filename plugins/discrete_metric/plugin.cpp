// Entry glue only: the measure lives in discrete_metric.cpp.
#include <granpipe/plugin.hpp>

#include "discrete_metric.hpp"

GRANPIPE_PLUGIN("discrete_metric", granpipe::plugins::DiscreteMetric)
