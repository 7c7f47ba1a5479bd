// The single source of truth for granpipe's version; CMake parses these three lines.
#pragma once

#define GRANPIPE_VERSION_MAJOR 0
#define GRANPIPE_VERSION_MINOR 1
#define GRANPIPE_VERSION_PATCH 0

#define GRANPIPE_STRINGIFY_(x) #x
#define GRANPIPE_STRINGIFY(x) GRANPIPE_STRINGIFY_(x)
#define GRANPIPE_VERSION_STRING                                                           \
  GRANPIPE_STRINGIFY(GRANPIPE_VERSION_MAJOR)                                              \
  "." GRANPIPE_STRINGIFY(GRANPIPE_VERSION_MINOR) "." GRANPIPE_STRINGIFY(GRANPIPE_VERSION_PATCH)
