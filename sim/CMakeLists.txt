# pickplace::sim: the digital twin: scene, exact ray geometry, renderer, ground truth, scene
# sampling and synthetic datasets.
pickplace_add_library(NAME sim
  SOURCES
    src/ground_truth.cc
    src/ray_geometry.cc
    src/renderer.cc
    src/scene_sampling.cc
    src/synthetic_dataset.cc
    src/scene_geometry.cc
    src/twin.cc
  DEPS pickplace::datasets pickplace::motion pickplace::cell pickplace::camera pickplace::core
    ${OpenCV_LIBS}
  PRIVATE_DEPS fmt::fmt)
