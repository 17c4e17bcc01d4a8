# The `cafarm` command line: main only parses, builds a config and calls a library.
# farm_commands.cpp (run, coordinator, worker, resume, status, query, digest,
# report) is built only with the farm (CAFARM_BUILD_FARM).
file(GLOB CAFARM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER CAFARM_CLI_SOURCES EXCLUDE REGEX "farm_commands\\.cpp$")
add_executable(cafarm ${CAFARM_CLI_SOURCES})
target_link_libraries(cafarm PRIVATE cafarm_sim CLI11::CLI11)
if(TARGET cafarm_farm)
  target_sources(cafarm PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/farm_commands.cpp)
  target_link_libraries(cafarm PRIVATE cafarm_farm)
  target_compile_definitions(cafarm PRIVATE CAFARM_WITH_FARM=1)
endif()
install(TARGETS cafarm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
