granpipe_add_plugin(coordination SOURCES plugin.cpp coordination.cpp)
granpipe_warnings(coordination)

if(GRANPIPE_BUILD_TESTS)
  add_executable(coordination_test tests/coordination_test.cpp coordination.cpp)
  target_link_libraries(coordination_test PRIVATE granpipe_sdk GTest::gtest_main)
  granpipe_warnings(coordination_test)
  gtest_discover_tests(coordination_test)
endif()
