// The driver's safety checks and monitoring against scripted devices on a manual clock: refusals
// send no setpoint, streamed setpoints respect the limits they were checked against, and link
// faults (silence, an unknown command) and stop requests end in a typed reason and a hold. The
// driver against the simulated arm's dynamics is tested in tests/sim/arm_execution_test.cc.
#include "pickplace/driver/arm_driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fake_transport.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/trajectory_generation.h"

namespace pickplace::driver {
namespace {

using motion::JointTrajectory;
using testing::FakeTransport;

JointVector Deg(double a, double b, double c) {
  return JointVector(DegToRad(a), DegToRad(b), DegToRad(c));
}

// An ideal arm: it is exactly where the firmware's interpolation of its last setpoint is.
struct IdealArm {
  JointVector from = JointVector::Zero();
  JointVector to = JointVector::Zero();
  double t0 = 0.0;
  double duration = 0.0;
  SetpointMode mode = SetpointMode::kLinear;
  Clock* clock = nullptr;
  bool answer = true;             // false: silent from now on
  bool reject_setpoints = false;  // answer 99 to 1848

  JointVector Now() const {
    const double t = clock->NowS();
    if (duration <= 0.0 || t >= t0 + duration) return to;
    const double u = (t - t0) / duration;
    const double f = mode == SetpointMode::kLinear ? u : 0.5 * (1 - std::cos(std::numbers::pi * u));
    return from + (to - from) * f;
  }
  void Place(const JointVector& q) { from = to = q; }

  std::optional<Packet> Respond(const Packet& request) {
    if (!answer) return std::nullopt;
    Request r;
    if (DecodeRequest(request, &r) != DecodeStatus::kOk)
      return UnknownCommandReply(PacketId(request));
    if (const auto* s = std::get_if<SetpointCommand>(&r)) {
      if (reject_setpoints) return UnknownCommandReply(PacketId(request));
      from = Now();
      for (int j = 0; j < kNumJoints; ++j) to[j] = DegToRad(static_cast<double>(s->q_deg[j]));
      t0 = clock->NowS();
      duration = s->duration_ms * 1e-3;
      mode = s->mode;
      return Encode(Reply{SetpointAck{}});
    }
    if (std::holds_alternative<PositionsQuery>(r)) {
      PositionsReport p;
      const JointVector q = Now();
      for (int j = 0; j < kNumJoints; ++j) {
        p.setpoint_deg[j] = p.position_deg[j] = static_cast<float>(RadToDeg(q[j]));
      }
      return Encode(Reply{p});
    }
    if (std::holds_alternative<GripperCommand>(r)) return Encode(Reply{GripperAck{}});
    return Encode(Reply{VelocitiesReport{}});
  }
};

std::vector<SetpointCommand> SentSetpoints(const FakeTransport& link) {
  std::vector<SetpointCommand> out;
  for (const Packet& p : link.sent) {
    Request r;
    if (DecodeRequest(p, &r) == DecodeStatus::kOk) {
      if (const auto* s = std::get_if<SetpointCommand>(&r)) out.push_back(*s);
    }
  }
  return out;
}

// A straight-line segment from a to b over `duration` seconds (constant velocity).
JointTrajectory Linear(const JointVector& a, const JointVector& b, double duration) {
  motion::TrajectorySegment s;
  s.duration = duration;
  for (int j = 0; j < kNumJoints; ++j) {
    s.c[j][0] = a[j];
    s.c[j][1] = (b[j] - a[j]) / duration;
  }
  return JointTrajectory({s});
}

class ArmDriverTest : public ::testing::Test {
 protected:
  ArmDriverTest()
      : model_(motion::RobotModel::Load()),
        link_([this](const Packet& p) { return arm_.Respond(p); }),
        checker_(model_, World()) {
    arm_.clock = &link_.clock();
  }

  static motion::CollisionWorld World() {
    motion::CollisionWorld world;
    world.Add("table", motion::ObjectKind::kTable,
              motion::HalfSpace{Eigen::Vector3d::UnitZ(), -6.0});
    // A post in front of the arm at the height of its home tool point.
    Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
    at.translation() = Eigen::Vector3d(0.0, 100.0, 195.0);
    world.Add("post", motion::ObjectKind::kObstacle,
              motion::Box{at, Eigen::Vector3d(15.0, 15.0, 15.0)});
    return world;
  }

  JointTrajectory Planned(const std::vector<JointVector>& waypoints) {
    const motion::TrajectorySummary r =
        motion::MakeTrajectory(model_, waypoints, motion::TrajectoryOptions());
    EXPECT_TRUE(r.ok()) << r.message;
    return r.trajectory;
  }

