# The SDK: header-only, the only thing a plugin includes.
add_library(granpipe_sdk INTERFACE)
add_library(granpipe::sdk ALIAS granpipe_sdk)
set_target_properties(granpipe_sdk PROPERTIES EXPORT_NAME sdk)  # granpipe::sdk once installed
target_include_directories(granpipe_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(granpipe_sdk INTERFACE Eigen3::Eigen)
target_compile_features(granpipe_sdk INTERFACE cxx_std_20)

# The host: pipeline, DAG, loader, runner, sinks (a library so tests can link it).
add_library(granpipe_core STATIC
  src/pipeline_file.cpp
  src/pipeline_graph.cpp
  src/output_checks.cpp
  src/pad_to_3d.cpp
  src/rescale_units.cpp
  src/memory_probe.cpp
  src/allocator_policy.cpp
  src/run_costs.cpp
  src/plugin_loader.cpp
  src/measure_instance.cpp
  src/results_store.cpp
  src/cell_strain.cpp
  src/component_names.cpp
  src/frame_geometry.cpp
  src/directory_lock.cpp
  src/table_h5.cpp
  src/frame_record.cpp
  src/runner.cpp
  src/run_order.cpp
  src/ranks.cpp
  src/rank_status.cpp
  src/progress.cpp
  src/sha256.cpp
  src/source_factory.cpp
  src/convert.cpp
  src/segmented_trajectory.cpp
  src/report/results_file.cpp
  src/report/gnuplot.cpp
  src/report/declared_figures.cpp
  src/report/plot_render.cpp
  src/report/report_profile.cpp
  src/report/polygons.cpp
  src/report/snapshot.cpp
  src/report/html_report.cpp
  src/report/vtu_writer.cpp
  src/report/vtk_appended.cpp)
target_include_directories(granpipe_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(granpipe_core PUBLIC granpipe_sdk granpipe_io yaml-cpp spdlog::spdlog Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(granpipe_core PRIVATE GRANPIPE_INSTALL_PLUGIN_DIR="${GRANPIPE_INSTALL_PLUGIN_DIR}")
granpipe_warnings(granpipe_core)
find_package(ZLIB REQUIRED)
target_link_libraries(granpipe_core PRIVATE ZLIB::ZLIB)  # the VTU's compressed blocks
if(GRANPIPE_MPI)
  # Frames over MPI ranks (DISTRIBUTED.md); only ranks.cpp sees MPI.
  target_link_libraries(granpipe_core PRIVATE MPI::MPI_C)
  set_source_files_properties(src/ranks.cpp PROPERTIES COMPILE_DEFINITIONS GRANPIPE_HAVE_MPI)
endif()

# granpipe::testing: LoadedMeasure and synthetic frames (granpipe/testing.hpp) for plugin tests,
# in tree and out of tree. Shared, so that a consumer links none of its dependencies (spdlog).
add_library(granpipe_testing SHARED src/testing.cpp src/plugin_loader.cpp src/measure_instance.cpp)
add_library(granpipe::testing ALIAS granpipe_testing)
set_target_properties(granpipe_testing PROPERTIES EXPORT_NAME testing)
target_link_libraries(granpipe_testing PUBLIC granpipe_sdk PRIVATE spdlog::spdlog ${CMAKE_DL_LIBS})
target_compile_definitions(granpipe_testing PRIVATE
  GRANPIPE_INSTALL_PLUGIN_DIR="${GRANPIPE_INSTALL_PLUGIN_DIR}"
  GRANPIPE_TESTING_PLUGIN_DIRS="${CMAKE_BINARY_DIR}/plugins")
granpipe_warnings(granpipe_testing)
if(GRANPIPE_SANITIZE)
  # A sanitized library needs its runtime first in whatever executable loads it: a consumer's
  # test (the template's, out of tree) links it through this target.
  target_link_options(granpipe_testing INTERFACE -fsanitize=address,undefined)
endif()
install(TARGETS granpipe_testing EXPORT granpipeTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(granpipe src/main.cpp src/simulate_command.cpp src/initial_packing.cpp)
target_link_libraries(granpipe PRIVATE granpipe_core granpipe_sim CLI11::CLI11)
set_target_properties(granpipe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
granpipe_warnings(granpipe)
install(TARGETS granpipe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
