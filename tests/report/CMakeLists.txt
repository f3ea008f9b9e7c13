# The report library on hand-written documents: the sort and track fixtures (fixtures/, the
# formats of docs/REPORT.md), calibration documents drawn at random, trajectory CSVs.
pickplace_add_test(NAME html_report_test SOURCES html_report_test.cc
                   DEPS pickplace::report fmt::fmt)
target_compile_definitions(html_report_test PRIVATE
  PICKPLACE_REPORT_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")

# End to end through the command line: a twin run made into one page whose numbers are checked
# against its sources; that page in headless Chromium (skipped without it); the real dataset's
# calibration page (skipped without the data).
find_package(Python3 COMPONENTS Interpreter)
if(TARGET pickplace AND Python3_Interpreter_FOUND)
  set(report_tests ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME Report.TwinRun
           COMMAND bash ${report_tests}/report_test.sh $<TARGET_FILE:pickplace>
                   ${CMAKE_CURRENT_BINARY_DIR}/twin twin)
  add_test(NAME Report.TwinInBrowser
           COMMAND ${Python3_EXECUTABLE} ${report_tests}/browser_check.py
                   ${CMAKE_CURRENT_BINARY_DIR}/twin/run/report.html --expect-sections 6)
  add_test(NAME Report.RealDataset
           COMMAND bash ${report_tests}/report_test.sh $<TARGET_FILE:pickplace>
                   ${CMAKE_CURRENT_BINARY_DIR}/real real)
  set_tests_properties(Report.TwinRun PROPERTIES FIXTURES_SETUP report_twin)
  set_tests_properties(Report.TwinInBrowser PROPERTIES FIXTURES_REQUIRED report_twin)
  set_tests_properties(Report.TwinRun Report.TwinInBrowser Report.RealDataset PROPERTIES
                       LABELS cli TIMEOUT 300 SKIP_RETURN_CODE 77
                       ENVIRONMENT "PYTHON=${Python3_EXECUTABLE}")
endif()
