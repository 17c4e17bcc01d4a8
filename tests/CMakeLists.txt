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
