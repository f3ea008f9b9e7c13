# the least-squares loop the solvers share (an internal header)
pickplace_add_test(NAME robust_solve_test SOURCES robust_solve_test.cc DEPS pickplace::calib)
target_include_directories(robust_solve_test PRIVATE ${PROJECT_SOURCE_DIR}/calib/src)
# fitting one camera model to another
pickplace_add_test(NAME camera_fit_test SOURCES camera_fit_test.cc DEPS pickplace::calib)
# corner detection and the calibration solver (two tests reach internal headers for Jacobian
# checks)
pickplace_add_test(NAME corner_refinement_test SOURCES corner_refinement_test.cc
                   DEPS pickplace::calib)
pickplace_add_test(NAME corner_detection_test SOURCES corner_detection_test.cc
                   DEPS pickplace::sim pickplace::calib nlohmann_json::nlohmann_json)
pickplace_add_test(NAME calibration_test SOURCES calibration_test.cc
                   DEPS pickplace::sim pickplace::calib nlohmann_json::nlohmann_json)
target_include_directories(corner_refinement_test PRIVATE ${PROJECT_SOURCE_DIR}/calib/src)
target_include_directories(calibration_test PRIVATE ${PROJECT_SOURCE_DIR}/calib/src)
# registration, localization and the joint refinement on twin truth
pickplace_add_test(NAME registration_test SOURCES registration_test.cc DEPS pickplace::sim pickplace::calib)
pickplace_add_test(NAME localization_test SOURCES localization_test.cc
                   DEPS pickplace::sim pickplace::calib pickplace::vision)
pickplace_add_test(NAME joint_refinement_test SOURCES joint_refinement_test.cc DEPS pickplace::sim pickplace::calib)
