# The libFuzzer targets: clang only, with ASan + UBSan (the top-level CMakeLists instruments
# every library for coverage when GRANPIPE_FUZZ is on).
#   CXX=clang++ CC=clang cmake -S . -B build-fuzz -DGRANPIPE_FUZZ=ON -DGRANPIPE_BUILD_TESTS=OFF
#   cmake --build build-fuzz --target fuzz_dump_parser fuzz_pipeline_file fuzz_scene_file fuzz_h5md
#     fuzz_frame_record
# The dump parser's target links the parser alone (io/CMakeLists.txt): no spdlog, no HDF5.
add_executable(fuzz_dump_parser fuzz_dump_parser.cpp)
target_link_libraries(fuzz_dump_parser PRIVATE granpipe_dump_parser)

# The pipeline file, validated against the shipped plugins (built into this tree).
add_executable(fuzz_pipeline_file fuzz_pipeline_file.cpp)
target_link_libraries(fuzz_pipeline_file PRIVATE granpipe_core)
target_include_directories(fuzz_pipeline_file PRIVATE ${CMAKE_SOURCE_DIR}/framework/src)
target_compile_definitions(fuzz_pipeline_file PRIVATE FUZZ_PLUGIN_DIR="${CMAKE_BINARY_DIR}/plugins")
add_dependencies(fuzz_pipeline_file coordination fabric particle_stress rotation void_cells
  delaunay_cells mean_field discrete_metric cell_gradient)

add_executable(fuzz_scene_file fuzz_scene_file.cpp)
target_link_libraries(fuzz_scene_file PRIVATE granpipe_sim)

add_executable(fuzz_h5md fuzz_h5md.cpp)
target_link_libraries(fuzz_h5md PRIVATE granpipe_io)

# The frame records results/.partial holds (framework-internal: its headers are private).
add_executable(fuzz_frame_record fuzz_frame_record.cpp)
target_link_libraries(fuzz_frame_record PRIVATE granpipe_core)
target_include_directories(fuzz_frame_record PRIVATE ${CMAKE_SOURCE_DIR}/framework/src)

foreach(t fuzz_dump_parser fuzz_pipeline_file fuzz_scene_file fuzz_h5md fuzz_frame_record)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
