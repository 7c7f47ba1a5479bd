# Tests that cross modules: SDK, io, pipeline, loader faults, the CLI end to end, outside
# readers, and the out-of-tree plugin build.

# The test-only plugin, in a folder of its own so that `granpipe plugins` does not list it.
set(TESTKIT_DIR ${CMAKE_BINARY_DIR}/tests/plugins/testkit)
set(GRANPIPE_PLUGIN_OUTPUT_DIR ${TESTKIT_DIR})
unset(GRANPIPE_INSTALL_PLUGIN_DIR)  # test plugins are never installed
granpipe_add_plugin(testkit SOURCES testkit/testkit.cpp)
set_target_properties(testkit PROPERTIES EXCLUDE_FROM_ALL OFF)
# The same plugin rebuilt as probe 0.2.0 (another output), under the same file name.
set(TESTKIT_V2_DIR ${CMAKE_BINARY_DIR}/tests/plugins/testkit_v2)
granpipe_add_plugin(testkit_v2 SOURCES testkit/testkit.cpp)
target_compile_definitions(testkit_v2 PRIVATE TESTKIT_V2)
set_target_properties(testkit_v2 PROPERTIES OUTPUT_NAME granpipe_testkit
  LIBRARY_OUTPUT_DIRECTORY ${TESTKIT_V2_DIR})

# One deliberately broken plugin per fault, each in its own folder.
set(FAULTS_DIR ${CMAKE_BINARY_DIR}/tests/faults)
function(fault_fixture name)
  cmake_parse_arguments(ARG "" "DIR;INCLUDE" "DEFS" ${ARGN})
  if(NOT ARG_DIR)
    set(ARG_DIR ${name})
  endif()
  add_library(fault_${name} MODULE fixtures/fault_plugin.cpp)
  target_link_libraries(fault_${name} PRIVATE granpipe_sdk)
  target_compile_definitions(fault_${name} PRIVATE ${ARG_DEFS})
  if(ARG_INCLUDE)
    target_include_directories(fault_${name} BEFORE PRIVATE ${ARG_INCLUDE})
  endif()
  set_target_properties(fault_${name} PROPERTIES PREFIX "" OUTPUT_NAME "granpipe_fault_${name}"
    LIBRARY_OUTPUT_DIRECTORY ${FAULTS_DIR}/${ARG_DIR})
  set(ALL_FAULTS ${ALL_FAULTS} fault_${name} PARENT_SCOPE)
endfunction()
fault_fixture(missing_symbol DEFS FAULT_MISSING_SYMBOL)
fault_fixture(wrong_major_symbol DEFS FAULT_WRONG_MAJOR_SYMBOL)
fault_fixture(abi_major DEFS FAULT_ABI_MAJOR)
fault_fixture(abi_minor_newer DEFS FAULT_ABI_MINOR_NEWER)
fault_fixture(struct_too_large DEFS FAULT_STRUCT_TOO_LARGE)
fault_fixture(build_tag DEFS FAULT_BUILD_TAG)
fault_fixture(init_fails DEFS FAULT_INIT)
fault_fixture(bad_figure DEFS FAULT_BAD_FIGURE)
fault_fixture(bad_figure_text DEFS FAULT_BAD_FIGURE_TEXT)
fault_fixture(minor2_entry DEFS FAULT_MINOR2_ENTRY)
fault_fixture(duplicate_a DIR duplicate DEFS FAULT_ID="dup_measure")
fault_fixture(duplicate_b DIR duplicate DEFS FAULT_ID="dup_measure")
fault_fixture(good DEFS FAULT_ID="fault_good")
fault_fixture(granpipe_minor DEFS FAULT_GRANPIPE_MINOR)
# The SDK headers as a third party might have them: Table with one member more.
set(EXTRA_MEMBER_SDK ${CMAKE_BINARY_DIR}/tests/extra_member_sdk)
file(COPY ${CMAKE_SOURCE_DIR}/framework/include/granpipe DESTINATION ${EXTRA_MEMBER_SDK})
file(READ ${CMAKE_SOURCE_DIR}/framework/include/granpipe/table.hpp TABLE_HPP)
string(REPLACE "  std::vector<Column> columns_;" "  std::vector<Column> columns_;\n  int extra_member_ = 0;"
  TABLE_HPP_PATCHED "${TABLE_HPP}")
if(TABLE_HPP_PATCHED STREQUAL TABLE_HPP)
  message(FATAL_ERROR "tests: Table's last member moved; update the table_member fixture")
