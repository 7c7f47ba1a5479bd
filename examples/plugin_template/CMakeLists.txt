# An out-of-tree granpipe plugin: its own project, built against an installed granpipe.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/granpipe/is/installed
#   cmake --build build
# then point a pipeline's plugin_path (or GRANPIPE_PLUGIN_PATH) at build/.
cmake_minimum_required(VERSION 3.20)
project(contact_forces_plugin LANGUAGES CXX)

find_package(granpipe 0.1 REQUIRED)
granpipe_add_plugin(contact_forces SOURCES plugin.cpp contact_forces.cpp)
