# Benchmarks: programs that print figures (not timed tests). Run: build/bench/bench_framework
set(BENCH_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/plugins)
set(GRANPIPE_PLUGIN_OUTPUT_DIR ${BENCH_PLUGIN_DIR})
unset(GRANPIPE_INSTALL_PLUGIN_DIR)  # benchmark plugins are never installed
granpipe_add_plugin(bench_trivial SOURCES trivial_plugin.cpp)

add_executable(bench_framework bench_framework.cpp ${CMAKE_SOURCE_DIR}/plugins/coordination/coordination.cpp)
target_link_libraries(bench_framework PRIVATE granpipe_core)
target_compile_definitions(bench_framework PRIVATE BENCH_PLUGIN_DIR="${BENCH_PLUGIN_DIR}")
add_dependencies(bench_framework bench_trivial)
granpipe_warnings(bench_framework)

add_executable(bench_dump_ingest bench_dump_ingest.cpp)
target_link_libraries(bench_dump_ingest PRIVATE granpipe_io spdlog::spdlog)
granpipe_warnings(bench_dump_ingest)

add_executable(bench_rate_geometry bench_rate_geometry.cpp)
target_link_libraries(bench_rate_geometry PRIVATE granpipe_io spdlog::spdlog)
target_compile_definitions(bench_rate_geometry PRIVATE GRANPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
granpipe_warnings(bench_rate_geometry)

add_executable(bench_dem bench_dem.cpp)
target_link_libraries(bench_dem PRIVATE granpipe_sim granpipe_io)
granpipe_warnings(bench_dem)

add_executable(bench_statics bench_statics.cpp)
target_link_libraries(bench_statics PRIVATE granpipe_core)
target_compile_definitions(bench_statics PRIVATE GRANPIPE_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(bench_statics coordination fabric particle_stress rotation void_cells delaunay_cells)
granpipe_warnings(bench_statics)

add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE granpipe_core)
target_compile_definitions(bench_kinematics PRIVATE GRANPIPE_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(bench_kinematics coordination void_cells delaunay_cells discrete_metric cell_gradient)
granpipe_warnings(bench_kinematics)

add_executable(bench_space_cells bench_space_cells.cpp)
target_link_libraries(bench_space_cells PRIVATE granpipe_core granpipe_sim)
target_compile_definitions(bench_space_cells PRIVATE GRANPIPE_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(bench_space_cells coordination delaunay_cells cell_gradient)
granpipe_warnings(bench_space_cells)
