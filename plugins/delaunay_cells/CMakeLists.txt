# CGAL (header-only in Debian 12's 5.5) for the regular triangulation with exact predicates.
find_package(CGAL REQUIRED)
granpipe_add_plugin(delaunay_cells SOURCES plugin.cpp delaunay_cells.cpp)
target_link_libraries(delaunay_cells PRIVATE CGAL::CGAL)
# power_test_2.hpp: its error bound is for products and sums rounded one at a time.
target_compile_options(delaunay_cells PRIVATE -ffp-contract=off)
granpipe_warnings(delaunay_cells)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(delaunay_cells_test SOURCES tests/delaunay_cells_test.cpp
    PLUGINS delaunay_cells void_cells coordination)
  granpipe_plugin_test(power_test_2_test SOURCES tests/power_test_2_test.cpp)
  target_link_libraries(power_test_2_test PRIVATE CGAL::CGAL)
  target_compile_options(power_test_2_test PRIVATE -ffp-contract=off)
  granpipe_plugin_test(copy_code_test SOURCES tests/copy_code_test.cpp)
endif()
