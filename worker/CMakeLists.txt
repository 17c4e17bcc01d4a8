# cafarm_worker: the stateless worker process logic (jobs in, results out).
# default_runner.cpp alone references cafarm::run_job, so tests and benchmarks
# can inject their own runner without linking the models. batch.cpp (a batch's
# intake: what the worker runs of it) needs no DDS: the fuzz targets compile it.
add_library(cafarm_worker STATIC ${CMAKE_CURRENT_SOURCE_DIR}/worker.cpp ${CMAKE_CURRENT_SOURCE_DIR}/batch.cpp
                                 ${CMAKE_CURRENT_SOURCE_DIR}/default_runner.cpp)
target_include_directories(cafarm_worker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cafarm_worker PUBLIC cafarm_bus cafarm_sim)
