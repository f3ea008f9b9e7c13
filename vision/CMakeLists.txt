# pickplace::vision: ball detection and colour classification (colour classes as data, board
# region, detector, overlays).
pickplace_add_library(NAME vision
  SOURCES
    src/ball_detector.cc
    src/internal/outline_refinement.cc
    src/board_region.cc
    src/color_classes.cc
    src/color_learning.cc
  DEPS pickplace::calib pickplace::core ${OpenCV_LIBS}
  PRIVATE_DEPS fmt::fmt)
