granpipe_add_plugin(mean_field SOURCES plugin.cpp mean_field.cpp)
granpipe_warnings(mean_field)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(mean_field_test SOURCES tests/mean_field_test.cpp PLUGINS mean_field)
endif()
