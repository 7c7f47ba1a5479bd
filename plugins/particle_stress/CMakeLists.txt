granpipe_add_plugin(particle_stress SOURCES plugin.cpp particle_stress.cpp)
granpipe_warnings(particle_stress)

if(GRANPIPE_BUILD_TESTS)
  granpipe_plugin_test(particle_stress_test SOURCES tests/particle_stress_test.cpp particle_stress.cpp
    PLUGINS particle_stress coordination delaunay_cells)
endif()
