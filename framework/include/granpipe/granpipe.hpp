// Umbrella header of the granpipe SDK.
#pragma once

#include "granpipe/cell.hpp"
#include "granpipe/dtype.hpp"
#include "granpipe/error.hpp"
#include "granpipe/frame.hpp"
#include "granpipe/log.hpp"
#include "granpipe/mean_field.hpp"
#include "granpipe/measure.hpp"
#include "granpipe/param.hpp"
#include "granpipe/ports.hpp"
#include "granpipe/schema.hpp"
#include "granpipe/stats.hpp"
#include "granpipe/table.hpp"
#include "granpipe/version.hpp"
