# Every test links pickplace::testing (testing/): seeds, the real datasets' folder, twin data.
# One folder per library; each adds its tests with pickplace_add_test().
foreach(dir core camera cell motion driver calib datasets vision sim tasks report apps fuzz)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
