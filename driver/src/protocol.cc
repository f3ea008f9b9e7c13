#include "pickplace/driver/protocol.h"

#include <bit>
#include <cmath>

namespace pickplace::driver {
namespace {

// Payload float slots of each packet.
constexpr int kSetpointDurationSlot = 0;
constexpr int kSetpointModeSlot = 1;
constexpr int kSetpointFirstJointSlot = 2;
constexpr int kMotorCountSlot = 0;
constexpr int kFirstMotorSlot = 1;
constexpr int kPositionFloatsPerMotor = 2;  // setpoint, position
constexpr int kVelocityFloatsPerMotor = 3;  // velocity setpoint, velocity, effort
static_assert(kFirstMotorSlot + kNumMotors * kVelocityFloatsPerMotor <= kMaxPayloadFloats,
              "the velocities of every motor fit in one packet");

void PutU32(Packet* p, size_t offset, uint32_t v) {
  for (int i = 0; i < 4; ++i) (*p)[offset + i] = static_cast<uint8_t>(v >> (8 * i));
}

uint32_t GetU32(std::span<const uint8_t> b, size_t offset) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(b[offset + i]) << (8 * i);
  return v;
}

void PutFloat(Packet* p, int slot, float v) {
  PutU32(p, kPayloadOffset + 4 * slot, std::bit_cast<uint32_t>(v));
}

float GetFloat(std::span<const uint8_t> b, int slot) {
  return std::bit_cast<float>(GetU32(b, kPayloadOffset + 4 * slot));
}

Packet WithId(CommandId id) {
  Packet p{};
  PutU32(&p, 0, static_cast<uint32_t>(id));
  return p;
}

// Reads kNumMotors floats starting at `first`, `stride` slots apart; false if one is not finite.
bool GetMotorFloats(std::span<const uint8_t> b, int first, int stride, MotorFloats* out) {
  for (int m = 0; m < kNumMotors; ++m) {
    (*out)[m] = GetFloat(b, first + m * stride);
    if (!std::isfinite((*out)[m])) return false;
  }
  return true;
}

DecodeStatus DecodeMotorCount(std::span<const uint8_t> b) {
  const float n = GetFloat(b, kMotorCountSlot);
  if (!std::isfinite(n)) return DecodeStatus::kNonFinite;
  return n == static_cast<float>(kNumMotors) ? DecodeStatus::kOk : DecodeStatus::kBadField;
}

}  // namespace

const char* ToString(CommandId id) {
  switch (id) {
    case CommandId::kSetSetpoints:
      return "set setpoints (1848)";
    case CommandId::kGetPositions:
      return "get positions (1910)";
    case CommandId::kGetVelocities:
      return "get velocities (1822)";
    case CommandId::kGripper:
      return "gripper (1962)";
    case CommandId::kUnknownCommand:
      return "unknown command (99)";
  }
  return "?";
}

const char* ToString(SetpointMode mode) {
  return mode == SetpointMode::kLinear ? "linear" : "sinusoidal";
}

const char* ToString(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kWrongSize:
      return "wrong size";
    case DecodeStatus::kUnknownId:
      return "unknown id";
    case DecodeStatus::kBadField:
      return "bad field";
    case DecodeStatus::kNonFinite:
      return "non-finite value";
  }
  return "?";
}

uint32_t PacketId(std::span<const uint8_t> bytes) {
  return bytes.size() < kPayloadOffset ? 0 : GetU32(bytes, 0);
}

CommandId IdOf(const Request& request) {
  struct {
    CommandId operator()(const SetpointCommand&) const { return CommandId::kSetSetpoints; }
    CommandId operator()(const PositionsQuery&) const { return CommandId::kGetPositions; }
    CommandId operator()(const VelocitiesQuery&) const { return CommandId::kGetVelocities; }
    CommandId operator()(const GripperCommand&) const { return CommandId::kGripper; }
  } visitor;
  return std::visit(visitor, request);
}

CommandId IdOf(const Reply& reply) {
  struct {
    CommandId operator()(const SetpointAck&) const { return CommandId::kSetSetpoints; }
    CommandId operator()(const PositionsReport&) const { return CommandId::kGetPositions; }
    CommandId operator()(const VelocitiesReport&) const { return CommandId::kGetVelocities; }
    CommandId operator()(const GripperAck&) const { return CommandId::kGripper; }
    CommandId operator()(const UnknownCommandReport&) const { return CommandId::kUnknownCommand; }
  } visitor;
  return std::visit(visitor, reply);
}

Packet Encode(const Request& request) {
  Packet p = WithId(IdOf(request));
  if (const auto* s = std::get_if<SetpointCommand>(&request)) {
    PutFloat(&p, kSetpointDurationSlot, s->duration_ms);
    PutFloat(&p, kSetpointModeSlot, static_cast<float>(static_cast<uint8_t>(s->mode)));
    for (int m = 0; m < kNumMotors; ++m) PutFloat(&p, kSetpointFirstJointSlot + m, s->q_deg[m]);
  } else if (const auto* g = std::get_if<GripperCommand>(&request)) {
    p[kPayloadOffset] = g->command;
  }
  return p;
}

