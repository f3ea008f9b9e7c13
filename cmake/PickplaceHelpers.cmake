# Project-wide build settings as interface targets, and the helpers every folder uses.

# Warnings for the project's own code only (third-party headers are included as SYSTEM).
add_library(pickplace_warnings INTERFACE)
target_compile_options(pickplace_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${PICKPLACE_WERROR}>:-Werror>)
add_library(pickplace::warnings ALIAS pickplace_warnings)

# Sanitizers: one switch for ASan + UBSan, applied to everything the project builds. UBSan's
# null and alignment checks instrument every memory access and cost a quarter to a third of the
# sanitizer build's compile time in the Ceres and Eigen templates. What they would catch here
# faults under ASan with a stack trace (a null access) or is harmless on x86 (a misaligned access;
# Eigen's fixed-size types get aligned storage from C++17's aligned new). The other UBSan checks
# stay on.
add_library(pickplace_sanitize INTERFACE)
if(PICKPLACE_SANITIZE)
  target_compile_options(pickplace_sanitize INTERFACE -fsanitize=address,undefined
                         -fno-sanitize=null,alignment -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(pickplace_sanitize INTERFACE -fsanitize=address,undefined)
  # Eigen turns off its "glibc malloc is already aligned" shortcut under ASan and pads its blocks
  # instead, while the prebuilt Ceres frees them as plain malloc blocks: one Eigen matrix
  # allocated in our code and freed in Ceres's is a bad free. Keep the shortcut, as Ceres has it.
  target_compile_definitions(pickplace_sanitize INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
# Coverage for libFuzzer in every library, so that the fuzz targets (tests/fuzz) learn from the
# readers' branches and not only from their own.
if(PICKPLACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PICKPLACE_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  target_compile_options(pickplace_sanitize INTERFACE -fsanitize=fuzzer-no-link)
endif()
add_library(pickplace::sanitize ALIAS pickplace_sanitize)

# pickplace_add_library(NAME <name> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# Creates pickplace_<name> with alias pickplace::<name>; public headers in <folder>/include.
function(pickplace_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target pickplace_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(pickplace::${ARG_NAME} ALIAS ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} pickplace::sanitize
                        PRIVATE ${ARG_PRIVATE_DEPS} pickplace::warnings)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# pickplace_add_test(NAME <name> SOURCES ... DEPS ... [LABELS ...])
# One GoogleTest executable per unit; tests are discovered so ctest lists each case.
function(pickplace_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} pickplace::testing GTest::gtest
                        GTest::gmock GTest::gtest_main pickplace::warnings pickplace::sanitize)
  target_compile_definitions(${ARG_NAME} PRIVATE
    PICKPLACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The test's own code at a lighter optimisation than the libraries it tests (it comes after the
  # build type's -O, so it wins): -O1 compiles the template-heavy tests 1.3-2x faster than -O3.
  # GCC 12's -Wmaybe-uninitialized misfires at -O1 on Eigen's copies of dynamic vectors in brace
  # lists (camera_fit_test), so it is off for the tests there; the libraries keep it.
  if(PICKPLACE_TEST_OPTIMIZATION)
    target_compile_options(${ARG_NAME} PRIVATE ${PICKPLACE_TEST_OPTIMIZATION}
                           -Wno-maybe-uninitialized)
  endif()
  set(labels ${ARG_LABELS})
  if(NOT labels)
    set(labels unit)
  endif()
  gtest_discover_tests(${ARG_NAME}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES LABELS "${labels}"
    DISCOVERY_TIMEOUT 60)
endfunction()

# pickplace_add_benchmark(NAME <name> SOURCES ... DEPS ...)
# Shared workloads and twin data come from pickplace::testing, as in the tests.
function(pickplace_add_benchmark)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} pickplace::testing pickplace::warnings
                        pickplace::sanitize)
  target_compile_definitions(${ARG_NAME} PRIVATE
    PICKPLACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# pickplace_embed_files(<target> <namespace-free symbol prefix> FILES ...)
# Compiles text files into the binary so commands work from any directory with no install step;
# the generated source defines pickplace::internal::k<Prefix>Files, an array of {name, text}.
function(pickplace_embed_files target)
  cmake_parse_arguments(ARG "" "" "FILES" ${ARGN})
  set(out "${CMAKE_CURRENT_BINARY_DIR}/${target}_embedded.cc")
  set(script "${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake")
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out} "-DFILES=${ARG_FILES}" -P ${script}
    DEPENDS ${ARG_FILES} ${script}
    COMMENT "Embedding ${target} files"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()