endif()
file(WRITE ${EXTRA_MEMBER_SDK}/granpipe/table.hpp "${TABLE_HPP_PATCHED}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/framework/include/granpipe/table.hpp)
fault_fixture(table_member INCLUDE ${EXTRA_MEMBER_SDK})

set(TEST_DEFS
  GRANPIPE_BINARY_DIR="${CMAKE_BINARY_DIR}"
  GRANPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  TESTKIT_DIR="${TESTKIT_DIR}"
  TESTKIT_V2_DIR="${TESTKIT_V2_DIR}"
  FAULTS_DIR="${FAULTS_DIR}"
  SYSTEM_PYTHON="/usr/bin/python3")

function(granpipe_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${TEST_DEFS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  granpipe_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
endfunction()

granpipe_test(sdk_test SOURCES sdk_cell_test.cpp sdk_stats_test.cpp sdk_bootstrap_test.cpp sdk_table_test.cpp large_buffer_test.cpp sha256_test.cpp
  frame_record_test.cpp
  LIBS granpipe_core)
granpipe_test(h5md_test SOURCES h5md_test.cpp LIBS granpipe_io granpipe_sim)
granpipe_test(pipeline_test SOURCES pipeline_test.cpp run_order_test.cpp LIBS granpipe_core)
add_dependencies(pipeline_test testkit coordination)
granpipe_test(rank_status_test SOURCES rank_status_test.cpp LIBS granpipe_core)
granpipe_test(cell_strain_test SOURCES cell_strain_test.cpp LIBS granpipe_core)
granpipe_test(units_test SOURCES units_test.cpp run_costs_test.cpp LIBS granpipe_core)
granpipe_test(report_figures_test SOURCES report_figures_test.cpp LIBS granpipe_core)
granpipe_test(report_profile_test SOURCES report_profile_test.cpp LIBS granpipe_core)
granpipe_test(loader_test SOURCES loader_test.cpp LIBS granpipe_core)
add_dependencies(loader_test ${ALL_FAULTS} testkit coordination)
granpipe_test(cli_test SOURCES cli_test.cpp LIBS granpipe_io granpipe_sim)
add_dependencies(cli_test granpipe testkit testkit_v2 coordination fabric particle_stress rotation void_cells
  delaunay_cells mean_field discrete_metric cell_gradient ${ALL_FAULTS} granpipe-pack)

granpipe_test(run_integrity_test SOURCES run_integrity_test.cpp)
add_dependencies(run_integrity_test granpipe granpipe-pack testkit testkit_v2 coordination particle_stress)

# Outside readers: h5py and MDAnalysis open a 3D file granpipe wrote.
add_executable(write_h5md_sample tools/write_h5md_sample.cpp)
target_link_libraries(write_h5md_sample PRIVATE granpipe_io)
add_test(NAME h5md_as_3d_mdanalysis
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/h5md_as_3d.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/h5md_as_3d)
set_tests_properties(h5md_as_3d_mdanalysis PROPERTIES TIMEOUT 900)
# The block bootstrap's intervals through a real run of every measure (Debian's h5py).
add_test(NAME bootstrap_run
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bootstrap_run.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/bootstrap_run)
set_tests_properties(bootstrap_run PROPERTIES TIMEOUT 900)
add_test(NAME h5md_crossread_h5py_mdanalysis
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/h5md_crossread.py $<TARGET_FILE:write_h5md_sample>
          ${CMAKE_CURRENT_BINARY_DIR}/crossread)

# The out-of-tree plugin: install granpipe, build examples/plugin_template against it with
# find_package(granpipe), run it in a pipeline through the installed binary.
# The Python package (python/granpipe) by Debian's /usr/bin/python3: runs and DataFrames.
# 193 s under ASan on a loaded machine (granpipe-pack and the runs are the ASan binaries).
add_test(NAME python_package
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_granpipe.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/python_package)
set_tests_properties(python_package PROPERTIES TIMEOUT 900
  ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/python;GRANPIPE_BUILD=${CMAKE_BINARY_DIR};GRANPIPE_EXPECT_MODULE=${GRANPIPE_PYTHON_MODULE}")
add_test(NAME out_of_tree_plugin
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree_plugin.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/out_of_tree)
set_tests_properties(out_of_tree_plugin PROPERTIES TIMEOUT 600)

# Real LAMMPS output: the scenes are run once (Debian's lmp), then read by the tests.
set(LAMMPS_SCENES_DIR ${CMAKE_CURRENT_BINARY_DIR}/lammps_scenes)
add_test(NAME lammps_make_scenes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lammps/make_scenes.sh ${LAMMPS_SCENES_DIR})
set_tests_properties(lammps_make_scenes PROPERTIES FIXTURES_SETUP lammps_scenes TIMEOUT 300)
add_executable(lammps_real_test lammps_real_test.cpp ${CMAKE_SOURCE_DIR}/plugins/coordination/coordination.cpp)
target_link_libraries(lammps_real_test PRIVATE granpipe_io spdlog::spdlog GTest::gtest_main)
target_compile_definitions(lammps_real_test PRIVATE LAMMPS_SCENES_DIR="${LAMMPS_SCENES_DIR}")
granpipe_warnings(lammps_real_test)
gtest_discover_tests(lammps_real_test PROPERTIES FIXTURES_REQUIRED lammps_scenes)
granpipe_test(lammps_dump_test SOURCES lammps_dump_test.cpp LIBS granpipe_io)
find_package(ZLIB REQUIRED)
granpipe_test(outside_dumps_test SOURCES outside_dumps_test.cpp LIBS granpipe_io spdlog::spdlog ZLIB::ZLIB)
granpipe_test(kinematics_test SOURCES kinematics_test.cpp LIBS granpipe_io)
target_include_directories(kinematics_test PRIVATE ${CMAKE_SOURCE_DIR}/io/src)
# The reader's internals (the decimal fast path) are tested directly.
target_include_directories(lammps_dump_test PRIVATE ${CMAKE_SOURCE_DIR}/io/src)
# Linked to the parser alone, as the fuzz target is: a log call in it fails this link.
granpipe_test(dump_rows_test SOURCES dump_rows_test.cpp LIBS granpipe_dump_parser)
# Again with the AVX-512 conversions off, so that the baseline path is tested on the machines
# that have them too.
gtest_discover_tests(dump_rows_test TEST_PREFIX "NoAvx512." DISCOVERY_TIMEOUT 30
  TEST_FILTER "-Decimal.FourAtATime*:TokenIndex.Avx512*:LineMasks.Avx512*"
  PROPERTIES ENVIRONMENT "GRANPIPE_NO_AVX512=1")
add_executable(cli_lammps_test cli_lammps_test.cpp)
target_link_libraries(cli_lammps_test PRIVATE GTest::gtest_main)
target_compile_definitions(cli_lammps_test PRIVATE ${TEST_DEFS} LAMMPS_SCENES_DIR="${LAMMPS_SCENES_DIR}")
target_include_directories(cli_lammps_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(cli_lammps_test granpipe coordination)
gtest_discover_tests(cli_lammps_test PROPERTIES FIXTURES_REQUIRED lammps_scenes)
granpipe_test(contact_detection_test SOURCES contact_detection_test.cpp LIBS granpipe_io)
# granpipe simulate from an existing packing: our H5MD, LAMMPS data files and dumps.
add_executable(initial_packing_test initial_packing_test.cpp)
target_link_libraries(initial_packing_test PRIVATE granpipe_io GTest::gtest_main)
target_compile_definitions(initial_packing_test PRIVATE ${TEST_DEFS} LAMMPS_SCENES_DIR="${LAMMPS_SCENES_DIR}")
target_include_directories(initial_packing_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(initial_packing_test granpipe)
granpipe_warnings(initial_packing_test)
gtest_discover_tests(initial_packing_test PROPERTIES FIXTURES_REQUIRED lammps_scenes)
# granpipe convert: dumps <-> H5MD, with Debian's lmp reading granpipe's dump back.
add_executable(convert_test convert_test.cpp)
target_link_libraries(convert_test PRIVATE granpipe_io GTest::gtest_main)
target_compile_definitions(convert_test PRIVATE ${TEST_DEFS} LAMMPS_SCENES_DIR="${LAMMPS_SCENES_DIR}")
target_include_directories(convert_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
granpipe_warnings(convert_test)
add_dependencies(convert_test granpipe)
gtest_discover_tests(convert_test PROPERTIES FIXTURES_REQUIRED lammps_scenes)

# Real LIGGGHTS output: the scene is run by Debian's liggghts, then read by the tests.
set(LIGGGHTS_SCENES_DIR ${CMAKE_CURRENT_BINARY_DIR}/liggghts_scenes)
add_test(NAME liggghts_make_scenes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/liggghts/make_scenes.sh ${LIGGGHTS_SCENES_DIR})
set_tests_properties(liggghts_make_scenes PROPERTIES FIXTURES_SETUP liggghts_scenes TIMEOUT 300)
add_executable(liggghts_real_test liggghts_real_test.cpp)
target_link_libraries(liggghts_real_test PRIVATE granpipe_io spdlog::spdlog GTest::gtest_main)
target_compile_definitions(liggghts_real_test PRIVATE ${TEST_DEFS} LIGGGHTS_SCENES_DIR="${LIGGGHTS_SCENES_DIR}")
target_include_directories(liggghts_real_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
granpipe_warnings(liggghts_real_test)
gtest_discover_tests(liggghts_real_test PROPERTIES FIXTURES_REQUIRED liggghts_scenes)
add_executable(hertz_liggghts_test hertz_liggghts_test.cpp)
target_link_libraries(hertz_liggghts_test PRIVATE granpipe_io granpipe_sim GTest::gtest_main)
target_compile_definitions(hertz_liggghts_test PRIVATE LIGGGHTS_SCENES_DIR="${LIGGGHTS_SCENES_DIR}")
granpipe_warnings(hertz_liggghts_test)
gtest_discover_tests(hertz_liggghts_test PROPERTIES FIXTURES_REQUIRED liggghts_scenes)

# The static measures on real LAMMPS and LIGGGHTS output, through the loader.
add_executable(statics_real_test statics_real_test.cpp)
target_link_libraries(statics_real_test PRIVATE granpipe::testing granpipe_core GTest::gtest_main)
target_compile_definitions(statics_real_test PRIVATE LAMMPS_SCENES_DIR="${LAMMPS_SCENES_DIR}"
  LIGGGHTS_SCENES_DIR="${LIGGGHTS_SCENES_DIR}")
granpipe_warnings(statics_real_test)
add_dependencies(statics_real_test coordination fabric particle_stress void_cells delaunay_cells)
gtest_discover_tests(statics_real_test PROPERTIES FIXTURES_REQUIRED "lammps_scenes;liggghts_scenes")

# Outside output at the size users have: paper-size deforming boxes by 1 and 2 MPI
# processes, a tilt flip, a restart appended (Debian's lmp, about 30 s).
set(OUTSIDE_SCENES_DIR ${CMAKE_CURRENT_BINARY_DIR}/outside_scenes)
add_test(NAME lammps_make_outside_scenes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lammps/make_outside_scenes.sh ${OUTSIDE_SCENES_DIR})
set_tests_properties(lammps_make_outside_scenes PROPERTIES FIXTURES_SETUP outside_scenes TIMEOUT 600)
add_executable(outside_real_test outside_real_test.cpp)
target_link_libraries(outside_real_test PRIVATE granpipe::testing granpipe_core GTest::gtest_main)
target_compile_definitions(outside_real_test PRIVATE ${TEST_DEFS}
  OUTSIDE_SCENES_DIR="${OUTSIDE_SCENES_DIR}")
target_include_directories(outside_real_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
granpipe_warnings(outside_real_test)
add_dependencies(outside_real_test granpipe coordination particle_stress)
gtest_discover_tests(outside_real_test PROPERTIES FIXTURES_REQUIRED outside_scenes)

# The kinematic measures on real LAMMPS output, through the loader.
add_executable(kinematics_real_test kinematics_real_test.cpp)
target_link_libraries(kinematics_real_test PRIVATE granpipe::testing granpipe_core GTest::gtest_main)
target_compile_definitions(kinematics_real_test PRIVATE LAMMPS_SCENES_DIR="${LAMMPS_SCENES_DIR}")
granpipe_warnings(kinematics_real_test)
add_dependencies(kinematics_real_test coordination mean_field void_cells cell_gradient discrete_metric)
gtest_discover_tests(kinematics_real_test PROPERTIES FIXTURES_REQUIRED lammps_scenes)

# The repository stands alone: nothing in it points at a folder outside it.
add_test(NAME repository_stands_alone COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stands_alone.sh ${CMAKE_SOURCE_DIR})

# Frames over MPI ranks (mpirun -np 2 and 3 on the paper-size outside dumps).
if(GRANPIPE_MPI)
  find_program(MPIRUN NAMES mpirun mpiexec REQUIRED)
  add_test(NAME mpi_run
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_run.sh $<TARGET_FILE:granpipe> ${OUTSIDE_SCENES_DIR}
            ${TESTKIT_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mpi_run)
  # Under ASan, only LeakSanitizer is off here: Open MPI keeps about 3,000 allocations until
  # exit, from frames LSan cannot name (so no suppression matches them). Every other check of
  # ASan and UBSan stays on, and the same granpipe code is leak-checked by the other tests.
  # About 40 s here in Release and 800 s under ASan (the paper-size runs): the timeout is for
  # the latter on a slower machine.
  set_tests_properties(mpi_run PROPERTIES FIXTURES_REQUIRED outside_scenes TIMEOUT 1800
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
