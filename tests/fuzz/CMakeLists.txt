# libFuzzer targets for the text a campaign takes from outside (issue 13): a
# sweep file, a job spec off the bus (what a worker parses) and a result off the
# bus (typed fields, what the coordinator checks and makes canonical). Built with clang by deploy/fuzz.sh, which
# instruments cafarm_sim too (-fsanitize=fuzzer-no-link,address,undefined).
foreach(target sweep job_spec result)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE cafarm_sim)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
