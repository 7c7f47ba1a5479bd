# The dump-parser fuzzer: clang only (libFuzzer), with ASan + UBSan.
#   CXX=clang++ cmake -S . -B build-fuzz -DGRANPIPE_FUZZ=ON -DGRANPIPE_BUILD_TESTS=OFF
#   cmake --build build-fuzz --target fuzz_dump_parser
add_executable(fuzz_dump_parser fuzz_dump_parser.cpp
  ${CMAKE_SOURCE_DIR}/io/src/lammps/dump_index.cpp
  ${CMAKE_SOURCE_DIR}/io/src/lammps/dump_frame.cpp
  ${CMAKE_SOURCE_DIR}/io/src/lammps/decimal_avx512.cpp
  ${CMAKE_SOURCE_DIR}/io/src/lammps/token_index_avx512.cpp
  ${CMAKE_SOURCE_DIR}/io/src/lammps/line_masks_avx512.cpp
  ${CMAKE_SOURCE_DIR}/io/src/lammps/text_file.cpp)
target_link_libraries(fuzz_dump_parser PRIVATE granpipe_sdk ZLIB::ZLIB)
target_compile_options(fuzz_dump_parser PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
target_link_options(fuzz_dump_parser PRIVATE -fsanitize=fuzzer,address,undefined)
