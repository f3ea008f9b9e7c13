pickplace_add_test(NAME core_test
  SOURCES yaml_test.cc atomic_file_test.cc embedded_files_test.cc random_test.cc statistics_test.cc
    image_file_test.cc
  DEPS pickplace::core opencv_imgcodecs)
