add_library(granpipe_io STATIC
  src/hdf5_util.cpp
  src/h5md_writer.cpp
  src/h5md_reader.cpp
  src/open_source.cpp)
target_include_directories(granpipe_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${HDF5_INCLUDE_DIRS})
target_link_libraries(granpipe_io PUBLIC granpipe_sdk ${HDF5_C_LIBRARIES})
target_compile_definitions(granpipe_io PUBLIC ${HDF5_DEFINITIONS})
granpipe_warnings(granpipe_io)
