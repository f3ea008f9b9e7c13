# End-to-end tests of the `pickplace` program: exit codes, error messages, atomic outputs, and a
# twin round trip (synth -> detect -> locate, calibrate) through the command line.
if(TARGET pickplace)
  add_test(NAME CommandLine.EndToEnd
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:pickplace>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
  set_tests_properties(CommandLine.EndToEnd PROPERTIES LABELS cli TIMEOUT 300)
endif()

# Bad input against every command, as a table (exit status, one line on stderr, files unchanged).
if(TARGET pickplace)
  add_test(NAME CommandLine.HostileInput
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile_input_test.sh $<TARGET_FILE:pickplace>
                   ${CMAKE_CURRENT_BINARY_DIR}/hostile_work ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/image)
  set_tests_properties(CommandLine.HostileInput PROPERTIES LABELS cli TIMEOUT 300)
endif()

# The driver against `pickplace armsim` over UDP on loopback (the test starts the server itself).
if(TARGET pickplace)
  pickplace_add_test(NAME arm_udp_test SOURCES arm_udp_test.cc
    DEPS pickplace::driver pickplace::cell nlohmann_json::nlohmann_json fmt::fmt
    LABELS cli)
  target_compile_definitions(arm_udp_test PRIVATE PICKPLACE_BINARY="$<TARGET_FILE:pickplace>")
  add_dependencies(arm_udp_test pickplace)
endif()

# The sorting app through the simulated arm served over UDP (real time: about 10 s per ball).
if(TARGET pickplace)
  add_test(NAME CommandLine.SortOverUdp
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sort_udp_test.sh $<TARGET_FILE:pickplace>
                   ${CMAKE_CURRENT_BINARY_DIR}/sort_udp_work)
  set_tests_properties(CommandLine.SortOverUdp PROPERTIES LABELS cli TIMEOUT 300)
endif()

# The tic-tac-toe game on the twin through the command line: a perfect opponent, a scripted one
# with every mistake, bad input.
if(TARGET pickplace)
  add_test(NAME CommandLine.TicTacToe
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tictactoe_test.sh $<TARGET_FILE:pickplace>
                   ${CMAKE_CURRENT_BINARY_DIR}/tictactoe_work)
  set_tests_properties(CommandLine.TicTacToe PROPERTIES LABELS cli TIMEOUT 120)
endif()

# Following a moving ball on the twin through the command line: the summary and log against each
# other and the report, bad input.
if(TARGET pickplace)
  add_test(NAME CommandLine.Track
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/track_test.sh $<TARGET_FILE:pickplace>
                   ${CMAKE_CURRENT_BINARY_DIR}/track_work)
  set_tests_properties(CommandLine.Track PROPERTIES LABELS cli TIMEOUT 120)
endif()
