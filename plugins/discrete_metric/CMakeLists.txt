find_package(Threads REQUIRED)
granpipe_add_plugin(discrete_metric SOURCES plugin.cpp discrete_metric.cpp)
target_link_libraries(discrete_metric PRIVATE Threads::Threads)
# The pair loop (pair_kernel.hpp) vectorises only without errno (its square roots) and
# without trapping floating point (its selects): nothing here reads either, and neither
# changes a value (sqrt is correctly rounded either way; no operation is reordered). No
# contraction into FMA: the loop's AVX-512 and AVX2 versions then give the baseline's bits.
# The test compiles the loop too, and must see the plugin's.
set(discrete_metric_kernel_flags -fno-math-errno -fno-trapping-math -ffp-contract=off)
target_compile_options(discrete_metric PRIVATE ${discrete_metric_kernel_flags})
granpipe_warnings(discrete_metric)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(discrete_metric_test SOURCES tests/discrete_metric_test.cpp
    PLUGINS discrete_metric coordination)
  target_compile_options(discrete_metric_test PRIVATE ${discrete_metric_kernel_flags})
endif()
