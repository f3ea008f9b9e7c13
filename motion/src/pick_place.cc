#include "pickplace/motion/pick_place.h"

#include <fmt/format.h>

#include <variant>

#include "pickplace/core/error.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;

// A trajectory that holds q for `duration_s`.
JointTrajectory Hold(const JointVector& q, double duration_s) {
  TrajectorySegment s;
  s.duration = duration_s;
  for (int j = 0; j < kNumJoints; ++j) s.c[j][0] = q[j];
  return JointTrajectory({s});
}

// Sets the checker's grasp state for the scope, restoring the previous one after.
class ScopedGrasp {
 public:
  ScopedGrasp(CollisionChecker* checker, const GraspState& grasp)
      : checker_(checker), saved_(checker->grasp()) {
    checker_->set_grasp(grasp);
  }
  ~ScopedGrasp() { checker_->set_grasp(saved_); }
  ScopedGrasp(const ScopedGrasp&) = delete;
  ScopedGrasp& operator=(const ScopedGrasp&) = delete;

 private:
  CollisionChecker* checker_;
  GraspState saved_;
};

}  // namespace

bool PickPlaceOptions::IsValid(std::string* why) const {
  if (!(approach_height_mm > 0.0) || !(min_approach_height_mm > 0.0) || !(gripper_open_s > 0.0) ||
      !(gripper_close_s > 0.0) || !(plan_budget_s > 0.0)) {
    *why =
        "approach_height_mm, min_approach_height_mm, gripper_open_s, gripper_close_s and "
        "plan_budget_s must be > 0";
    return false;
  }
  if (!camera_clear_q.allFinite()) {
    *why = "camera_clear_q must be finite";
    return false;
  }
  return trajectory.IsValid(why) && line.IsValid(why);
}

const char* ToString(PrimitiveTermination termination) {
  switch (termination) {
    case PrimitiveTermination::kSuccess:
      return "success";
    case PrimitiveTermination::kNoApproach:
      return "no approach";
    case PrimitiveTermination::kPlanningFailed:
      return "planning failed";
  }
  return "?";
}

double MotionProgram::Duration() const {
  double d = 0.0;
  for (const MotionStep& s : steps) d += s.trajectory.duration();
  return d;
}

JointTrajectory MotionProgram::Flatten() const {
  JointTrajectory all;
  for (const MotionStep& s : steps) all.Append(s.trajectory);
  return all;
}

PickPlacePlanner::PickPlacePlanner(std::shared_ptr<CollisionChecker> checker,
                                   std::unique_ptr<Planner> planner,
                                   const PickPlaceOptions& options)
    : checker_(std::move(checker)), planner_(std::move(planner)), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("PickPlaceOptions: " + why);
  if (checker_ == nullptr || planner_ == nullptr) {
    throw Error("PickPlacePlanner: needs a collision checker and a planner");
  }
  planner_->Setup(checker_);
}

MotionStep PickPlacePlanner::GripperStep(const std::string& label, int command, double duration_s,
                                         const JointVector& q) const {
  MotionStep step;
  step.kind = StepKind::kGripper;
  step.label = label;
  step.gripper_command = command;
  step.trajectory = Hold(q, duration_s);
  step.grasp = checker_->grasp();
  return step;
}

bool PickPlacePlanner::FreeMotion(const JointVector& q, const std::vector<JointVector>& goals,
                                  const std::string& label, MotionProgram* program,
                                  std::string* why) {
  PlanningRequest request;
  request.start = q;
  request.goals = goals;
  const MotionSummary motion = PlanMotion(*planner_, *checker_, request, options_.trajectory,
                                          Deadline(options_.plan_budget_s));
  if (!motion.ok()) {
    *why = fmt::format("{}: {} ({})", label, ToString(motion.plan.termination), motion.message);
    return false;
  }
  MotionStep step;
  step.label = label;
  step.trajectory = motion.trajectory;
  step.grasp = checker_->grasp();
  program->steps.push_back(std::move(step));
  program->final_q = motion.plan.path.empty() ? q : motion.plan.path.back();
  return true;
}

bool PickPlacePlanner::FindApproach(const JointVector& q, const Vector3d& p,
                                    const GraspState& free_grasp, const GraspState& descent_grasp,
                                    JointVector* q_above, LineSummary* descent, std::string* why) {
  // The usual height first; then lower ones, for targets near the base where the arm folded
  // over a high approach pose meets itself.
  const double high = options_.approach_height_mm;
  const double low = std::min(options_.min_approach_height_mm, high);
  std::string reasons;
  for (const double height : {high, 0.5 * (high + low), low}) {
    std::string why_here;
    if (FindApproachAt(q, p, height, free_grasp, descent_grasp, q_above, descent, &why_here)) {
      return true;
    }
    if (reasons.empty()) reasons = why_here;
    if (height <= low) break;
  }
  *why = reasons;
  return false;
}

