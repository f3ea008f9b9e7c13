#include "pickplace/sim/arm_record_json.h"

#include "pickplace/core/units.h"

namespace pickplace::sim {
namespace {

nlohmann::json Deg(const JointVector& q) {
  return {RadToDeg(q[0]), RadToDeg(q[1]), RadToDeg(q[2])};
}

nlohmann::json TimeOrNull(double t_s) { return t_s < 0.0 ? nlohmann::json() : nlohmann::json(t_s); }

}  // namespace

nlohmann::json ArmRecordJson(const ArmRecord& record) {
  nlohmann::json setpoints = nlohmann::json::array();
  for (const SetpointEvent& e : record.setpoints) {
    setpoints.push_back({{"t_s", e.t_s},
                         {"q_deg", Deg(e.q)},
                         {"duration_ms", e.duration_s * 1e3},
                         {"mode", driver::ToString(e.mode)},
                         {"outside_limits", e.limit_violations != 0}});
  }
  nlohmann::json gripper = nlohmann::json::array();
  for (const GripperEvent& e : record.gripper) {
    gripper.push_back({{"t_s", e.t_s}, {"command", e.command}});
  }
  nlohmann::json contacts = nlohmann::json::array();
  for (const ContactEvent& c : record.contacts) {
    contacts.push_back({{"start_s", c.start_s},
                        {"end_s", TimeOrNull(c.end_s)},
                        {"body", motion::ToString(c.body)},
                        {"object", c.object},
                        {"blocking", c.blocking},
                        {"min_distance_mm", c.min_distance_mm}});
  }
  nlohmann::json balls = nlohmann::json::array();
  for (const BallEvent& b : record.balls) {
    balls.push_back({{"t_s", b.t_s},
                     {"ball", b.ball},
                     {"kind", ToString(b.kind)},
                     {"p_mm", {b.p_base.x(), b.p_base.y(), b.p_base.z()}},
                     {"where", b.where}});
  }
  return {{"packets", record.packets},
          {"unknown", record.unknown},
          {"malformed", record.malformed},
          {"stall_start_s", TimeOrNull(record.stall_start_s)},
          {"limit_violations", record.LimitViolations()},
          {"collisions", record.Collisions()},
          {"setpoints", setpoints},
          {"gripper", gripper},
          {"contacts", contacts},
          {"balls", balls}};
}

}  // namespace pickplace::sim
