# Tests for pickplace::motion (pickplace_add_test calls).
pickplace_add_test(NAME robot_model_test SOURCES robot_model_test.cc DEPS pickplace::motion)
# Ceres only for its Jet type: FK is templated on the scalar and must differentiate through it.
pickplace_add_test(NAME forward_kinematics_test SOURCES forward_kinematics_test.cc
  DEPS pickplace::motion Ceres::ceres)
pickplace_add_test(NAME inverse_kinematics_test SOURCES inverse_kinematics_test.cc
  DEPS pickplace::motion)
pickplace_add_test(NAME jacobian_test SOURCES jacobian_test.cc DEPS pickplace::motion)
# Collision model, planning, trajectories and the pick and place primitives.
pickplace_add_test(NAME shapes_test SOURCES shapes_test.cc DEPS pickplace::motion)
pickplace_add_test(NAME arm_collision_model_test SOURCES arm_collision_model_test.cc
                   DEPS pickplace::motion)
# FCL as the oracle of the library's own distances (pickplace/testing/fcl_oracle.h).
pickplace_add_test(NAME collision_checker_test SOURCES collision_checker_test.cc
                   DEPS pickplace::motion fcl)
pickplace_add_test(NAME trajectory_test SOURCES trajectory_test.cc DEPS pickplace::motion)
pickplace_add_test(NAME cartesian_line_test SOURCES cartesian_line_test.cc DEPS pickplace::motion)
# The planning tests use the built-in lab cell.
pickplace_add_test(NAME planning_test SOURCES planning_test.cc DEPS pickplace::motion)
pickplace_add_test(NAME roadmap_test SOURCES roadmap_test.cc DEPS pickplace::motion)
pickplace_add_test(NAME pick_place_test SOURCES pick_place_test.cc DEPS pickplace::motion)
# The work cell as the planner's collision world.
pickplace_add_test(NAME collision_world_test SOURCES collision_world_test.cc DEPS pickplace::motion)
