# End-to-end tests of the farm: real `cafarm` processes (coordinator, workers)
# over loopback DDS (or between network namespaces the test creates) and a real
# SQLite file. Labelled e2e. Each test runs in a private network namespace when
# run as root, so no packet can leave the machine.
find_package(SQLite3 REQUIRED)
add_executable(cafarm_e2e_tests farm_e2e_test.cpp store_test.cpp simulate_cli_test.cpp trace_cli_test.cpp
                                 lease_test.cpp identity_test.cpp plugin_e2e_test.cpp)
target_sources(cafarm_e2e_tests PRIVATE cli_test.cpp)
target_link_libraries(cafarm_e2e_tests PRIVATE cafarm_farm cafarm_sim SQLite::SQLite3 GTest::gtest GTest::gtest_main)
target_include_directories(cafarm_e2e_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)  # tests/pinned_digests.hpp
# The rogue participant (rogue_participant.hpp) is built from the IDL's generated C
# types; their code is compiled once, in cafarm_bus.
target_include_directories(cafarm_e2e_tests PRIVATE $<TARGET_PROPERTY:cafarm_idl,INTERFACE_INCLUDE_DIRECTORIES>)
# The rogue as a process of its own: a second DDS Security identity beside the test's.
add_executable(cafarm_rogue rogue_main.cpp)
target_link_libraries(cafarm_rogue PRIVATE cafarm_bus nlohmann_json::nlohmann_json)
target_include_directories(cafarm_rogue PRIVATE $<TARGET_PROPERTY:cafarm_idl,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(cafarm_e2e_tests PRIVATE
  CAFARM_BIN="$<TARGET_FILE:cafarm>"
  CAFARM_ROGUE_BIN="$<TARGET_FILE:cafarm_rogue>"
  CAFARM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  CAFARM_TEST_VERSION="${PROJECT_VERSION}"
  CAFARM_LOOPBACK_XML="${CMAKE_SOURCE_DIR}/deploy/dds/loopback.xml"
  CAFARM_MAKE_CERTS="${CMAKE_SOURCE_DIR}/deploy/security/make-certs.sh")
add_dependencies(cafarm_e2e_tests cafarm cafarm_rogue)
gtest_discover_tests(cafarm_e2e_tests PROPERTIES LABELS e2e TIMEOUT 180 DISCOVERY_TIMEOUT 60)

# cmake --install, the prefix moved, the installed binary's farm digest and an
# out-of-tree program built with find_package(cafarm) (install_test.sh).
add_test(NAME Install.RelocatedPrefixRunsTheFarmAndBuildsOutOfTree
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(Install.RelocatedPrefixRunsTheFarmAndBuildsOutOfTree PROPERTIES LABELS e2e TIMEOUT 300)

# deploy/launch-hosts.sh (secured by default, across network namespaces; its ssh
# options) and deploy/slurm/cafarm.sbatch (its own campaign CA; its cleanup on
# every exit path) with local stand-ins for ssh and Slurm.
add_test(NAME Deploy.LaunchersAreSecuredByDefaultPassSshOptionsAndCleanUpOnEveryExit
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy_scripts_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
# Not root (no network namespaces): its part 2 cannot run, and it exits 77, which ctest reports as skipped.
set_tests_properties(Deploy.LaunchersAreSecuredByDefaultPassSshOptionsAndCleanUpOnEveryExit PROPERTIES LABELS e2e TIMEOUT 300
                     SKIP_RETURN_CODE 77)

# GCC 12's -Wrestrict false positive on inlined std::string concatenation (GCC bug 105329) in these
# files: where it fires moves with what the compiler inlines (a test added elsewhere in the file moved it).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(plugin_e2e_test.cpp farm_e2e_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-restrict)
endif()

# examples/plugins/vertical-only built out of tree against an installed cafarm
# and run through the farm twice (plugin_example_test.sh).
add_test(NAME Install.ExamplePluginBuildsOutOfTreeAndRunsDeterministically
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plugin_example_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(Install.ExamplePluginBuildsOutOfTreeAndRunsDeterministically PROPERTIES LABELS e2e TIMEOUT 300)
