# Every subfolder with a CMakeLists.txt is a plugin: adding one edits no central list.

if(GRANPIPE_BUILD_TESTS)
  # The plugins test themselves as a third party's plugin would: granpipe::testing
  # (granpipe/testing.hpp) runs a measure through the real loader.

  # granpipe_plugin_test(NAME SOURCES a.cpp ... PLUGINS coordination ...): a test executable
  # for one plugin; PLUGINS are built first because the tests load them.
  function(granpipe_plugin_test name)
    cmake_parse_arguments(ARG "" "" "SOURCES;PLUGINS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE granpipe::testing GTest::gtest_main)
    granpipe_warnings(${name})
    if(ARG_PLUGINS)
      add_dependencies(${name} ${ARG_PLUGINS})
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
  endfunction()
endif()

file(GLOB _gp_plugin_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _gp_plugin_dirs)
foreach(dir IN LISTS _gp_plugin_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
