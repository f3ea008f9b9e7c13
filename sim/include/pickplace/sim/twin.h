// The digital twin: the work cell, the arm's kinematics and the true lens together, so a scene
// can be posed (arm drawn from forward kinematics), rendered and given its exact truth.
//
//   const Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
//   Scene scene = twin.EmptyScene();
//   twin.PoseArm(&scene, q);
//   const SyntheticImage shot = twin.Render(scene, RenderOptions{}, seed);  // image + truth
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>

#include "pickplace/cell/work_cell.h"
#include "pickplace/datasets/dataset.h"
#include "pickplace/datasets/true_lens.h"
#include "pickplace/motion/arm_collision_model.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/ground_truth.h"
#include "pickplace/sim/renderer.h"
#include "pickplace/sim/scene.h"

namespace pickplace::sim {

struct SyntheticImage {
  cv::Mat image;  // BGR, 8-bit
  datasets::ImageTruth truth;
  RenderStats stats;
};

class Twin {
 public:
  // The lens is the cell's camera plus `residual`.
  Twin(cell::WorkCell cell, motion::RobotModel robot, datasets::LensResidual residual = {});
  // A lens other than the cell's camera (e.g. another model of the same lab lens); the cell's
  // camera is replaced by the lens's, so cell files written from the twin tell the truth.
  Twin(cell::WorkCell cell, motion::RobotModel robot, datasets::TrueLens lens);

  const cell::WorkCell& cell() const { return cell_; }
  const motion::RobotModel& robot() const { return robot_; }
  // The arm's bodies as drawn and as the planner checks them.
  const motion::ArmCollisionModel& arm() const { return arm_; }
  const datasets::TrueLens& lens() const { return renderer_.lens(); }
  const Renderer& renderer() const { return renderer_; }

  // The cell with the board in place and the arm at its rest pose.
  Scene EmptyScene() const;
  // The arm's rest pose in the lab images: the gripper hanging over the board's top rows, from
  // the inverse kinematics of kRestToolPosition (twin.cc) [rad].
  const Eigen::Vector3d& RestJointAngles() const { return rest_q_; }
  // Draws the arm at joint angles q [rad]: the robot file's collision bodies posed there.
  void PoseArm(Scene* scene, const Eigen::Vector3d& q) const;
  // Where a ball held by the gripper sits at q [mm, base frame].
  Eigen::Vector3d HeldBallCenter(const Eigen::Vector3d& q) const;

  SyntheticImage Render(const Scene& scene, const RenderOptions& options, uint64_t noise_seed,
                        const TruthOptions& truth_options = {}) const;

 private:
  cell::WorkCell cell_;
  motion::RobotModel robot_;
  motion::ArmCollisionModel arm_;
  Renderer renderer_;
  Eigen::Vector3d rest_q_ = Eigen::Vector3d::Zero();
};

}  // namespace pickplace::sim
