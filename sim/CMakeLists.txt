# sim/: producers of trajectories. For now the quasi-static packer; the DEM core comes with
# its own issue.
add_library(granpipe_sim STATIC src/quasistatic_packer.cpp)
target_include_directories(granpipe_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granpipe_sim PUBLIC granpipe_sdk)
granpipe_warnings(granpipe_sim)

add_executable(granpipe-pack src/pack_main.cpp)
target_link_libraries(granpipe-pack PRIVATE granpipe_sim granpipe_io spdlog::spdlog CLI11::CLI11)
set_target_properties(granpipe-pack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
granpipe_warnings(granpipe-pack)
install(TARGETS granpipe-pack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
