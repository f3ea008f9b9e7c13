// The simulated arm's record as JSON (degrees and seconds at this edge), as
// `pickplace armsim --record FILE` writes it for tests and people to check what the arm was sent
// and what it touched:
//   {"packets": n, "unknown": n, "malformed": n, "stall_start_s": t | null,
//    "limit_violations": n, "collisions": n,
//    "setpoints": [{"t_s", "q_deg": [3], "duration_ms", "mode", "outside_limits"}],
//    "gripper": [{"t_s", "command"}],
//    "contacts": [{"start_s", "end_s" (null while it lasts), "body", "object", "blocking",
//                  "min_distance_mm"}],
//    "balls": [{"t_s", "ball", "kind", "p_mm": [3], "where"}]}
#pragma once

#include <nlohmann/json.hpp>

#include "pickplace/sim/simulated_arm.h"

namespace pickplace::sim {

nlohmann::json ArmRecordJson(const ArmRecord& record);

}  // namespace pickplace::sim
