# The lab work cell (WPI RBE3001 setup) in the robot's base frame: the twin renders it, the
# planner avoids it, registration and localization start from it. Lengths in mm, poses as 4x4
# rows (p_base = base_T_x * p_x). Read by cell::ReadWorkCell (cell/work_cell.h).
version: 2

# The printed 7 x 10 board of 25 mm squares. Board frame (cell/board.h): origin at the first
# inner corner of the FULL board, x along its 10-square side, y along its 7-square side, z into
# the board. The real sheet's margins are uneven (about 8 mm left/top, 25 mm right/bottom, where
# the logo is); 15 mm everywhere is the closest uniform margin.
board: {squares_rows: 7, squares_cols: 10, square_mm: 25, margin_mm: 15}

# base_T_board. The lab code's transform [[0,1,0,50],[1,0,0,-100],[0,0,-1,0],[0,0,0,1]] maps
# MATLAB's checkerboard frame, whose origin is the first inner corner of the 4 x 9 grid MATLAB
# detected. In the real images (../shared/datasets/rbe3001-2021-a) the arm hides the top two
# inner-corner rows: the team's camPos check back-projects the board's outer corners to MATLAB
# (-25, -75) .. (225, 100), i.e. 7 square rows of which MATLAB's y = 0 is the THIRD inner row, and
# MATLAB's (0, 0) lands at pixel (122.9, 264.0) in Image81 with three squares above it. MATLAB's
# x and y run the same way as ours (x along the long side, y down the image; square (0, 0), top
# left in the images, is black as board.h says). So p_matlab = p_board + (0, -50, 0) and
#   base_T_board = base_T_matlab * Translation(0, -50, 0)
# which puts our origin at base (0, -100, 0): board x along base y (inner columns at base
# y = -100 .. 100, symmetric about the arm), board y along base x (inner rows at base x = 0 .. 125),
# board z down. Check against the seed paper (arm of 55 + 40 mm column and two 100 mm links):
# the farthest inner corner, base (125, +-100), is 160 mm from the base axis; a ball there (centre
# 10 mm up, 85 mm below the shoulder) is sqrt(160^2 + 85^2) = 181 mm from the shoulder, within the
# 200 mm reach, so every corner of the board can be picked as in the seed's Fig. 9.
base_T_board:
  - [0, 1, 0, 0]
  - [1, 0, 0, -100]
  - [0, 0, -1, 0]
  - [0, 0, 0, 1]

# The white plate the sheet is glued to, in the board frame (measured on Image81 by back-
# projecting its edges through MATLAB's calibration and that image's pose; rounded corners, a hole
# near the right).
plate: {min_mm: [-50, -45], max_mm: [275, 185], thickness_mm: 6, corner_radius_mm: 12}

# The lab camera (MATLAB's Scaramuzza calibration, config/lab_camera.yaml) mounted as in the lab:
# base_T_camera = base_T_matlab * inverse(camera_T_matlab), with camera_T_matlab from MATLAB's
# camera_pose_lab5cam in matlab_session.json (row-vector convention: R_cv = R^T, t as given).
# The camera centre sits at base (194.5, -0.1, 262.2), 262 mm above the board beyond its far edge,
# looking back at the arm and 26.1 deg off straight down, image x along base y, image down along
# base x (the arm appears at the top of the image, as in the real photos).
camera: lab_camera.yaml
base_T_camera:
  - [0.196555214459288, 0.881477857865078, -0.429374933784515, 194.524190596867]
  - [0.980417145132205, -0.171254063530326, 0.0972330563911614, -0.102780249343866]
  - [0.0121765840726924, -0.44007821102384, -0.89787688408956, 262.174951556063]
  - [0, 0, 0, 1]

# The table top (under the 6 mm plate).
table_z_mm: -6

# Ball radius [mm]: labs use 10, 11.5 and 12.5 mm balls, so none is fixed per colour here and the
# detector measures each ball from the board's scale (a colour listed here, e.g. `red: 12.5`,
# fixes that colour's radius instead); the default is what is used when nothing is measured.
ball_radius_mm: {default: 10}

