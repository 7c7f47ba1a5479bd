// Entry glue only: the measure lives in particle_stress.cpp.
#include <granpipe/plugin.hpp>

#include "particle_stress.hpp"

GRANPIPE_PLUGIN("particle_stress", granpipe::plugins::ParticleStress)
