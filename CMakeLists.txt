cmake_minimum_required(VERSION 3.25)
# C is enabled because Cyclone's idlc generates C sources (see ../shared/spec/dds-notes.md).
project(cafarm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(CAFARM_WERROR "Treat compiler warnings as errors (CI sets this)" OFF)
option(CAFARM_BUILD_FARM "Build the DDS/SQLite farm (coordinator, worker)" ON)
option(CAFARM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CAFARM_BUILD_BENCH "Build the benchmarks" ON)
option(CAFARM_BUILD_FUZZ "Build the libFuzzer targets (clang only; deploy/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra)
if(CAFARM_WERROR)
  add_compile_options(-Werror)
endif()
# Byte-identical results across machines of one kind: no fused multiply-add
# contraction that would differ between code paths.
add_compile_options(-ffp-contract=off)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
include(GNUInstallDirs)


find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(OpenSSL REQUIRED)   # SHA-256 for the results digest

add_subdirectory(common)      # the simulation library: no DDS, no SQLite
if(CAFARM_BUILD_FARM)
  add_subdirectory(idl)       # DDS types and the thin bus adapter
  add_subdirectory(schema)    # SQLite schema and the campaign store
  add_subdirectory(worker)
  add_subdirectory(coordinator)
endif()
add_subdirectory(cli)         # the `cafarm` command line
if(CAFARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAFARM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CAFARM_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# `cmake --install build --prefix P`: P/bin/cafarm, its data in P/share/cafarm
# (found relative to the binary, core/data_dir.hpp), the DDS configurations in
# P/share/cafarm/dds, the docs in P/share/doc/cafarm, and cafarm::sim with its
# headers and a CMake package (find_package(cafarm), examples/out-of-tree/),
# which also has cafarm::logic_plugin, the plug-in ABI headers
# P/include/cafarm/logic_plugin*.h (examples/plugins/vertical-only/), alone
# with find_package(cafarm COMPONENTS logic_plugin).
install(DIRECTORY ${CMAKE_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/cafarm)
install(FILES ${CMAKE_SOURCE_DIR}/deploy/dds/loopback.xml ${CMAKE_SOURCE_DIR}/deploy/dds/lan.xml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/cafarm/dds)
install(PROGRAMS ${CMAKE_SOURCE_DIR}/tools/report/report.py DESTINATION ${CMAKE_INSTALL_DATADIR}/cafarm/tools/report)
install(PROGRAMS ${CMAKE_SOURCE_DIR}/tools/trace/plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/cafarm/tools/trace)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${CMAKE_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
include(CMakePackageConfigHelpers)
install(EXPORT cafarmLogicPluginTargets NAMESPACE cafarm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cafarm)
install(EXPORT cafarmTargets NAMESPACE cafarm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cafarm)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/cafarmConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/cafarmConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cafarm)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cafarmConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cafarmConfig.cmake ${CMAKE_BINARY_DIR}/cafarmConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cafarm)
