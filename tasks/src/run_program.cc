#include "pickplace/tasks/run_program.h"

#include <fmt/format.h>

#include "pickplace/tasks/time_optimal.h"

namespace pickplace::tasks {

ProgramRun RunProgram(const motion::MotionProgram& program, driver::ArmDriver& arm,
                      motion::CollisionChecker& checker) {
  ProgramRun run;
  for (const motion::MotionStep& step : program.steps) {
    ++run.steps;
    driver::ExecutionSummary s;
    if (step.kind == motion::StepKind::kGripper) {
      s = arm.SetGripper(step.gripper_command, step.trajectory.duration());
      run.bound_s += step.trajectory.duration();
    } else {
      const motion::GraspState saved = checker.grasp();
      checker.set_grasp(step.grasp);
      s = arm.Execute(step.trajectory, checker);
      checker.set_grasp(saved);
      run.bound_s += TimeOptimalDuration(step.trajectory, arm.model());
    }
    run.motion_s += s.elapsed_s;
    if (!s.ok()) {
      run.ok = false;
      run.message = fmt::format("{}: {}", step.label, s.BriefReport());
      return run;
    }
  }
  return run;
}

}  // namespace pickplace::tasks
