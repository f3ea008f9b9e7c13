// The arm's packet protocol (RBE3001 firmware, 2021+), exact to the byte: 64-byte packets, bytes
// 0-3 the command id (uint32 little-endian), bytes 4-63 the payload as little-endian float32
// values (or one raw byte for the gripper), unused bytes zero. Every request is answered by one
// packet with the same id; an id the device does not know is answered with id 99 carrying the
// unknown id in bytes 4-7.
//
//   const Packet p = Encode(SetpointCommand{500.0f, SetpointMode::kSinusoidal, {0, 30, -20}});
//   Reply reply;
//   if (DecodeReply(bytes, &reply) == DecodeStatus::kOk && Answers(bytes, PacketId(p))) ...
//
// | id   | request payload (float32)                  | reply payload                        |
// | 1848 | duration_ms, mode (0 linear, 1 sinusoidal), | none (id echoed)                     |
// |      | q1_deg, q2_deg, q3_deg                      |                                      |
// | 1910 | none                                        | n_motors, then per motor setpoint_deg,|
// |      |                                             | position_deg                         |
// | 1822 | none                                        | n_motors, then per motor velocity    |
// |      |                                             | setpoint, velocity [deg/s], effort   |
// | 1962 | one byte at byte 4: 0-255 (180 open, 0 closed on the lab arms) | none (id echoed)  |
//
// Decoding never reads outside the given bytes and accepts only exactly kPacketSize of them;
// every decoded value re-encodes to the same meaningful bytes. Degrees are the wire's unit: the
// driver converts at this edge.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <variant>

namespace pickplace::driver {

inline constexpr size_t kPacketSize = 64;
inline constexpr size_t kPayloadOffset = 4;  // bytes 0-3 hold the id
inline constexpr int kMaxPayloadFloats = 15;
// Motors in this arm's replies (the n_motors field must say so).
inline constexpr int kNumMotors = 3;

using Packet = std::array<uint8_t, kPacketSize>;

enum class CommandId : uint32_t {
  kSetSetpoints = 1848,   // set setpoints with time
  kGetPositions = 1910,   // get positions and setpoints
  kGetVelocities = 1822,  // get velocities
  kGripper = 1962,        // gripper command byte
  kUnknownCommand = 99,   // reply to an id the device does not know
};
const char* ToString(CommandId id);

// How the firmware interpolates from its current setpoint to a new one over the duration.
enum class SetpointMode : uint8_t { kLinear = 0, kSinusoidal = 1 };
const char* ToString(SetpointMode mode);  // "linear", "sinusoidal"

using MotorFloats = std::array<float, kNumMotors>;

// Host -> device.
struct SetpointCommand {
  float duration_ms = 0.0f;  // [ms], >= 0, finite
  SetpointMode mode = SetpointMode::kLinear;
  MotorFloats q_deg{};  // targets [deg], finite
  bool operator==(const SetpointCommand&) const = default;
};
struct PositionsQuery {
  bool operator==(const PositionsQuery&) const = default;
};
struct VelocitiesQuery {
  bool operator==(const VelocitiesQuery&) const = default;
};
struct GripperCommand {
  uint8_t command = 0;  // the servo byte (the robot file's gripper range says which are valid)
  bool operator==(const GripperCommand&) const = default;
};
using Request = std::variant<SetpointCommand, PositionsQuery, VelocitiesQuery, GripperCommand>;

// Device -> host.
struct SetpointAck {
  bool operator==(const SetpointAck&) const = default;
};
struct PositionsReport {
  MotorFloats setpoint_deg{};  // the firmware's current (interpolated) setpoint [deg]
  MotorFloats position_deg{};  // measured [deg]
  bool operator==(const PositionsReport&) const = default;
};
struct VelocitiesReport {
  MotorFloats velocity_setpoint_deg_s{};  // [deg/s]
  MotorFloats velocity_deg_s{};           // measured [deg/s]
  MotorFloats effort{};                   // the firmware's computed effort (its own units)
  bool operator==(const VelocitiesReport&) const = default;
};
struct GripperAck {
  bool operator==(const GripperAck&) const = default;
};
struct UnknownCommandReport {
  uint32_t unknown_id = 0;  // the id the device did not know
  bool operator==(const UnknownCommandReport&) const = default;
};
using Reply =
    std::variant<SetpointAck, PositionsReport, VelocitiesReport, GripperAck, UnknownCommandReport>;

enum class DecodeStatus {
  kOk,
  kWrongSize,  // not exactly kPacketSize bytes
  kUnknownId,  // an id this side of the protocol does not know
  kBadField,   // a mode other than 0 / 1, a negative duration, n_motors other than kNumMotors
  kNonFinite,  // a NaN or infinite float where a value is meaningful
};
const char* ToString(DecodeStatus status);

// The id in bytes 0-3 (0 when `bytes` is shorter than 4).
uint32_t PacketId(std::span<const uint8_t> bytes);
CommandId IdOf(const Request& request);
CommandId IdOf(const Reply& reply);

Packet Encode(const Request& request);
Packet Encode(const Reply& reply);

// Device side: what the host sent. On any status but kOk, *out is left unchanged.
DecodeStatus DecodeRequest(std::span<const uint8_t> bytes, Request* out);
// Host side: what the device answered.
DecodeStatus DecodeReply(std::span<const uint8_t> bytes, Reply* out);

// Whether `reply` answers a request with `request_id`: the same id, or id 99 naming it.
bool Answers(std::span<const uint8_t> reply, uint32_t request_id);

// The device's answer to a request whose id it does not know.
Packet UnknownCommandReply(uint32_t unknown_id);

}  // namespace pickplace::driver
