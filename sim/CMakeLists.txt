# sim/: producers of trajectories: the quasi-static packer and the DEM core (sim/src/dem).
add_library(granpipe_sim STATIC src/quasistatic_packer.cpp src/dem/system.cpp src/dem/scene_file.cpp
            src/dem/simulation.cpp src/dem/state_archive.cpp src/dem/scene_memory.cpp
            src/dem/contact_lanes.cpp src/dem/kick_drift.cpp)
# The contact law's block loop (contact_lanes.cpp) vectorises only without errno (its square
# roots) and trapping floating point (its selects), neither of which changes a value; without
# contraction into FMA its AVX-512 and AVX2 versions give the baseline's bits.
set_source_files_properties(src/dem/contact_lanes.cpp src/dem/kick_drift.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
target_include_directories(granpipe_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granpipe_sim PUBLIC granpipe_sdk PRIVATE yaml-cpp)
granpipe_warnings(granpipe_sim)

add_executable(granpipe-pack src/pack_main.cpp)
target_link_libraries(granpipe-pack PRIVATE granpipe_sim granpipe_io spdlog::spdlog CLI11::CLI11)
set_target_properties(granpipe-pack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
granpipe_warnings(granpipe-pack)
install(TARGETS granpipe-pack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(GRANPIPE_BUILD_TESTS)
  add_executable(dem_test tests/dem_contact_test.cpp tests/dem_hertz_test.cpp tests/dem_system_test.cpp
                          tests/dem_scene_test.cpp tests/dem_contact_lanes_test.cpp
                          tests/dem_kick_drift_test.cpp)
  target_link_libraries(dem_test PRIVATE granpipe_sim GTest::gtest_main)
  granpipe_warnings(dem_test)
  gtest_discover_tests(dem_test)
endif()
