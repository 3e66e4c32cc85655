# libFuzzer targets for every parser of outside input. Built only with
# clang (the asan preset): the libraries are instrumented with
# -fsanitize=fuzzer-no-link there, the targets link libFuzzer's main.
set(corvid_fuzz_targets fuzz_config fuzz_model fuzz_log fuzz_request fuzz_world fuzz_taught)
foreach(target IN LISTS corvid_fuzz_targets)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${target} PRIVATE corvid_warnings)
endforeach()
target_link_libraries(fuzz_config PRIVATE corvid_daemon)
target_link_libraries(fuzz_model PRIVATE corvid_core)
target_link_libraries(fuzz_log PRIVATE corvid_core)
target_link_libraries(fuzz_request PRIVATE corvid_daemon)
target_link_libraries(fuzz_world PRIVATE corvid_sim)
target_link_libraries(fuzz_taught PRIVATE corvid_core)
add_custom_target(fuzz_all DEPENDS ${corvid_fuzz_targets})
