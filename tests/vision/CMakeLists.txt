# Tests for pickplace::vision (pickplace_add_test calls).
pickplace_add_test(NAME color_classes_test SOURCES color_classes_test.cc DEPS pickplace::vision)
pickplace_add_test(
    NAME ball_detector_test SOURCES ball_detector_test.cc DEPS pickplace::vision pickplace::sim)
pickplace_add_test(NAME real_balls_test SOURCES real_balls_test.cc DEPS pickplace::vision)
pickplace_add_test(
    NAME color_learning_test SOURCES color_learning_test.cc DEPS pickplace::vision pickplace::sim)
pickplace_add_test(NAME frame_source_test SOURCES frame_source_test.cc DEPS pickplace::vision)
