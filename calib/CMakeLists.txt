# pickplace::calib: the solvers: corner detection, the intrinsic calibration, fitting one camera
# model to another, camera-to-base registration, localization and the joint refinement.
pickplace_add_library(NAME calib
  SOURCES
    # the least-squares loop every solver below shares
    src/internal/robust_solve.cc
    # fitting one camera model to another
    src/camera_fit.cc
    # corner detection
    src/checkerboard_detector.cc
    src/corner_refinement.cc
    src/internal/corner_grid.cc
    src/internal/grid_growing.cc
    src/internal/grid_labelling.cc
    src/internal/homography.cc
    src/internal/saddle_candidates.cc
    src/internal/saddle_model.cc
    src/internal/symmetry_refinement.cc
    # calibration solver
    src/calibration.cc
    src/cross_validation.cc
    src/internal/calibration_init.cc
    # registration and localization
    src/localization.cc
    src/registration.cc
    src/joint_refinement.cc
    # whether a result is fit to use
    src/quality_gate.cc
  DEPS pickplace::cell pickplace::camera pickplace::core Ceres::ceres ${OpenCV_LIBS}
  PRIVATE_DEPS fmt::fmt)
target_include_directories(pickplace_calib SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
