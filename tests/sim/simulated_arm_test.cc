// The simulated arm on its own, through its packets: the firmware's interpolation (known
// answers), the servo (settling, its limits, the lag at speed), encoder noise, what it records,
// the gripper catching, carrying and dropping a ball, and the injected faults.
#include "pickplace/sim/simulated_arm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "arm_test_support.h"
#include "pickplace/core/error.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"

namespace pickplace::sim {
namespace {

using driver::Packet;
using driver::SetpointMode;
using testing::Deg;
using testing::Robot;

Packet Setpoint(const JointVector& q, double duration_s, SetpointMode mode) {
  driver::SetpointCommand c;
  c.duration_ms = static_cast<float>(duration_s * 1e3);
  c.mode = mode;
  for (int j = 0; j < 3; ++j) c.q_deg[j] = static_cast<float>(RadToDeg(q[j]));
  return driver::Encode(driver::Request{c});
}

driver::PositionsReport Positions(SimulatedArm& arm) {
  Packet reply;
  EXPECT_TRUE(arm.Handle(driver::Encode(driver::Request{driver::PositionsQuery{}}), &reply));
  driver::Reply r;
  EXPECT_EQ(driver::DecodeReply(reply, &r), driver::DecodeStatus::kOk);
  return std::get<driver::PositionsReport>(r);
}

void Send(SimulatedArm& arm, const Packet& p) {
  Packet reply;
  ASSERT_TRUE(arm.Handle(p, &reply));
  EXPECT_EQ(driver::PacketId(reply), driver::PacketId(p));
}

SimulatedArmOptions Quiet() {
  SimulatedArmOptions o;
  o.encoder_noise_deg = 0.0;
  o.velocity_noise_deg_s = 0.0;
  return o;
}

TEST(SimulatedArmTest, TheFirmwareInterpolatesEachSetpoint) {
  for (const SetpointMode mode : {SetpointMode::kLinear, SetpointMode::kSinusoidal}) {
    SimulatedArm arm(Robot(), testing::Cell(), {}, Quiet());
    const JointVector target = Deg(40, -20, 30);
    Send(arm, Setpoint(target, 1.0, mode));
    for (const double u : {0.25, 0.5, 0.75, 1.0}) {
      arm.AdvanceTo(u);
      const double f =
          mode == SetpointMode::kLinear ? u : 0.5 * (1 - std::cos(std::numbers::pi * u));
      const driver::PositionsReport p = Positions(arm);
      for (int j = 0; j < 3; ++j) {
        EXPECT_NEAR(p.setpoint_deg[j], RadToDeg(target[j]) * f, 1e-3) << u;
      }
    }
  }
}

TEST(SimulatedArmTest, TheServoSettlesOnItsSetpointWithinItsLimits) {
  SimulatedArm arm(Robot(), testing::Cell(), {}, Quiet());
  // A step: duration 0, the firmware's setpoint jumps; the servo saturates.
  const JointVector target = Deg(60, 45, -60);
  Send(arm, Setpoint(target, 0.0, SetpointMode::kLinear));
  const double dt = arm.options().tick_s;
  JointVector previous_v = arm.velocity();
  JointVector peak_v = JointVector::Zero(), peak_a = JointVector::Zero();
  for (int i = 0; i < 3000; ++i) {
    arm.AdvanceTo(arm.time_s() + dt);
    peak_v = peak_v.cwiseMax(arm.velocity().cwiseAbs());
    peak_a = peak_a.cwiseMax(((arm.velocity() - previous_v) / dt).cwiseAbs());
    previous_v = arm.velocity();
  }
  for (int j = 0; j < 3; ++j) {
    const motion::JointSpec& spec = Robot().joint(j);
    EXPECT_LE(peak_v[j], spec.max_velocity * arm.options().velocity_limit_scale * (1 + 1e-9));
    EXPECT_GT(peak_v[j], spec.max_velocity);  // the step did push it to its own limit
    EXPECT_LE(peak_a[j], spec.max_acceleration * arm.options().acceleration_limit_scale * 1.001);
    EXPECT_NEAR(arm.position()[j], target[j], DegToRad(0.01)) << j;
  }
}

TEST(SimulatedArmTest, TheLagAtSpeedIsTheServoModels) {
  // A ramp at 30 deg/s: the steady lag is 2 zeta (1 - ff) v / w.
  SimulatedArm arm(Robot(), testing::Cell(), {}, Quiet());
  const double v = DegToRad(30.0);
  Send(arm, Setpoint(Deg(60, 0, 0), 2.0, SetpointMode::kLinear));
  arm.AdvanceTo(1.0);
  const SimulatedArmOptions& o = arm.options();
  const double w = 2 * std::numbers::pi * o.natural_frequency_hz;
  const double lag = 2 * o.damping_ratio * (1 - o.velocity_feedforward) * v / w;
  EXPECT_NEAR(arm.setpoint()[0] - arm.position()[0], lag, 0.03 * lag);
  EXPECT_NEAR(arm.velocity()[0], v, 1e-3 * v);
}

TEST(SimulatedArmTest, ReportedPositionsCarryTheEncoderNoise) {
  SimulatedArm arm(Robot(), testing::Cell(), {}, SimulatedArmOptions());
  double sum = 0, sum_sq = 0;
  constexpr int kReads = 4000;
  for (int i = 0; i < kReads; ++i) {
    const double e = Positions(arm).position_deg[1];  // the arm rests at 0
    sum += e;
    sum_sq += e * e;
  }
  const double mean = sum / kReads;
  const double sigma = std::sqrt(sum_sq / kReads - mean * mean);
  EXPECT_NEAR(sigma, arm.options().encoder_noise_deg, 0.1 * arm.options().encoder_noise_deg);
  EXPECT_NEAR(mean, 0.0, 4 * arm.options().encoder_noise_deg / std::sqrt(kReads));
}

TEST(SimulatedArmTest, ItAnswersEveryPacketAndRecordsEverySetpoint) {
  SimulatedArm arm(Robot(), testing::Cell(), {}, Quiet());
  Packet reply;
  // Unknown ids get 99 naming them; a short datagram gets nothing.
  Packet unknown{};
  unknown[0] = 0x39;
  unknown[1] = 0x07;  // 1849
  ASSERT_TRUE(arm.Handle(unknown, &reply));
  EXPECT_TRUE(driver::Answers(reply, 1849));
  EXPECT_EQ(driver::PacketId(reply), 99u);
  EXPECT_FALSE(arm.Handle(std::span<const uint8_t>(unknown.data(), 10), &reply));
  // A setpoint with a NaN is echoed and ignored.
  Packet nan = Setpoint(Deg(10, 0, 0), 1.0, SetpointMode::kLinear);
  nan[12] = nan[13] = 0xFF;
  nan[14] = 0xC0;
  nan[15] = 0x7F;  // q1 = NaN
  ASSERT_TRUE(arm.Handle(nan, &reply));
  EXPECT_EQ(driver::PacketId(reply), 1848u);
  EXPECT_EQ(arm.record().malformed, 1);
  EXPECT_TRUE(arm.record().setpoints.empty());
  // It refuses nothing: J1 at 100 deg (limit 90) is driven to, and recorded as out of limits.
  Send(arm, Setpoint(Deg(100, 0, 0), 2.0, SetpointMode::kSinusoidal));
  arm.AdvanceTo(3.0);
  EXPECT_NEAR(RadToDeg(arm.position()[0]), 100.0, 0.01);
  ASSERT_EQ(arm.record().setpoints.size(), 1u);
  EXPECT_EQ(arm.record().setpoints[0].limit_violations, 1u);
  EXPECT_EQ(arm.record().LimitViolations(), 1);
  EXPECT_EQ(arm.record().packets, 3);  // the short datagram is not a packet
  EXPECT_EQ(arm.record().unknown, 1);
  // Velocities: the setpoint's and the arm's, in deg/s.
  Send(arm, Setpoint(Deg(100, 30, 0), 1.0, SetpointMode::kLinear));
  arm.AdvanceTo(3.5);
  ASSERT_TRUE(arm.Handle(driver::Encode(driver::Request{driver::VelocitiesQuery{}}), &reply));
  driver::Reply r;
  ASSERT_EQ(driver::DecodeReply(reply, &r), driver::DecodeStatus::kOk);
  const auto& v = std::get<driver::VelocitiesReport>(r);
  EXPECT_NEAR(v.velocity_setpoint_deg_s[1], 30.0, 1e-3);
  EXPECT_NEAR(v.velocity_deg_s[1], 30.0, 0.5);
}

TEST(SimulatedArmTest, AStalledJointStopsForGood) {
  SimulatedArmOptions o = Quiet();
  o.stall_joint = 0;
  o.stall_after_s = 0.5;
  SimulatedArm arm(Robot(), testing::Cell(), {}, o);
  arm.AdvanceTo(1.0);  // the clock starts with the first setpoint
  EXPECT_FALSE(arm.stalled());
  Send(arm, Setpoint(Deg(60, 30, 0), 1.0, SetpointMode::kLinear));
  arm.AdvanceTo(1.51);
  EXPECT_TRUE(arm.stalled());
  EXPECT_NEAR(arm.record().stall_start_s, 1.5, 1.5 * arm.options().tick_s);
  const double q1 = arm.position()[0];
  EXPECT_GT(RadToDeg(q1), 20.0);
  arm.AdvanceTo(3.0);
  EXPECT_EQ(arm.position()[0], q1);
  EXPECT_NEAR(RadToDeg(arm.position()[1]), 30.0, 0.01);  // the others go on
}

TEST(SimulatedArmTest, ObstaclesBlockTheArmAndBallsDoNot) {
  // The home tool point is at (100, 0, 195): a sphere on the way of J1 turning to +45 deg.
  const Eigen::Vector3d p = motion::ToolPosition(Robot(), Deg(25, 0, 0));
  SimulatedArmOptions o = Quiet();
  o.obstacles.push_back({p, 10.0});
  // A ball floating where the tool passes turning the other way.
  const Eigen::Vector3d p_ball = motion::ToolPosition(Robot(), Deg(-25, 0, 0));
  SimulatedArm arm(Robot(), testing::Cell(), {Ball{"red", 10.0, p_ball, false}}, o);
  Send(arm, Setpoint(Deg(45, 0, 0), 1.0, SetpointMode::kSinusoidal));
  arm.AdvanceTo(2.0);
  EXPECT_LT(RadToDeg(arm.position()[0]), 25.0);  // stopped short of it
  ASSERT_EQ(arm.record().contacts.size(), 1u);
  const ContactEvent& c = arm.record().contacts[0];
  EXPECT_TRUE(c.blocking);
  EXPECT_EQ(c.object, "injected obstacle 0");
  EXPECT_LT(c.end_s, 0.0);  // still pressing against it
  // The arm's bodies never overlap it by more than the touch tolerance.
  const motion::ArmCollisionModel model(ContactModel(Robot()));
  const motion::PosedArm posed = model.Pose(arm.position());
  for (const motion::ArmBody b :
       {motion::ArmBody::kUpperArm, motion::ArmBody::kForearm, motion::ArmBody::kGripper}) {
    EXPECT_GT(motion::ShapeGap(posed.Body(b), motion::Sphere{p, 10.0}), -1e-3);
  }
  // Through the ball: recorded, not blocked (the housing's sides graze it; the tool point
  // passes 1 mm from it between them).
  Send(arm, Setpoint(Deg(-80, 0, 0), 2.0, SetpointMode::kSinusoidal));
  arm.AdvanceTo(5.0);
  EXPECT_NEAR(RadToDeg(arm.position()[0]), -80.0, 0.01);
  ASSERT_GE(arm.record().contacts.size(), 2u);
  for (size_t i = 1; i < arm.record().contacts.size(); ++i) {
    const ContactEvent& b = arm.record().contacts[i];
    EXPECT_FALSE(b.blocking);
    EXPECT_EQ(b.object, "ball 0 (red)");
    EXPECT_GT(b.end_s, b.start_s);
  }
  EXPECT_EQ(arm.record().Collisions(), 1);
}

TEST(SimulatedArmTest, TheGripperCatchesCarriesAndDropsABall) {
  // The tool over the board; a ball right there.
  const cell::WorkCell& cell = testing::Cell();
  const JointVector q_over = Deg(-10, 55, 10);
  SimulatedArmOptions o = Quiet();
  o.initial_q = q_over;
  const Eigen::Vector3d tool = motion::ToolPosition(Robot(), q_over);
  const Eigen::Vector3d p_ball = tool + Eigen::Vector3d(2.0, -1.0, 0.5);  // within capture
  const Eigen::Vector3d p_far = tool + Eigen::Vector3d(30.0, 0.0, 0.0);
  SimulatedArm arm(Robot(), cell,
                   {Ball{"red", 10.0, p_ball, false}, Ball{"blue", 10.0, p_far, false}}, o);
  const motion::GripperSpec& g = Robot().gripper();
  Send(arm, driver::Encode(
                driver::Request{driver::GripperCommand{static_cast<uint8_t>(g.closed_command)}}));
  // Jaws 40 mm open close on a 20 mm ball halfway through the 0.5 s stroke.
  arm.AdvanceTo(0.2);
  EXPECT_EQ(arm.held_ball(), -1);
  arm.AdvanceTo(0.3);
  ASSERT_EQ(arm.held_ball(), 0);
  EXPECT_NEAR(arm.record().balls[0].t_s, 0.25, 0.002);
  arm.AdvanceTo(1.0);
  EXPECT_NEAR(arm.gripper_opening(), 0.5, 1e-9);  // resting on the ball
  // Carried rigidly in the tool frame, where the jaws caught it: to above the red bin.
  const Eigen::Vector3d in_tool =
      motion::ForwardKinematics(Robot(), q_over)[motion::kToolFrame].inverse() * p_ball;
  const cell::Bin& bin = *cell.FindBin("red");
  const motion::IkSummary ik = motion::SolveIk(Robot(), cell::BinDropPoint(cell, bin, 10.0, 20.0));
  ASSERT_NE(ik.Best(), nullptr);
  Send(arm, Setpoint(ik.Best()->q, 2.0, SetpointMode::kSinusoidal));
  arm.AdvanceTo(3.5);
  EXPECT_LT((arm.balls()[0].p_base -
             motion::ForwardKinematics(Robot(), arm.position())[motion::kToolFrame] * in_tool)
                .norm(),
            1e-9);
  EXPECT_EQ(arm.balls()[1].p_base, p_far);
  // Opening drops it into the bin.
  Send(arm, driver::Encode(
                driver::Request{driver::GripperCommand{static_cast<uint8_t>(g.open_command)}}));
  arm.AdvanceTo(3.6);
  EXPECT_EQ(arm.held_ball(), -1);
  ASSERT_EQ(arm.record().balls.size(), 2u);
  EXPECT_EQ(arm.record().balls[1].where, "bin red");
  EXPECT_FALSE(arm.balls()[0].in_gripper);
  EXPECT_NEAR(arm.balls()[0].p_base.z(), cell.table_z_mm + bin.wall_mm + 10.0, 1e-9);
  // Closing on nothing catches nothing.
  Send(arm, driver::Encode(
                driver::Request{driver::GripperCommand{static_cast<uint8_t>(g.closed_command)}}));
  arm.AdvanceTo(4.5);
  EXPECT_EQ(arm.held_ball(), -1);
  EXPECT_EQ(arm.gripper_opening(), 0.0);
  EXPECT_EQ(arm.record().gripper.size(), 3u);
  EXPECT_EQ(arm.record().Collisions(), 0);
}

TEST(SimulatedArmTest, TheSceneShowsTheArmAndTheBalls) {
  SimulatedArmOptions o = Quiet();
  o.initial_q = Deg(10, 20, 30);
  SimulatedArm arm(Robot(), testing::Cell(), {Ball{"red", 10.0, Eigen::Vector3d(50, 0, 10), false}},
                   o);
  Scene scene(testing::Cell());
  arm.PoseScene(&scene);
  ASSERT_TRUE(scene.joint_angles.has_value());
  EXPECT_EQ(*scene.joint_angles, o.initial_q);
  ASSERT_TRUE(scene.arm.has_value());
  EXPECT_LT((scene.arm->frames[motion::kToolFrame].translation() -
             motion::ToolPosition(Robot(), o.initial_q))
                .norm(),
            1e-9);
  ASSERT_EQ(scene.balls.size(), 1u);
}

TEST(SimulatedArmTest, InvalidOptionsThrow) {
  SimulatedArmOptions o;
  o.stall_joint = 3;
  EXPECT_THROW(SimulatedArm(Robot(), testing::Cell(), {}, o), Error);
  o = SimulatedArmOptions();
  o.natural_frequency_hz = 500.0;  // unstable at 1 kHz
  EXPECT_THROW(SimulatedArm(Robot(), testing::Cell(), {}, o), Error);
  o = SimulatedArmOptions();
  o.obstacles.push_back({Eigen::Vector3d::Zero(), 0.0});
  EXPECT_THROW(SimulatedArm(Robot(), testing::Cell(), {}, o), Error);
}

}  // namespace
}  // namespace pickplace::sim