bool PickPlacePlanner::FindApproachAt(const JointVector& q, const Vector3d& p, double height_mm,
                                      const GraspState& free_grasp, const GraspState& descent_grasp,
                                      JointVector* q_above, LineSummary* descent,
                                      std::string* why) {
  const RobotModel& model = checker_->robot();
  const Vector3d p_above = p + Vector3d(0.0, 0.0, height_mm);
  const PositionGoals above = GoalsForPosition(model, p_above, q);
  if (above.termination != PlanTermination::kSuccess) {
    *why = fmt::format("above the target: {} ({})", ToString(above.termination), above.message);
    return false;
  }
  std::string reasons;
  for (const JointVector& candidate : above.goals) {
    {
      ScopedGrasp grasp(checker_.get(), free_grasp);
      if (!checker_->IsValid(candidate)) {
        reasons += fmt::format("; above: {}", checker_->Describe(checker_->Clearance(candidate)));
        continue;
      }
    }
    LineSummary line = StraightLine(model, candidate, p, options_.line);
    if (!line.ok()) {
      reasons += fmt::format("; descent: {} ({})", ToString(line.termination), line.message);
      continue;
    }
    ScopedGrasp grasp(checker_.get(), descent_grasp);
    double last_valid = 0.0;
    if (!IsTrajectoryValid(*checker_, line.trajectory, &last_valid)) {
      reasons += fmt::format("; descent collides: {}",
                             DescribeFirstCollision(*checker_, line.trajectory, last_valid));
      continue;
    }
    *q_above = candidate;
    *descent = std::move(line);
    return true;
  }
  *why = fmt::format("no valid vertical approach to ({:.1f}, {:.1f}, {:.1f}) mm{}", p.x(), p.y(),
                     p.z(), reasons);
  return false;
}

PrimitiveSummary PickPlacePlanner::MoveToCameraClear(const JointVector& q) {
  PrimitiveSummary result;
  std::string why;
  if (!FreeMotion(q, {options_.camera_clear_q}, "move to the camera-clear pose", &result.program,
                  &why)) {
    result.termination = PrimitiveTermination::kPlanningFailed;
    result.message = why;
  }
  return result;
}

PrimitiveSummary PickPlacePlanner::Pick(const JointVector& q, int ball, double ball_radius_mm) {
  if (held_object_ >= 0) throw Error("Pick: a ball is already held; place it first");
  const CollisionWorld& world = checker_->world();
  if (ball < 0 || ball >= world.size() ||
      !std::holds_alternative<Sphere>(world.objects[ball].shape)) {
    throw Error(fmt::format("Pick: world object {} is not a ball", ball));
  }
  if (!(ball_radius_mm > 0.0)) throw Error(fmt::format("Pick: ball radius {} mm", ball_radius_mm));
  const Vector3d p = std::get<Sphere>(world.objects[ball].shape).center;
  const std::string& name = world.objects[ball].name;

  PrimitiveSummary result;
  const GraspState free = checker_->grasp();
  const GraspState descent{ball, 0.0};
  JointVector q_above;
  LineSummary down;
  std::string why;
  if (!FindApproach(q, p, free, descent, &q_above, &down, &why)) {
    result.termination = PrimitiveTermination::kNoApproach;
    result.message = fmt::format("pick {}: {}", name, why);
    return result;
  }
  MotionProgram& program = result.program;
  if (!FreeMotion(q, {q_above}, "move above " + name, &program, &why)) {
    result.termination = PrimitiveTermination::kPlanningFailed;
    result.message = fmt::format("pick {}: {}", name, why);
    return result;
  }
  const RobotModel& model = checker_->robot();
  program.steps.push_back(
      GripperStep("open gripper", model.gripper().open_command, options_.gripper_open_s, q_above));
  program.steps.push_back({StepKind::kMove, "descend to " + name, down.trajectory, -1, descent});
  program.steps.push_back(GripperStep("close gripper", model.gripper().closed_command,
                                      options_.gripper_close_s, down.q_end));
  program.steps.back().grasp = descent;
  // The lift retraces the checked descent; the ball, held now, was exempt along it.
  program.steps.push_back(
      {StepKind::kMove, "lift " + name, down.trajectory.Reversed(), -1, descent});
  program.final_q = q_above;
  held_object_ = ball;
  held_radius_ = ball_radius_mm;
  checker_->set_grasp(GraspState{ball, ball_radius_mm});
  return result;
}

PrimitiveSummary PickPlacePlanner::Place(const JointVector& q, const Vector3d& drop_point) {
  if (held_object_ < 0) throw Error("Place: no ball is held");
  PrimitiveSummary result;
  const GraspState carry{held_object_, held_radius_};
  JointVector q_above;
  LineSummary down;
  std::string why;
  if (!FindApproach(q, drop_point, carry, carry, &q_above, &down, &why)) {
    result.termination = PrimitiveTermination::kNoApproach;
    result.message = "place: " + why;
    return result;
  }
  MotionProgram& program = result.program;
  if (!FreeMotion(q, {q_above}, "move above the drop point", &program, &why)) {
    result.termination = PrimitiveTermination::kPlanningFailed;
    result.message = "place: " + why;
    return result;
  }
  const RobotModel& model = checker_->robot();
  program.steps.push_back(
      {StepKind::kMove, "descend to the drop point", down.trajectory, -1, carry});
  program.steps.push_back(GripperStep("open gripper", model.gripper().open_command,
                                      options_.gripper_open_s, down.q_end));
  // Retracing the descent without the ball checks a subset of what the descent checked.
  program.steps.push_back({StepKind::kMove, "retreat", down.trajectory.Reversed(), -1, carry});
  program.final_q = q_above;
  checker_->set_grasp(GraspState{});
  checker_->SetObjectActive(held_object_, false);
  held_object_ = -1;
  held_radius_ = 0.0;
  return result;
}

}  // namespace pickplace::motion
