# An out-of-tree granpipe plugin: its own project, built against an installed granpipe.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/granpipe/is/installed
#   cmake --build build
# then point a pipeline's plugin_path (or GRANPIPE_PLUGIN_PATH) at build/.
cmake_minimum_required(VERSION 3.20)
project(contact_forces_plugin LANGUAGES CXX)

find_package(granpipe 0.1 REQUIRED)
granpipe_add_plugin(contact_forces SOURCES plugin.cpp contact_forces.cpp)

# Its tests, as the shipped plugins test theirs: granpipe::testing (granpipe/testing.hpp) loads
# the built plugin through granpipe's loader. GoogleTest: Debian's libgtest-dev.
find_package(GTest)
if(GTest_FOUND)
  enable_testing()
  add_executable(contact_forces_test tests/contact_forces_test.cpp)
  target_link_libraries(contact_forces_test PRIVATE granpipe::testing GTest::gtest_main)
  target_compile_definitions(contact_forces_test PRIVATE PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  add_dependencies(contact_forces_test contact_forces)
  include(GoogleTest)
  gtest_discover_tests(contact_forces_test)
endif()
