# libFuzzer targets (clang only): configured by a build tree of their own with -DORBITLAB_FUZZ=ON
# (deploy/bootstrap.sh --tests makes build-fuzz/), run for a bounded time by CTest from the main
# tree (tests/fuzz/run_fuzzer.sh). Our server code is built with ASan/UBSan and coverage; the
# engine below it is not instrumented, which keeps this build a few minutes.
set(ORBITLAB_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
foreach(lib orbitlab_jobs orbitlab_auth orbitlab_rest orbitlab_api)
  target_compile_options(${lib} PRIVATE ${ORBITLAB_FUZZ_FLAGS})
endforeach()
foreach(fuzzer json_spec rest_request)
  add_executable(${fuzzer}_fuzzer ${fuzzer}_fuzzer.cpp)
  target_compile_options(${fuzzer}_fuzzer PRIVATE ${ORBITLAB_FUZZ_FLAGS})
  target_link_options(${fuzzer}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${fuzzer}_fuzzer PRIVATE orbitlab_api)
endforeach()
