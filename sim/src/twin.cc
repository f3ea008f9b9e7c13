#include "pickplace/sim/twin.h"

#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"

namespace pickplace::sim {
namespace {

// Where the tool hangs at rest in the real images: over the board's top inner-corner rows, in
// front of the base, high enough that the gripper clears the balls [mm, base frame].
const Eigen::Vector3d kRestToolPosition(55.0, 0.0, 85.0);

}  // namespace

Twin::Twin(cell::WorkCell cell, motion::RobotModel robot, datasets::LensResidual residual)
    : Twin(cell, std::move(robot), datasets::TrueLens(cell.camera, residual)) {}

Twin::Twin(cell::WorkCell cell, motion::RobotModel robot, datasets::TrueLens lens)
    : cell_(std::move(cell)), robot_(std::move(robot)), arm_(robot_), renderer_(std::move(lens)) {
  cell_.camera = renderer_.lens().camera();
  const motion::IkSummary ik = motion::SolveIk(robot_, kRestToolPosition);
  if (const motion::IkSolution* best = ik.Best()) rest_q_ = best->q;
}

Scene Twin::EmptyScene() const {
  Scene scene(cell_);
  PoseArm(&scene, rest_q_);
  return scene;
}

void Twin::PoseArm(Scene* scene, const Eigen::Vector3d& q) const {
  scene->joint_angles = q;
  scene->arm = arm_.Pose(q);
}

Eigen::Vector3d Twin::HeldBallCenter(const Eigen::Vector3d& q) const {
  return motion::ToolPosition<double>(robot_, q);
}

SyntheticImage Twin::Render(const Scene& scene, const RenderOptions& options, uint64_t noise_seed,
                            const TruthOptions& truth_options) const {
  RenderOutput out = renderer_.Render(scene, options, noise_seed);
  return {out.image, ComputeTruth(scene, renderer_.lens(), truth_options), out.stats};
}

}  // namespace pickplace::sim
