granpipe_add_plugin(cell_gradient SOURCES plugin.cpp cell_gradient.cpp)
granpipe_warnings(cell_gradient)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(cell_gradient_test SOURCES tests/cell_gradient_test.cpp
    PLUGINS cell_gradient void_cells delaunay_cells coordination)
endif()
