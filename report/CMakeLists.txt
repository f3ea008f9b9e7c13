# pickplace::report: one self-contained HTML page (docs/REPORT.md) from the JSON and CSV files the
# commands write. The page's scripts and styles are embedded at build time: Chart.js from Debian's
# libjs-chart.js (never committed here) and the project's own report.js / report.css.
pickplace_add_library(NAME report
  SOURCES
    src/html_report.cc
    src/report_inputs.cc
    src/calibration_section.cc
    src/registration_section.cc
    src/motion_section.cc
    src/sorting_section.cc
    src/tracking_section.cc
    src/internal/html.cc
    src/internal/image_embedding.cc
    src/internal/json_fields.cc
    src/internal/statistics.cc
  DEPS pickplace::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(pickplace_report SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# Chart.js's browser build: Debian's package installs it here (scripts/setup.sh).
find_file(PICKPLACE_CHARTJS chart.min.js
  PATHS /usr/share/javascript/chart.js /usr/share/nodejs/chart.js/dist
  NO_DEFAULT_PATH
  DOC "Chart.js browser build (UMD) embedded in the HTML reports")
if(NOT PICKPLACE_CHARTJS)
  message(FATAL_ERROR "Chart.js (chart.min.js) not found: install Debian's libjs-chart.js "
                      "(scripts/setup.sh) or set PICKPLACE_CHARTJS to its browser build")
endif()
set(assets_out "${CMAKE_CURRENT_BINARY_DIR}/report_assets.cc")
set(assets_script "${PROJECT_SOURCE_DIR}/cmake/EmbedReportAssets.cmake")
set(assets
  "${PICKPLACE_CHARTJS}"
  "${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js"
  "${CMAKE_CURRENT_SOURCE_DIR}/assets/report.css")
add_custom_command(OUTPUT ${assets_out}
  COMMAND ${CMAKE_COMMAND} -DOUT=${assets_out} "-DCHARTJS=${PICKPLACE_CHARTJS}"
          "-DREPORT_JS=${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js"
          "-DREPORT_CSS=${CMAKE_CURRENT_SOURCE_DIR}/assets/report.css" -P ${assets_script}
  DEPENDS ${assets} ${assets_script}
  COMMENT "Embedding the report's scripts and styles"
  VERBATIM)
target_sources(pickplace_report PRIVATE ${assets_out})
target_include_directories(pickplace_report PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
