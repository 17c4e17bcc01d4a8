# Test suites, labelled so that `ctest -L unit` is quick:
#   unit/        one model against analytic cases (fast)
#   functional/  several models together, statistics with fixed seeds
#   e2e/         real coordinator and worker processes over loopback DDS (see e2e/CMakeLists.txt)
find_package(GTest REQUIRED)
include(GoogleTest)

function(cafarm_test_suite name label)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE cafarm_sim GTest::gtest GTest::gtest_main ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CAFARM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

cafarm_test_suite(cafarm_unit_tests unit)
cafarm_test_suite(cafarm_functional_tests functional)
if(CAFARM_BUILD_FARM AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()

# The analysis tools' own tests (Python's unittest, Debian's /usr/bin/python3).
add_test(NAME tools.deliberative_stats COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/deliberative_stats_test.py)
set_tests_properties(tools.deliberative_stats PROPERTIES LABELS unit)
add_test(NAME tools.reproduce COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/reproduce_test.py)
set_tests_properties(tools.reproduce PROPERTIES LABELS unit)
add_test(NAME tools.report COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/report_test.py)
set_tests_properties(tools.report PROPERTIES LABELS unit)
# docs/reproduction.md's Tables 4.2, 4.5 and 6.3 from tools/reproduce.py on the built cafarm
# (about 40 s on 2 cores), asserted against the doc.
if(TARGET cafarm)
  add_test(NAME tools.reproduction_tables COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/reproduction_tables_test.py)
  set_tests_properties(tools.reproduction_tables PROPERTIES LABELS functional TIMEOUT 600
                       ENVIRONMENT "CAFARM_BINARY=$<TARGET_FILE:cafarm>")
endif()
# The build id script (cmake/build_id.cmake) on a throw-away git repository.
add_test(NAME tools.build_id COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/build_id_test.sh
                                    ${CMAKE_SOURCE_DIR}/cmake/build_id.cmake)
set_tests_properties(tools.build_id PROPERTIES LABELS unit)

# Test plug-ins (tests/plugins/test_logic_plugin.c, in C11), one normal build
# and three broken ones (another ABI version, a function table of another size, no entry); header_c99.c compile-tests cafarm/logic_plugin.h as strict C99.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plugins/test_logic_plugin.c)
  add_library(cafarm_test_plugin MODULE plugins/test_logic_plugin.c)
  add_library(cafarm_test_plugin_abi99 MODULE plugins/test_logic_plugin.c)
  target_compile_definitions(cafarm_test_plugin_abi99 PRIVATE TEST_PLUGIN_ABI=99)
  add_library(cafarm_test_plugin_size40 MODULE plugins/test_logic_plugin.c)
  target_compile_definitions(cafarm_test_plugin_size40 PRIVATE TEST_PLUGIN_STRUCT_SIZE=40)
  add_library(cafarm_test_plugin_no_entry MODULE plugins/test_logic_plugin.c)
  target_compile_definitions(cafarm_test_plugin_no_entry PRIVATE TEST_PLUGIN_NO_ENTRY)
  target_compile_options(cafarm_test_plugin_no_entry PRIVATE -Wno-unused-function)
  add_library(cafarm_plugin_header_c99 OBJECT plugins/header_c99.c)
  set_target_properties(cafarm_plugin_header_c99 PROPERTIES C_STANDARD 99)
  # The ABI structs' sizes and offsets, pinned at compile time (plugins/abi_layout.c, C11).
  add_library(cafarm_plugin_abi_layout OBJECT plugins/abi_layout.c)
  target_link_libraries(cafarm_plugin_abi_layout PRIVATE cafarm_logic_plugin)
  set_target_properties(cafarm_plugin_abi_layout PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(cafarm_plugin_abi_layout PRIVATE -pedantic-errors)
  foreach(plugin cafarm_test_plugin cafarm_test_plugin_abi99 cafarm_test_plugin_size40 cafarm_test_plugin_no_entry)
    set_target_properties(${plugin} PROPERTIES C_STANDARD 11)
  endforeach()
  foreach(plugin cafarm_test_plugin cafarm_test_plugin_abi99 cafarm_test_plugin_size40 cafarm_test_plugin_no_entry
                 cafarm_plugin_header_c99)
    target_link_libraries(${plugin} PRIVATE cafarm_logic_plugin)
    set_target_properties(${plugin} PROPERTIES C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
                                               LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-plugins)
    target_compile_options(${plugin} PRIVATE -pedantic-errors)
  endforeach()
  foreach(suite cafarm_unit_tests cafarm_e2e_tests)
    if(TARGET ${suite})
      add_dependencies(${suite} cafarm_test_plugin cafarm_test_plugin_abi99 cafarm_test_plugin_size40
                       cafarm_test_plugin_no_entry cafarm_plugin_header_c99 cafarm_plugin_abi_layout)
      target_compile_definitions(${suite} PRIVATE CAFARM_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/test-plugins")
    endif()
  endforeach()
endif()
