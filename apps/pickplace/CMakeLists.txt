# The `pickplace` program. Each subcommand is one file in commands/.
add_executable(pickplace
  main.cc
  cli_checks.cc
  commands/version_command.cc
  commands/fk_command.cc
  commands/ik_command.cc
  commands/synth_command.cc
  commands/calibrate_command.cc
  commands/corners_command.cc
  commands/detect_command.cc
  commands/plan_command.cc
  commands/register_command.cc
  commands/locate_command.cc
  commands/arm_command.cc
  commands/armsim_command.cc
  commands/arm_connection.cc
  commands/sort_command.cc
  commands/report_command.cc
  commands/colors_command.cc
  commands/tictactoe_command.cc
  commands/track_command.cc
  # one line per subcommand file
)
target_link_libraries(pickplace PRIVATE
  pickplace::core
  pickplace::camera
  pickplace::cell
  pickplace::motion
  pickplace::sim
  pickplace::calib
  pickplace::datasets
  pickplace::vision
  pickplace::driver
  pickplace::tasks
  pickplace::report
  # one line per library the commands use
  CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog glog::glog
  pickplace::warnings pickplace::sanitize)
