# Robot description of the WPI RBE3001 arm: base yaw (J1) and two pitch joints (J2 shoulder,
# J3 elbow). Read by pickplace::motion::RobotModel; nothing about the arm is hard-coded elsewhere.
# Units: millimetres and degrees in this file (radians inside the code).
name: rbe3001

# Standard Denavit-Hartenberg rows from the base frame T0 to the tool frame T4 (the seed paper's
# Table I): T(i-1)->T(i) = Rz(theta) * Tz(d) * Tx(a) * Rx(alpha). The first row is fixed; each
# further row is driven by the named joint, theta = q + theta_offset. The closed-form kinematics
# need a yaw joint followed by two parallel pitch joints: dh[1].alpha = +-90, dh[2].alpha = 0.
dh:
  - {theta_offset_deg: 0, d_mm: 55, a_mm: 0, alpha_deg: 0}                 # T0->T1 base plate
  - {joint: J1, theta_offset_deg: 0, d_mm: 40, a_mm: 0, alpha_deg: -90}    # T1->T2 base yaw
  - {joint: J2, theta_offset_deg: -90, d_mm: 0, a_mm: 100, alpha_deg: 0}   # T2->T3 upper arm
  - {joint: J3, theta_offset_deg: 90, d_mm: 0, a_mm: 100, alpha_deg: 0}    # T3->T4 forearm

# Joints in the order of q = (q1, q2, q3) and of the arm's packets. Limits from the course's
# protocol notes. The velocity and acceleration limits are nominal planning values (not measured
# on an arm): the firmware interpolates each setpoint itself and publishes no hard limits.
joints:
  - {name: J1, limits_deg: [-90, 90], max_velocity_deg_s: 90, max_acceleration_deg_s2: 360}
  - {name: J2, limits_deg: [-45, 100], max_velocity_deg_s: 90, max_acceleration_deg_s2: 360}
  - {name: J3, limits_deg: [-90, 63], max_velocity_deg_s: 90, max_acceleration_deg_s2: 360}

# Gripper command: one byte in packet 1962 (see the protocol notes); 180 opens, 0 closes.
gripper:
  command_range: [0, 180]
  open_command: 180
  closed_command: 0

# The arm's bodies (motion/arm_collision_model.h poses them), in the DH frames: T4's x runs along
# the forearm to the tool point (where a held ball's centre is), its z is the joint axis. They are
# the one description of the arm's shape: the planner checks them and the twin draws them. Radii
# and the housing's length and width follow the lab arm's look in the real images. The housing's
# side thickness (T4's y, in the arm's plane) is not visible in the overhead images; 40 mm is what
# lets the tilted forearm reach a ball at the board's far corners (160 mm out, 37 deg from
# vertical) with the clearance below. The gripper's fingers close inside the housing's footprint
# around the held ball, which planning adds as a sphere at the tool point while it is carried.
collision:
  clearance_mm: 3        # every moving body keeps this from the cell, balls and obstacles
  self_clearance_mm: 2   # between arm bodies that are not adjacent (gripper vs column, ...)
  column_radius_mm: 38   # base column, capsule T0 .. T2
  upper_arm_radius_mm: 17  # capsule T2 .. T3
  forearm_radius_mm: 17    # capsule T3 .. forearm_end
  forearm_end_mm: -34      # the forearm capsule ends in the housing, 34 mm behind the tool point
  # The gripper housing behind the tool point, a box in T4.
  gripper_box: {center_mm: [-34, 0, 0], size_mm: [46, 40, 58]}
