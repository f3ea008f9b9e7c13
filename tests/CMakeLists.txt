# Shared test helpers (real-data location, seeds).
add_library(pickplace_test_support INTERFACE)
target_include_directories(pickplace_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(pickplace_test_support INTERFACE pickplace::core GTest::gtest)
add_library(pickplace::test_support ALIAS pickplace_test_support)

# One folder per library; each adds its tests with pickplace_add_test().
foreach(dir core camera cell motion driver calib datasets vision sim tasks report apps fuzz)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
