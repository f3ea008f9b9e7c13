# pickplace::tasks: what the robot does for a person: sort the balls into their bins, follow a
# moving ball, play tic-tac-toe. Each task runs on the interfaces of the libraries below it (a
# camera as frames, the arm through the driver), so the same code drives the twin and the lab.
pickplace_add_library(NAME tasks
  SOURCES
    src/ball_filter.cc
    src/intercept.cc
    src/run_program.cc
    src/sorter.cc
    src/time_optimal.cc
    src/tracker.cc
    src/tictactoe_game.cc
    src/tictactoe_opponent.cc
    src/tictactoe_player.cc
  DEPS pickplace::vision pickplace::calib pickplace::driver pickplace::motion pickplace::cell
    pickplace::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt Threads::Threads)
