# Tests for pickplace::driver (pickplace_add_test calls). The driver against the simulated arm is
# tested in tests/sim/ (the arm lives in the twin), end to end over UDP in tests/apps/.
pickplace_add_test(NAME protocol_test SOURCES protocol_test.cc DEPS pickplace::driver)
pickplace_add_test(NAME transport_test SOURCES transport_test.cc DEPS pickplace::driver)
pickplace_add_test(NAME udp_transport_test SOURCES udp_transport_test.cc DEPS pickplace::driver)
pickplace_add_test(NAME hid_transport_test SOURCES hid_transport_test.cc DEPS pickplace::driver)
pickplace_add_test(NAME arm_driver_test SOURCES arm_driver_test.cc DEPS pickplace::driver)

# libFuzzer over the decoders, with clang only (-fsanitize=fuzzer); not run by ctest:
#   build/tests/driver/protocol_fuzzer -max_total_time=60
# The codec is compiled into the target itself, so that libFuzzer's coverage instruments it.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(protocol_fuzzer protocol_fuzzer.cc ${PROJECT_SOURCE_DIR}/driver/src/protocol.cc)
  target_include_directories(protocol_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/driver/include)
  target_link_libraries(protocol_fuzzer PRIVATE pickplace::warnings)
  target_compile_options(protocol_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(protocol_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
endif()
