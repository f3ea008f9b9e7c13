# Google Benchmark kernels (<unit>_benchmark) and end-to-end benchmark commands; see README.md.
foreach(dir motion calib vision driver sim tasks)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

# Every Google Benchmark binary keeps stdout to the JSON with --benchmark_format=json: one quick
# benchmark of each (and the program's own report where it has one) through check_json_format.sh.
if(PICKPLACE_BUILD_TESTS)
  set(json_checks
    "camera_models_benchmark|BM_Project<camera::Kannala"
    "corner_benchmark|BM_RefineCorner/0"
    "calibration_benchmark|BM_Calibrate/25"
    "registration_benchmark|BM_Locate/silhouette:0"
    "arm_link_benchmark|BM_CodecPositionsReply"
    "kinematics_benchmark|BM_IkComparison"
    "planning_benchmark|BM_IsValid|--queries=2|--reference_queries=2"
    "renderer_benchmark|BM_GroundTruthLabScene"
    "ball_detector_benchmark|BM_ClassifyPixels")
  foreach(check IN LISTS json_checks)
    string(REPLACE "|" ";" fields "${check}")
    list(POP_FRONT fields name filter)
    if(TARGET ${name})
      add_test(NAME BenchmarkJson.${name}
               COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_json_format.sh
                       $<TARGET_FILE:${name}> ${filter} ${fields})
      set_tests_properties(BenchmarkJson.${name} PROPERTIES LABELS benchmark_format TIMEOUT 120)
    endif()
  endforeach()
endif()
