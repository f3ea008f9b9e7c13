# pickplace::testing: what the tests and the benchmarks share (seeds, the real datasets' folder,
# twin data, robot models and collision worlds, the FCL oracle, detection scoring). Header-only,
# never installed, and no product library or program links it.
add_library(pickplace_testing INTERFACE)
add_library(pickplace::testing ALIAS pickplace_testing)
target_include_directories(pickplace_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pickplace_testing INTERFACE pickplace::calib pickplace::vision
                      pickplace::datasets pickplace::motion pickplace::sim fcl fmt::fmt)
