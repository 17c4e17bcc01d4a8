# cafarm_coordinator: campaign expansion, job assignment over DDS, results into
# the store. cafarm_farm: the umbrella the CLI and the farm_ benchmarks link.
add_library(cafarm_coordinator STATIC ${CMAKE_CURRENT_SOURCE_DIR}/coordinator.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/leases.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/store_writer.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/encounter_sampler.cpp)
target_include_directories(cafarm_coordinator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cafarm_coordinator PUBLIC cafarm_bus cafarm_store cafarm_sim)

add_library(cafarm_farm INTERFACE)
target_link_libraries(cafarm_farm INTERFACE cafarm_coordinator cafarm_worker cafarm_store cafarm_bus)
