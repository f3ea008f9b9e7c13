# libFuzzer targets for the readers of files a user hands in (YAML readers, image loader), built
# with clang only (-fsanitize=fuzzer). The short runs below are ctest tests (label fuzz, a few
# seconds each, from the seed corpus in corpus/<target>); a long run, e.g. ten minutes:
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
#         -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPICKPLACE_FUZZ=ON
#   cmake --build build-fuzz --target fuzzers
#   mkdir -p /tmp/found && build-fuzz/tests/fuzz/camera_fuzzer /tmp/found tests/fuzz/corpus/camera \
#         -max_total_time=600
# New inputs go to the first folder (never the repository's corpus); a finding is written as
# crash-<hash> in the working folder.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  return()
endif()

# Seconds of fuzzing per target in ctest, and the memory bound of one run [MB].
set(PICKPLACE_FUZZ_SECONDS 5 CACHE STRING "Seconds each fuzz target runs under ctest")
set(fuzz_rss_limit_mb 2048)

add_custom_target(fuzzers)

function(pickplace_add_fuzzer name source corpus)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} pickplace::warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(fuzzers ${name})
  set(found ${CMAKE_CURRENT_BINARY_DIR}/found/${name})
  add_test(NAME Fuzz.${name}
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
                   $<TARGET_FILE:${name}> -max_total_time=${PICKPLACE_FUZZ_SECONDS}
                   -rss_limit_mb=${fuzz_rss_limit_mb} -timeout=10 -print_final_stats=0
                   ${found} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(Fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 120)
  file(MAKE_DIRECTORY ${found})
endfunction()

foreach(reader robot cell camera colors dataset)
  pickplace_add_fuzzer(${reader}_fuzzer yaml_reader_fuzzer.cc ${reader}
                       pickplace::motion pickplace::cell pickplace::camera pickplace::vision
                       pickplace::datasets pickplace::core)
  target_compile_definitions(${reader}_fuzzer PRIVATE PICKPLACE_FUZZ_READER=${reader})
endforeach()
pickplace_add_fuzzer(image_fuzzer image_fuzzer.cc image pickplace::core)

# The driver's packet decoder has its own target (tests/driver, protocol_fuzzer).
