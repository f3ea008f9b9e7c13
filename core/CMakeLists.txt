# pickplace::core: the error type, YAML reading with precise messages, atomic file output, image
# files read one way everywhere, built-in config files, seeds, timing and logging. Everything else
# depends on it.
pickplace_add_library(NAME core
  SOURCES
    src/atomic_file.cc
    src/embedded_files.cc
    src/image_file.cc
    src/logging.cc
    src/random.cc
    src/yaml.cc
  DEPS Eigen3::Eigen yaml-cpp fmt::fmt spdlog::spdlog opencv_core
  PRIVATE_DEPS opencv_imgcodecs)
target_include_directories(pickplace_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# Every config/*.yaml is compiled in (see embedded_files.h).
file(GLOB PICKPLACE_CONFIG_FILES CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/config/*.yaml")
pickplace_embed_files(pickplace_core FILES ${PICKPLACE_CONFIG_FILES})

configure_file(include/pickplace/core/version.h.in
               "${CMAKE_CURRENT_BINARY_DIR}/generated/pickplace/core/version.h" @ONLY)
target_include_directories(pickplace_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)
