find_package(Threads REQUIRED)
granpipe_add_plugin(discrete_metric SOURCES plugin.cpp discrete_metric.cpp)
target_link_libraries(discrete_metric PRIVATE Threads::Threads)
granpipe_warnings(discrete_metric)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(discrete_metric_test SOURCES tests/discrete_metric_test.cpp
    PLUGINS discrete_metric coordination)
endif()
