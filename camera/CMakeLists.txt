# pickplace::camera: the camera models (one header each, templated for Ceres Jets and doubles),
# Camera (a model chosen at run time), camera files, and the radial correction on top of a model.
pickplace_add_library(NAME camera
  SOURCES
    src/camera.cc
    src/camera_io.cc
    src/camera_model_type.cc
    src/radial_correction.cc
  DEPS pickplace::core Eigen3::Eigen opencv_core
  PRIVATE_DEPS fmt::fmt)
target_include_directories(pickplace_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
