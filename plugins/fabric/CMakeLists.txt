granpipe_add_plugin(fabric SOURCES plugin.cpp fabric.cpp)
granpipe_warnings(fabric)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(fabric_test SOURCES tests/fabric_test.cpp fabric.cpp PLUGINS fabric coordination)
endif()
