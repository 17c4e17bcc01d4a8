# cafarm_bus: the DDS types (farm.idl, compiled by Cyclone's idlc) and a thin
# C++ adapter over Cyclone's C API. The generated C is linked PRIVATE so it is
# compiled once and no caller sees C types.
find_package(CycloneDDS 0.10 REQUIRED)
idlc_generate(TARGET cafarm_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/farm.idl WARNINGS no-implicit-extensibility)
add_library(cafarm_bus STATIC ${CMAKE_CURRENT_SOURCE_DIR}/bus.cpp ${CMAKE_CURRENT_SOURCE_DIR}/samples.cpp)
target_include_directories(cafarm_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Results travel as cafarm::JobResult fields (sim/job.hpp).
target_link_libraries(cafarm_bus PRIVATE cafarm_idl PUBLIC CycloneDDS::ddsc cafarm_sim)
