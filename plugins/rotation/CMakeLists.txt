granpipe_add_plugin(rotation SOURCES plugin.cpp rotation.cpp)
granpipe_warnings(rotation)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(rotation_test SOURCES tests/rotation_test.cpp
    PLUGINS rotation coordination)
endif()
