# Tests for pickplace::camera: every model through one typed test body, the run-time Camera and
# the camera files.
pickplace_add_test(NAME camera_models_test SOURCES camera_models_test.cc
                   DEPS pickplace::camera Ceres::ceres ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
pickplace_add_test(NAME camera_test SOURCES camera_test.cc DEPS pickplace::camera)
pickplace_add_test(NAME camera_io_test SOURCES camera_io_test.cc
                   DEPS pickplace::camera ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
