# Tests for pickplace::tasks.
pickplace_add_test(NAME tictactoe_game_test SOURCES tictactoe_game_test.cc DEPS pickplace::tasks)
pickplace_add_test(NAME ball_filter_test SOURCES ball_filter_test.cc DEPS pickplace::tasks)
pickplace_add_test(NAME intercept_test SOURCES intercept_test.cc DEPS pickplace::tasks)
pickplace_add_test(NAME sorter_test SOURCES sorter_test.cc DEPS pickplace::tasks pickplace::sim)
pickplace_add_test(NAME tictactoe_player_test SOURCES tictactoe_player_test.cc
  DEPS pickplace::tasks pickplace::sim)
pickplace_add_test(NAME tictactoe_game_play_test SOURCES tictactoe_game_play_test.cc
  DEPS pickplace::tasks pickplace::sim)
pickplace_add_test(NAME tracker_test SOURCES tracker_test.cc DEPS pickplace::tasks pickplace::sim fmt::fmt)