# One bin per colour, off the printed sheet and reachable for a vertical drop. What bounds the
# layout: J1 stays within +-90 deg, so every bin lies at base x > 0; the arm reaches 200 mm from
# the shoulder (base z = 95), so a ball released 20 mm above a 24 mm rim (centre at z = 54) can
# be at most ~195 mm from the base axis; the plate covers base x -45 .. 185, y -150 .. 175, the
# sheet (squares + 15 mm, the region the detector counts as board) base y -140 .. 140. Beyond the
# plate only the -y side has table within reach (at +y the plate ends at 175 mm), so three bins
# stand on the table against the plate's -y edge and three on the plate's white strip beyond the
# sheet at +y. 32 mm bins with 2 mm walls leave a 28 mm opening for a 20 mm ball; they stand 1 mm
# apart, the first of each row at ~80 deg bearing (10 deg inside J1's limit). The file format
# stands bins on the table, so the +y bins, 24 mm tall on the 6 mm plate, are written as 30 mm
# from the table: every rim is at base z = 24. Checked in tests/motion/collision_world_test.cc:
# a held ball released 20 mm above each rim is reached by the pick-and-place primitives with a
# collision-free plan, the descent at least 9 deg inside every joint limit and 13 mm beyond the
# clearance margin. The camera sees the board, not these strips: the bins lie just beyond the
# image's left and right edges (the sorter knows where they are from this file).
bins:
  - {color: red, center_mm: [30, -166], size_mm: [32, 32, 30], wall_mm: 2}
  - {color: orange, center_mm: [63, -166], size_mm: [32, 32, 30], wall_mm: 2}
  - {color: yellow, center_mm: [96, -166], size_mm: [32, 32, 30], wall_mm: 2}
  - {color: green, center_mm: [33, 158], size_mm: [32, 32, 30], wall_mm: 2}
  - {color: blue, center_mm: [66, 158], size_mm: [32, 32, 30], wall_mm: 2}
  - {color: purple, center_mm: [99, 158], size_mm: [32, 32, 30], wall_mm: 2}

# Fixed obstacles. The camera hangs from a boom on a mast standing on the table beyond the board's
# far edge; the mast's clamp is the dark shape at the bottom of the real images.
obstacles:
  - name: mast_clamp
    shape: box
    base_T_obstacle: [[1, 0, 0, 222], [0, 1, 0, 0], [0, 0, 1, 9], [0, 0, 0, 1]]
    size_mm: [50, 100, 30]
  - name: camera_mast
    shape: cylinder
    base_T_obstacle: [[1, 0, 0, 232], [0, 1, 0, 0], [0, 0, 1, 144], [0, 0, 0, 1]]
    radius_mm: 12
    length_mm: 300
  - name: camera_boom
    shape: box
    base_T_obstacle: [[1, 0, 0, 216], [0, 1, 0, 0], [0, 0, 1, 284], [0, 0, 0, 1]]
    size_mm: [50, 20, 16]
  - name: camera_body
    shape: box
    base_T_obstacle: [[1, 0, 0, 200], [0, 1, 0, 0], [0, 0, 1, 268], [0, 0, 0, 1]]
    size_mm: [36, 40, 30]

# Tic-tac-toe (pickplace tictactoe), in board squares: a 3 x 3 grid of one-square cells on
# squares [4, 4]..[6, 6] (base x 75..150, y -25..50: cell centres 87.5..137.5 mm out) and five
# squares for the robot's pieces on the sheet at +y, toward the camera-clear pose. What bounds the
# layout: near its column the arm cannot reach the board (no valid vertical approach within
# base x < 75 mm for |y| < 50 mm), so the band deep enough for three rows of cells is 75 mm and a
# cell is one square; the gripper housing's underside is 11 mm above the tool point and 58 mm
# wide, so a piece picked from the supply needs its neighbours about two squares away (a ball one
# square away is under the housing), while a piece placed on a cell is released 12 mm above the
# board, clear of the pieces on the neighbouring cells. Checked in tests/tasks/
# tictactoe_player_test.cc: every cell has a place and every supply square a pick with every other
# cell and square occupied.
tictactoe:
  origin_square: [4, 4]
  cell_squares: 1
  person_color: blue
  robot_color: red
  supply_squares: [[8, 5], [8, 3], [9, 4], [7, 2], [9, 1]]
