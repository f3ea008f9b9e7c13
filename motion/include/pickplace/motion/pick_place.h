// The motion primitives the sorter uses: move to the camera-clear pose, pick a ball (above,
// descend, close, lift) and place it (above a drop point, descend, open, retreat). Each returns a
// program of steps, arm motions and gripper commands, that runs from the given configuration.
//
//   auto checker = std::make_shared<CollisionChecker>(model, world);   // world with the balls
//   PickPlacePlanner primitives(checker, MakePlanner(PlannerKind::kBoth));
//   PrimitiveSummary pick = primitives.Pick(q_now, ball_index, 10.0);    // ball_index in world
//   PrimitiveSummary place = primitives.Place(pick.program.final_q, drop_point, 10.0);
//
// The ball being picked is exempt from collision checks from the descent on (the jaws close
// around it); once lifted it is carried as a sphere at the tool point, and after the place it is
// gone from the world. Free motions are planned (Planner), vertical ones are straight tool-point
// lines (cartesian_line.h); every arm motion is checked continuously before it is returned.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pickplace/motion/cartesian_line.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/motion_plan.h"
#include "pickplace/motion/planner.h"
#include "pickplace/motion/trajectory.h"
#include "pickplace/motion/trajectory_generation.h"

namespace pickplace::motion {

struct PickPlaceOptions {
  // The vertical approach starts this far above the grasp or drop point [mm] ...
  double approach_height_mm = 40.0;
  // ... or, where no approach from there is valid (near the base the arm folds over a high
  // approach pose into itself), as low as this [mm].
  double min_approach_height_mm = 15.0;
  // Time the gripper needs to open or close; the arm holds still meanwhile [s].
  double gripper_open_s = 0.4;
  double gripper_close_s = 0.6;
  // A pose that leaves the board in full view of the lab camera: the arm turned away from the
  // board toward base +y (J1 = 85 deg, 5 deg inside its limit), the upper arm upright and the
  // forearm raised 60 deg (J3 = -60 deg), above and behind the camera's view [rad]. Check it for
  // another cell.
  JointVector camera_clear_q = JointVector(1.4835298641951802, 0.0, -1.0471975511965976);
  double plan_budget_s = 0.05;   // time for each free-space plan [s]
  TrajectoryOptions trajectory;  // free motions
  LineOptions line;              // vertical motions

  bool IsValid(std::string* why) const;
};

enum class StepKind { kMove, kGripper };

struct MotionStep {
  StepKind kind = StepKind::kMove;
  std::string label;           // "move above ball", "descend", "close gripper", ...
  JointTrajectory trajectory;  // kMove: the motion; kGripper: a hold for the gripper's time
  int gripper_command = -1;    // kGripper: the command byte (RobotModel::gripper())
  // The checker's grasp state the motion was certified with (the ball exempt during a descent,
  // held while carried): whoever runs the step certifies it again under the same state.
  GraspState grasp;
};

struct MotionProgram {
  std::vector<MotionStep> steps;
  JointVector final_q = JointVector::Zero();  // [rad] where the arm ends
  double Duration() const;                    // [s]
  // All steps as one trajectory (gripper steps as holds).
  JointTrajectory Flatten() const;
};

enum class PrimitiveTermination {
  kSuccess,
  kNoApproach,      // no IK solution above the target has a valid vertical line down to it
  kPlanningFailed,  // the free motion to the approach pose failed (message says why)
};
const char* ToString(PrimitiveTermination termination);

struct PrimitiveSummary {
  PrimitiveTermination termination = PrimitiveTermination::kSuccess;
  std::string message;
  MotionProgram program;
  bool ok() const { return termination == PrimitiveTermination::kSuccess; }
};

class PickPlacePlanner {
 public:
  // `checker` is shared with the planner (Setup() is called here); its grasp state and active
  // objects are updated as balls are picked and placed.
  PickPlacePlanner(std::shared_ptr<CollisionChecker> checker, std::unique_ptr<Planner> planner,
                   const PickPlaceOptions& options = PickPlaceOptions());

  PrimitiveSummary MoveToCameraClear(const JointVector& q);
  // Picks the ball that is world object `ball` (a Sphere) of radius `ball_radius_mm`; on success
  // the ball is held.
  PrimitiveSummary Pick(const JointVector& q, int ball, double ball_radius_mm);
  // Drops the held ball with its centre at `drop_point` [mm, base]; on success nothing is held
  // and the ball is removed from the world.
  PrimitiveSummary Place(const JointVector& q, const Eigen::Vector3d& drop_point);

  const CollisionChecker& checker() const { return *checker_; }
  const PickPlaceOptions& options() const { return options_; }

 private:
  // A planned and timed free motion from q to one of `goals`.
  bool FreeMotion(const JointVector& q, const std::vector<JointVector>& goals,
                  const std::string& label, MotionProgram* program, std::string* why);
  // An approach pose above `p` (nearest q first) whose vertical line down to `p` is valid with
  // `descent_grasp`; fills the line.
  bool FindApproach(const JointVector& q, const Eigen::Vector3d& p, const GraspState& free_grasp,
                    const GraspState& descent_grasp, JointVector* q_above, LineSummary* descent,
                    std::string* why);
  // The same from one approach height [mm].
  bool FindApproachAt(const JointVector& q, const Eigen::Vector3d& p, double height_mm,
                      const GraspState& free_grasp, const GraspState& descent_grasp,
                      JointVector* q_above, LineSummary* descent, std::string* why);
  MotionStep GripperStep(const std::string& label, int command, double duration_s,
                         const JointVector& q) const;

  std::shared_ptr<CollisionChecker> checker_;
  std::unique_ptr<Planner> planner_;
  PickPlaceOptions options_;
  int held_object_ = -1;
  double held_radius_ = 0.0;
};

}  // namespace pickplace::motion
