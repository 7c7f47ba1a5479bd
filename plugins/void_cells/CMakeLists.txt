granpipe_add_plugin(void_cells SOURCES plugin.cpp void_cells.cpp)
granpipe_warnings(void_cells)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(void_cells_test SOURCES tests/void_cells_test.cpp PLUGINS void_cells coordination)
endif()
