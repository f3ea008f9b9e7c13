// Shared fixtures of the twin's tests: the lab twin, a small camera for brute-force references,
// and the sanitizer switch (an ASan + UBSan build renders ~50x slower, so statistical goals are
// checked in the Release run and the sanitizer run renders fewer images).
#pragma once

#include <Eigen/Core>

#include "pickplace/camera/camera.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::sim::testing {

inline constexpr bool kSanitized = pickplace::testing::kSanitizedBuild;

// `n` in a normal build, 1 under the sanitizers.
constexpr int Scaled(int n) { return kSanitized ? 1 : n; }

inline const Twin& LabTwin() {
  static const Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  return twin;
}

// A small distorted pinhole camera at the lab camera's pose: brute-force references (every pixel
// supersampled) stay affordable.
inline const Twin& SmallTwin() {
  constexpr int kW = 200, kH = 150;
  Eigen::VectorXd params(9);
  params << 150, 150, 0.5 * (kW - 1), 0.5 * (kH - 1), -0.25, 0.06, 0.0005, -0.0003, 0;
  static const Twin twin(
      cell::LoadWorkCell(""), motion::RobotModel::Load(),
      datasets::TrueLens(camera::Camera(camera::CameraModelType::kPinholeRadtan, kW, kH, params)));
  return twin;
}

}  // namespace pickplace::sim::testing
