# pickplace::motion: the robot description, forward / inverse kinematics, Jacobian and inverse
# velocity kinematics; the collision model, planners (OMPL, NLopt), trajectories and the pick and
# place primitives.
pickplace_add_library(NAME motion
  SOURCES
    src/inverse_kinematics.cc
    src/jacobian.cc
    src/robot_model.cc
    # collision model
    src/shape_distance.cc
    src/arm_collision_model.cc
    src/collision_world.cc
    src/collision_checker.cc
    # planning
    src/planner.cc
    src/ompl_planner.cc
    src/roadmap.cc
    src/nlopt_planner.cc
    src/smooth_planner.cc
    # trajectories and primitives
    src/trajectory.cc
    src/trajectory_generation.cc
    src/cartesian_line.cc
    src/motion_plan.cc
    src/pick_place.cc
  DEPS pickplace::cell pickplace::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt pickplace::ompl NLopt::nlopt)
# src/internal/*.h are private helpers, included as "internal/...".
target_include_directories(pickplace_motion PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
