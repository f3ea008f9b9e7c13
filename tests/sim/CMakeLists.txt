# Tests for pickplace::sim (pickplace_add_test calls).
pickplace_add_test(NAME ray_geometry_test SOURCES ray_geometry_test.cc DEPS pickplace::sim)
pickplace_add_test(NAME sim_real_data_test SOURCES real_data_test.cc
                   DEPS pickplace::sim nlohmann_json::nlohmann_json)
pickplace_add_test(NAME renderer_test SOURCES renderer_test.cc DEPS pickplace::sim)
pickplace_add_test(NAME ground_truth_test SOURCES ground_truth_test.cc DEPS pickplace::sim)
pickplace_add_test(NAME synthetic_dataset_test SOURCES synthetic_dataset_test.cc DEPS pickplace::sim)
# The simulated arm, where balls land, and the driver against the arm in-process.
pickplace_add_test(NAME arm_execution_test SOURCES arm_execution_test.cc allocation_counter.cc
                   DEPS pickplace::sim)
pickplace_add_test(NAME simulated_arm_test SOURCES simulated_arm_test.cc DEPS pickplace::sim)
pickplace_add_test(NAME ball_drop_test SOURCES ball_drop_test.cc DEPS pickplace::sim)
# The tracking scenario's moving ball and the driver's streaming session against the arm.
pickplace_add_test(NAME moving_ball_test SOURCES moving_ball_test.cc DEPS pickplace::sim fmt::fmt)
pickplace_add_test(NAME stream_session_test SOURCES stream_session_test.cc DEPS pickplace::sim)
