# The LAMMPS dump parser (index, rows, the AVX-512 conversions) logs nothing and needs no
# HDF5: the dump-parser fuzz target and dump_rows_test link it alone, so that a log line or
# an HDF5 call creeping in fails the ordinary build, not only the fuzz build.
add_library(granpipe_dump_parser STATIC
  src/lammps/text_file.cpp
  src/lammps/dump_index.cpp
  src/lammps/dump_frame.cpp
  src/lammps/decimal_avx512.cpp
  src/lammps/token_index_avx512.cpp
  src/lammps/line_masks_avx512.cpp)
find_package(ZLIB REQUIRED)
target_include_directories(granpipe_dump_parser PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(granpipe_dump_parser PUBLIC granpipe_sdk PRIVATE ZLIB::ZLIB)
granpipe_warnings(granpipe_dump_parser)

add_library(granpipe_io STATIC
  src/hdf5_util.cpp
  src/h5md_writer.cpp
  src/unit_styles.cpp
  src/h5md_reader.cpp
  src/open_source.cpp
  src/finite_difference_source.cpp
  src/contact_detection.cpp
  src/kinematics.cpp
  src/fit_sums_avx512.cpp
  src/lammps/lammps_source.cpp
  src/lammps/lammps_writer.cpp
  src/lammps/lammps_data.cpp)
target_include_directories(granpipe_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${HDF5_INCLUDE_DIRS})
target_link_libraries(granpipe_io PUBLIC granpipe_sdk ${HDF5_C_LIBRARIES} PRIVATE granpipe_dump_parser ZLIB::ZLIB spdlog::spdlog)
target_compile_definitions(granpipe_io PUBLIC ${HDF5_DEFINITIONS})
granpipe_warnings(granpipe_io)
