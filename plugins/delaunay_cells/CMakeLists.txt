# CGAL (header-only in Debian 12's 5.5) for the regular triangulation with exact predicates.
find_package(CGAL REQUIRED)
granpipe_add_plugin(delaunay_cells SOURCES plugin.cpp delaunay_cells.cpp)
target_link_libraries(delaunay_cells PRIVATE CGAL::CGAL)
granpipe_warnings(delaunay_cells)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(delaunay_cells_test SOURCES tests/delaunay_cells_test.cpp
    PLUGINS delaunay_cells void_cells coordination)
endif()