Packet Encode(const Reply& reply) {
  Packet p = WithId(IdOf(reply));
  if (const auto* r = std::get_if<PositionsReport>(&reply)) {
    PutFloat(&p, kMotorCountSlot, static_cast<float>(kNumMotors));
    for (int m = 0; m < kNumMotors; ++m) {
      const int first = kFirstMotorSlot + m * kPositionFloatsPerMotor;
      PutFloat(&p, first, r->setpoint_deg[m]);
      PutFloat(&p, first + 1, r->position_deg[m]);
    }
  } else if (const auto* v = std::get_if<VelocitiesReport>(&reply)) {
    PutFloat(&p, kMotorCountSlot, static_cast<float>(kNumMotors));
    for (int m = 0; m < kNumMotors; ++m) {
      const int first = kFirstMotorSlot + m * kVelocityFloatsPerMotor;
      PutFloat(&p, first, v->velocity_setpoint_deg_s[m]);
      PutFloat(&p, first + 1, v->velocity_deg_s[m]);
      PutFloat(&p, first + 2, v->effort[m]);
    }
  } else if (const auto* u = std::get_if<UnknownCommandReport>(&reply)) {
    PutU32(&p, kPayloadOffset, u->unknown_id);
  }
  return p;
}

DecodeStatus DecodeRequest(std::span<const uint8_t> b, Request* out) {
  if (b.size() != kPacketSize) return DecodeStatus::kWrongSize;
  switch (static_cast<CommandId>(PacketId(b))) {
    case CommandId::kSetSetpoints: {
      SetpointCommand s;
      s.duration_ms = GetFloat(b, kSetpointDurationSlot);
      const float mode = GetFloat(b, kSetpointModeSlot);
      if (!std::isfinite(s.duration_ms) || !std::isfinite(mode)) return DecodeStatus::kNonFinite;
      if (!(s.duration_ms >= 0.0f)) return DecodeStatus::kBadField;
      if (mode == 0.0f) {
        s.mode = SetpointMode::kLinear;
      } else if (mode == 1.0f) {
        s.mode = SetpointMode::kSinusoidal;
      } else {
        return DecodeStatus::kBadField;
      }
      if (!GetMotorFloats(b, kSetpointFirstJointSlot, 1, &s.q_deg)) return DecodeStatus::kNonFinite;
      *out = s;
      return DecodeStatus::kOk;
    }
    case CommandId::kGetPositions:
      *out = PositionsQuery{};
      return DecodeStatus::kOk;
    case CommandId::kGetVelocities:
      *out = VelocitiesQuery{};
      return DecodeStatus::kOk;
    case CommandId::kGripper:
      *out = GripperCommand{b[kPayloadOffset]};
      return DecodeStatus::kOk;
    case CommandId::kUnknownCommand:
      break;
  }
  return DecodeStatus::kUnknownId;
}

DecodeStatus DecodeReply(std::span<const uint8_t> b, Reply* out) {
  if (b.size() != kPacketSize) return DecodeStatus::kWrongSize;
  switch (static_cast<CommandId>(PacketId(b))) {
    case CommandId::kSetSetpoints:
      *out = SetpointAck{};
      return DecodeStatus::kOk;
    case CommandId::kGetPositions: {
      if (const DecodeStatus s = DecodeMotorCount(b); s != DecodeStatus::kOk) return s;
      PositionsReport r;
      if (!GetMotorFloats(b, kFirstMotorSlot, kPositionFloatsPerMotor, &r.setpoint_deg) ||
          !GetMotorFloats(b, kFirstMotorSlot + 1, kPositionFloatsPerMotor, &r.position_deg)) {
        return DecodeStatus::kNonFinite;
      }
      *out = r;
      return DecodeStatus::kOk;
    }
    case CommandId::kGetVelocities: {
      if (const DecodeStatus s = DecodeMotorCount(b); s != DecodeStatus::kOk) return s;
      VelocitiesReport r;
      if (!GetMotorFloats(b, kFirstMotorSlot, kVelocityFloatsPerMotor,
                          &r.velocity_setpoint_deg_s) ||
          !GetMotorFloats(b, kFirstMotorSlot + 1, kVelocityFloatsPerMotor, &r.velocity_deg_s) ||
          !GetMotorFloats(b, kFirstMotorSlot + 2, kVelocityFloatsPerMotor, &r.effort)) {
        return DecodeStatus::kNonFinite;
      }
      *out = r;
      return DecodeStatus::kOk;
    }
    case CommandId::kGripper:
      *out = GripperAck{};
      return DecodeStatus::kOk;
    case CommandId::kUnknownCommand:
      *out = UnknownCommandReport{GetU32(b, kPayloadOffset)};
      return DecodeStatus::kOk;
  }
  return DecodeStatus::kUnknownId;
}

bool Answers(std::span<const uint8_t> reply, uint32_t request_id) {
  if (reply.size() != kPacketSize) return false;
  const uint32_t id = PacketId(reply);
  if (id == request_id) return true;
  return id == static_cast<uint32_t>(CommandId::kUnknownCommand) &&
         GetU32(reply, kPayloadOffset) == request_id;
}

Packet UnknownCommandReply(uint32_t unknown_id) {
  return Encode(Reply{UnknownCommandReport{unknown_id}});
}

}  // namespace pickplace::driver