  motion::RobotModel model_;
  IdealArm arm_;
  FakeTransport link_;
  motion::CollisionChecker checker_;
};

TEST_F(ArmDriverTest, RefusalsSendNoSetpoint) {
  ArmDriver driver(link_, model_);
  struct Case {
    const char* what;
    JointTrajectory trajectory;
    Refusal expected;
  };
  const std::vector<Case> cases = {
      {"past J1's +90 deg", Linear(Deg(80, 0, 0), Deg(100, 0, 0), 1.0), Refusal::kOutsideLimits},
      {"120 deg/s", Linear(Deg(0, 0, 0), Deg(0, 60, 0), 0.5), Refusal::kOverVelocity},
      {"through the post", Planned({Deg(0, 0, 0), Deg(90, 0, 0)}), Refusal::kNotCertified},
      {"empty", JointTrajectory(), Refusal::kInvalidInput},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    link_.sent.clear();
    const ExecutionSummary s = driver.Execute(c.trajectory, checker_);
    EXPECT_EQ(s.status, ExecutionStatus::kRefused);
    EXPECT_EQ(s.refusal, c.expected) << s.message;
    EXPECT_FALSE(s.message.empty());
    EXPECT_TRUE(SentSetpoints(link_).empty());
  }
  // A cubic that stops in 0.1 s from 60 deg/s: 1200 deg/s^2.
  motion::TrajectorySegment hard;
  hard.duration = 0.1;
  hard.c[1][1] = DegToRad(60.0);
  hard.c[1][2] = -DegToRad(600.0);  // qd = 60 - 1200 t [deg/s]
  link_.sent.clear();
  const ExecutionSummary s = driver.Execute(JointTrajectory({hard}), checker_);
  EXPECT_EQ(s.refusal, Refusal::kOverAcceleration) << s.message;
  EXPECT_TRUE(SentSetpoints(link_).empty());
}

TEST_F(ArmDriverTest, ATrajectoryMustStartWhereTheArmIs) {
  arm_.Place(Deg(10, 0, 0));
  ArmDriver driver(link_, model_);
  const ExecutionSummary s = driver.Execute(Planned({Deg(0, 0, 0), Deg(-30, 20, 0)}), checker_);
  EXPECT_EQ(s.refusal, Refusal::kStartMismatch) << s.message;
  EXPECT_TRUE(SentSetpoints(link_).empty());
  EXPECT_NE(s.message.find("10.00"), std::string::npos) << s.message;
}

TEST_F(ArmDriverTest, StreamedSetpointsStayWithinTheLimitsTheyWereCheckedAgainst) {
  ArmDriver driver(link_, model_);
  const JointTrajectory trajectory = Planned({Deg(0, 0, 0), Deg(-60, 40, -30), Deg(-80, 10, 20)});
  ExecutionLog log;
  const ExecutionSummary s = driver.Execute(trajectory, checker_, &log);
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  const std::vector<SetpointCommand> sent = SentSetpoints(link_);
  ASSERT_GT(sent.size(), trajectory.duration() * driver.options().control_rate_hz * 0.9);
  EXPECT_EQ(s.setpoints_sent, static_cast<int>(sent.size()));
  JointVector previous = trajectory.Start();
  for (const SetpointCommand& c : sent) {
    EXPECT_EQ(c.mode, SetpointMode::kLinear);
    for (int j = 0; j < kNumJoints; ++j) {
      const double q = DegToRad(static_cast<double>(c.q_deg[j]));
      EXPECT_GE(q, model_.joint(j).min - 1e-6);
      EXPECT_LE(q, model_.joint(j).max + 1e-6);
      const double allowed = model_.joint(j).max_velocity * c.duration_ms * 1e-3 + 1e-5;
      EXPECT_LE(std::abs(q - previous[j]), allowed) << "joint " << j;
      previous[j] = q;
    }
  }
  // The last setpoint is the goal; the ideal arm is there.
  EXPECT_LT((previous - trajectory.End()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((arm_.Now() - trajectory.End()).cwiseAbs().maxCoeff(), 1e-5);
  // The log holds every monitored cycle.
  EXPECT_EQ(static_cast<int>(log.samples.size()), s.samples);
  // The ideal arm's interpolation of setpoints sent one period ahead is the trajectory up to
  // the chords' sag and float rounding.
  for (int j = 0; j < kNumJoints; ++j) EXPECT_LT(s.max_error[j], DegToRad(0.01)) << "joint " << j;
}

TEST_F(ArmDriverTest, SilenceTripsTheWatchdogAndTheStopIsAttempted) {
  int queries = 0;
  FakeTransport silent([&](const Packet& p) -> std::optional<Packet> {
    if (PacketId(p) == 1910 && ++queries > 10) arm_.answer = false;
    return arm_.Respond(p);
  });
  arm_.clock = &silent.clock();
  ArmDriver d(silent, model_);
  const ExecutionSummary s = d.Execute(Planned({Deg(0, 0, 0), Deg(-60, 40, -30)}), checker_);
  EXPECT_EQ(s.status, ExecutionStatus::kFaulted);
  EXPECT_EQ(s.fault.kind, FaultKind::kWatchdog) << s.message;
  EXPECT_GT(s.fault.value, d.options().monitor.watchdog_s);
  EXPECT_LT(s.fault.value, d.options().monitor.watchdog_s + 2.0 / d.options().control_rate_hz +
                               d.options().reply_timeout_s);
  EXPECT_FALSE(s.held);
  // The hold was tried stop_attempts times: setpoints of duration 0.
  const std::vector<SetpointCommand> sent = SentSetpoints(silent);
  ASSERT_GE(sent.size(), static_cast<size_t>(d.options().stop_attempts));
  for (size_t i = sent.size() - d.options().stop_attempts; i < sent.size(); ++i) {
    EXPECT_EQ(sent[i].duration_ms, 0.0f);
  }
}

TEST_F(ArmDriverTest, AnUnknownCommandIsAFault) {
  arm_.reject_setpoints = true;
  ArmDriver driver(link_, model_);
  const ExecutionSummary s = driver.Execute(Planned({Deg(0, 0, 0), Deg(-60, 40, -30)}), checker_);
  EXPECT_EQ(s.fault.kind, FaultKind::kRejected) << s.message;
  EXPECT_NE(s.message.find("1848"), std::string::npos);
}

TEST_F(ArmDriverTest, AStopRequestHoldsWhereTheArmIs) {
  int queries = 0;
  ArmDriver* driver_ptr = nullptr;
  FakeTransport link([&](const Packet& p) -> std::optional<Packet> {
    if (PacketId(p) == 1910 && ++queries == 50) driver_ptr->RequestStop();
    return arm_.Respond(p);
  });
  arm_.clock = &link.clock();
  ArmDriver driver(link, model_);
  driver_ptr = &driver;
  const ExecutionSummary s = driver.Execute(Planned({Deg(0, 0, 0), Deg(-60, 40, -30)}), checker_);
  EXPECT_EQ(s.status, ExecutionStatus::kStopped);
  EXPECT_TRUE(s.held);
  const std::vector<SetpointCommand> sent = SentSetpoints(link);
  ASSERT_FALSE(sent.empty());
  EXPECT_EQ(sent.back().duration_ms, 0.0f);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(DegToRad(static_cast<double>(sent.back().q_deg[j])), s.hold_position[j], 1e-6);
  }
  // Stopped at the 50th cycle (49 periods in), not run to the end.
  EXPECT_NEAR(s.elapsed_s, 49.0 / driver.options().control_rate_hz, 1e-6);
}

TEST_F(ArmDriverTest, MovesAreCheckedLikeTrajectories) {
  ArmDriver driver(link_, model_);
  MoveOptions fast;
  fast.duration_s = 0.2;  // 40 deg in 0.2 s, sinusoidal: 314 deg/s
  struct Case {
    const char* what;
    JointVector q;
    MoveOptions move;
    Refusal expected;
  };
  const std::vector<Case> cases = {
      {"J3 at 70 deg", Deg(0, 0, 70), MoveOptions(), Refusal::kOutsideLimits},
      {"too fast", Deg(0, 40, 0), fast, Refusal::kOverVelocity},
      {"through the post", Deg(90, 0, 0), MoveOptions(), Refusal::kNotCertified},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    link_.sent.clear();
    const ExecutionSummary s = driver.MoveTo(c.q, checker_, c.move);
    EXPECT_EQ(s.refusal, c.expected) << s.message;
    EXPECT_TRUE(SentSetpoints(link_).empty());
  }
  link_.sent.clear();
  const ExecutionSummary s = driver.MoveTo(Deg(-30, 20, 10), checker_);
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  const std::vector<SetpointCommand> sent = SentSetpoints(link_);
  ASSERT_EQ(sent.size(), 1u);  // one setpoint; the firmware interpolates
  EXPECT_EQ(sent[0].mode, SetpointMode::kSinusoidal);
  // 30 deg at half of 90 deg/s, sinusoidal: pi/2 * 30 / 45 = 1.047 s.
  EXPECT_NEAR(sent[0].duration_ms, 1e3 * std::numbers::pi / 2 * 30.0 / 45.0, 0.5);
}

TEST_F(ArmDriverTest, GripperBytesOutsideTheRangeAreRefused) {
  ArmDriver driver(link_, model_);
  const ExecutionSummary s = driver.SetGripper(200, 0.1);
  EXPECT_EQ(s.refusal, Refusal::kGripperRange);
  EXPECT_TRUE(link_.sent.empty());
  const ExecutionSummary closed = driver.CloseGripper();
  ASSERT_TRUE(closed.ok()) << closed.BriefReport();
  EXPECT_GE(closed.elapsed_s, driver.options().gripper_close_s);
  int gripper_packets = 0;
  for (const Packet& p : link_.sent) {
    if (PacketId(p) == 1962) {
      ++gripper_packets;
      EXPECT_EQ(p[4], model_.gripper().closed_command);
    }
  }
  EXPECT_EQ(gripper_packets, 1);
}

TEST_F(ArmDriverTest, InvalidOptionsThrow) {
  DriverOptions o;
  o.control_rate_hz = 0.0;
  EXPECT_THROW(ArmDriver(link_, model_, o), Error);
  o = DriverOptions();
  o.monitor.stall_window_s = 10.0;  // more cycles than stall detection keeps
  EXPECT_THROW(ArmDriver(link_, model_, o), Error);
}

}  // namespace
}  // namespace pickplace::driver
