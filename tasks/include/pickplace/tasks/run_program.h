// Running a planned motion program (motion/pick_place.h) on the arm: each step through the
// driver, each motion certified again under the grasp state it was planned with (the ball exempt
// during a descent, held while carried), each gripper step a command and its wait.
//
//   const ProgramRun r = RunProgram(program, arm, checker);
//   if (!r.ok) stop(r.message);         // the driver holds the arm where it is
#pragma once

#include <string>

#include "pickplace/driver/arm_driver.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/pick_place.h"

namespace pickplace::tasks {

struct ProgramRun {
  bool ok = true;
  std::string message;    // "<step label>: <the driver's report>" when not ok
  double motion_s = 0.0;  // time the driver spent on the steps [s]
  double bound_s = 0.0;   // the same steps at the joint limits (time_optimal.h) [s]
  int steps = 0;          // steps run (the failed one included)
};

// `checker` is the one the program was planned with; its grasp state is restored after each
// step.
ProgramRun RunProgram(const motion::MotionProgram& program, driver::ArmDriver& arm,
                      motion::CollisionChecker& checker);

}  // namespace pickplace::tasks
