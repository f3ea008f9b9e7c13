# pickplace::sim: the digital twin: scene, exact ray geometry, renderer, ground truth, scene
# sampling and synthetic datasets; the simulated arm that speaks the arm's packets (in-process on
# a simulated clock, or served over UDP); the twin's camera as a frame source.
pickplace_add_library(NAME sim
  SOURCES
    src/ground_truth.cc
    src/ray_geometry.cc
    src/renderer.cc
    src/scene_sampling.cc
    src/synthetic_dataset.cc
    src/scene_geometry.cc
    src/twin.cc
    src/ball_drop.cc
    src/simulated_arm.cc
    src/in_process_transport.cc
    src/arm_server.cc
    src/arm_record_json.cc
    src/twin_camera.cc
    src/twin_link.cc
    src/sort_scene.cc
    src/moving_ball.cc
  DEPS pickplace::vision pickplace::datasets pickplace::driver pickplace::motion pickplace::cell pickplace::camera
    pickplace::core nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PRIVATE_DEPS fmt::fmt)
