# cafarm_sim: the simulation stack of the thesis's Figure 3.1.
# One folder per model; every .cpp below common/<model>/ belongs to the library.
# It must never link DDS or SQLite (those live in idl/ and schema/).
# The plug-in ABI (cafarm/logic_plugin.h, docs/plugins.md): a header-only C
# target, all a plug-in built out of tree links (cafarm::logic_plugin).
add_library(cafarm_logic_plugin INTERFACE)
target_include_directories(cafarm_logic_plugin INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/logic/plugin/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(cafarm_logic_plugin PROPERTIES EXPORT_NAME logic_plugin)
add_library(cafarm::logic_plugin ALIAS cafarm_logic_plugin)
# An export set of its own: find_package(cafarm COMPONENTS logic_plugin) loads
# only it, without the simulation library's dependencies (cmake/cafarmConfig.cmake.in).
install(TARGETS cafarm_logic_plugin EXPORT cafarmLogicPluginTargets)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/logic/plugin/include/cafarm/logic_plugin.h
              ${CMAKE_CURRENT_SOURCE_DIR}/logic/plugin/include/cafarm/logic_plugin_parameters.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cafarm)

file(GLOB_RECURSE CAFARM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cafarm_sim STATIC ${CAFARM_SIM_SOURCES})
target_include_directories(cafarm_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/cafarm>)
set_target_properties(cafarm_sim PROPERTIES EXPORT_NAME sim)
add_library(cafarm::sim ALIAS cafarm_sim)
target_link_libraries(cafarm_sim PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PkgConfig::TOMLPP OpenSSL::Crypto
                                        cafarm_logic_plugin)
# dlopen of plug-in logics (logic/plugin/plugin_logic.cpp only).
target_link_libraries(cafarm_sim PRIVATE ${CMAKE_DL_LIBS})
# Run-time files (core/data_dir.hpp): the source tree's, for binaries in this build tree only.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/core/data_dir.cpp PROPERTIES COMPILE_DEFINITIONS
  "CAFARM_SOURCE_DATA_DIR=\"${CMAKE_SOURCE_DIR}/data\";CAFARM_SOURCE_DDS_DIR=\"${CMAKE_SOURCE_DIR}/deploy/dds\";CAFARM_SOURCE_TOOLS_DIR=\"${CMAKE_SOURCE_DIR}/tools\";CAFARM_BUILD_BIN_DIR=\"${CMAKE_RUNTIME_OUTPUT_DIRECTORY}\";CAFARM_CONFIGURED_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/cafarm\"")
# The build's identity (core/build_info.hpp), for this file alone: the
# version; the compiler and the flags that decide the arithmetic (their text,
# and the first 8 hex digits of its SHA-256 in the build id); and the commit,
# written at build time by cmake/build_id.cmake into a generated header, so an
# incremental build after a new commit or an edit says so.
string(TOUPPER "${CMAKE_BUILD_TYPE}" CAFARM_BUILD_TYPE_UPPER)
get_directory_property(CAFARM_DIRECTORY_OPTIONS COMPILE_OPTIONS)
list(FILTER CAFARM_DIRECTORY_OPTIONS EXCLUDE REGEX "^-W")  # warnings change no code
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${CAFARM_BUILD_TYPE_UPPER}} ${CAFARM_DIRECTORY_OPTIONS}" CAFARM_CODE_FLAGS)
string(REPLACE ";" " " CAFARM_CODE_FLAGS "${CAFARM_CODE_FLAGS}")
string(REPLACE "\"" "'" CAFARM_CODE_FLAGS "${CAFARM_CODE_FLAGS}")
set(CAFARM_CODE_FLAGS "${CAFARM_CODE_FLAGS}, Eigen ${Eigen3_VERSION}")  # header-only: compiled in
string(SHA256 CAFARM_FLAGS_HASH "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CAFARM_CODE_FLAGS}")
string(SUBSTRING "${CAFARM_FLAGS_HASH}" 0 8 CAFARM_FLAGS_HASH)
set(CAFARM_BUILD_ID_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/cafarm_build_id.h)
add_custom_target(cafarm_build_id
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${CAFARM_BUILD_ID_HEADER}
          -P ${CMAKE_SOURCE_DIR}/cmake/build_id.cmake
  BYPRODUCTS ${CAFARM_BUILD_ID_HEADER})
add_dependencies(cafarm_sim cafarm_build_id)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/core/build_info.cpp PROPERTIES
  INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMPILE_DEFINITIONS "CAFARM_VERSION=\"${PROJECT_VERSION}\";CAFARM_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\";CAFARM_CODE_FLAGS=\"${CAFARM_CODE_FLAGS}\";CAFARM_FLAGS_HASH=\"${CAFARM_FLAGS_HASH}\"")
# Planner solvers (common/planner/): Ipopt through pkg-config (its cflags carry
# -DHAVE_CSTDDEF) and NLopt's CMake package.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt REQUIRED)
target_link_libraries(cafarm_sim PRIVATE PkgConfig::IPOPT NLopt::nlopt)

# Installed for code built against cafarm out of tree (find_package(cafarm),
# target cafarm::sim; cmake/cafarmConfig.cmake.in): the library and its headers.
install(TARGETS cafarm_sim EXPORT cafarmTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cafarm
        FILES_MATCHING PATTERN "*.hpp")
