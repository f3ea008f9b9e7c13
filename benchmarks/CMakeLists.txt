# Google Benchmark kernels (<unit>_benchmark) and end-to-end benchmark commands; see README.md.
foreach(dir motion calib vision driver sim tasks)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
