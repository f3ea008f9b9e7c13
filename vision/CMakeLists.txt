# pickplace::vision: ball detection and colour classification (colour classes as data, board
# region, detector, overlays) and where frames come from (a camera, a folder).
pickplace_add_library(NAME vision
  SOURCES
    src/ball_detector.cc
    src/internal/outline_refinement.cc
    src/board_region.cc
    src/color_classes.cc
    src/frame_source.cc
    src/color_learning.cc
  DEPS pickplace::calib pickplace::core ${OpenCV_LIBS}
  PRIVATE_DEPS fmt::fmt opencv_videoio)
