# libFuzzer targets for what a campaign takes from outside (issues 13 and 26):
# a sweep file, a job spec off the bus (what a worker parses), a result off
# the bus (typed fields and its time, what the coordinator checks and makes
# canonical), a worker status off the bus (what the coordinator checks) and a
# job batch off the bus (what a worker ignores, refuses or runs). Built with
# clang by deploy/fuzz.sh, which instruments cafarm_sim too
# (-fsanitize=fuzzer-no-link,address,undefined). The farm's libraries need
# DDS and SQLite and are not built there: the targets compile the bus's
# sample checks (idl/samples.cpp) and the worker's batch intake
# (worker/batch.cpp), which need neither.
foreach(target sweep job_spec result status job_batch)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE cafarm_sim)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
foreach(target result status job_batch)
  target_sources(fuzz_${target} PRIVATE ${CMAKE_SOURCE_DIR}/idl/samples.cpp)
  target_include_directories(fuzz_${target} PRIVATE ${CMAKE_SOURCE_DIR}/idl)
endforeach()
target_sources(fuzz_job_batch PRIVATE ${CMAKE_SOURCE_DIR}/worker/batch.cpp)
target_include_directories(fuzz_job_batch PRIVATE ${CMAKE_SOURCE_DIR}/worker)
