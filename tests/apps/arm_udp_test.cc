// End to end over UDP, as a person would run it: the test starts `pickplace armsim` on a free
// loopback port (with the faults to inject), drives it with the ArmDriver in this process, stops
// it and reads its record. The timing goals (a stall caught, a collision stopped within 100 ms)
// are checked on the simulated arm's own time stamps; real time, so the waits are generous.
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "pickplace/cell/work_cell.h"
#include "pickplace/core/units.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/driver/udp_transport.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/motion_plan.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/motion/trajectory_generation.h"

extern char** environ;

namespace pickplace {
namespace {

namespace fs = std::filesystem;
using driver::ExecutionStatus;
using driver::FaultKind;
using motion::JointVector;

constexpr double kRmsGoalDeg = 0.5;
constexpr double kDetectionGoalS = 0.1;
// How long armsim may take to start listening, and to write its record once told to stop [s].
constexpr double kStartTimeoutS = 20.0;
constexpr double kStopTimeoutS = 20.0;

const motion::RobotModel& Robot() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}
const cell::WorkCell& Cell() {
  static const cell::WorkCell cell = cell::LoadWorkCell("");
  return cell;
}
const motion::CollisionChecker& Checker() {
  static const motion::CollisionChecker checker(Robot(), motion::MakeCollisionWorld(Cell()));
  return checker;
}

JointVector Deg(double a, double b, double c) {
  return JointVector(DegToRad(a), DegToRad(b), DegToRad(c));
}

// `pickplace armsim` in a child process, in a temporary folder of its own.
class Armsim {
 public:
  explicit Armsim(const std::vector<std::string>& faults) {
    char pattern[] = "/tmp/pickplace_armsim_XXXXXX";
    dir_ = mkdtemp(pattern);
    std::vector<std::string> args = {PICKPLACE_BINARY, "armsim",
                                     "--listen",       "127.0.0.1:0",
                                     "--port-file",    (dir_ / "port").string(),
                                     "--record",       (dir_ / "record.json").string()};
    args.insert(args.end(), faults.begin(), faults.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string log = (dir_ / "armsim.log").string();
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    spawned_ = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) == 0;
    posix_spawn_file_actions_destroy(&actions);
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(kStartTimeoutS);
    while (spawned_ && port_ == 0 && std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(dir_ / "port");
      if (!(in >> port_)) port_ = 0;
      if (port_ == 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~Armsim() {
    if (running()) Stop();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  bool running() const { return spawned_ && pid_ > 0; }
  int port() const { return port_; }

  // Stops the server (SIGTERM) and returns its record.
  nlohmann::json Stop() {
    kill(pid_, SIGTERM);
    int status = 0;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(kStopTimeoutS);
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << Log();
    std::ifstream in(dir_ / "record.json");
    nlohmann::json record;
    if (in) in >> record;
    EXPECT_TRUE(record.is_object()) << Log();
    return record;
  }
  std::string Log() const {
    std::ifstream in(dir_ / "armsim.log");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  fs::path dir_;
  pid_t pid_ = -1;
  bool spawned_ = false;
  int port_ = 0;
};

// Planned from home to a tool position over the board: OMPL and smoothing, timed, certified.
motion::JointTrajectory Planned() {
  auto checker = std::make_shared<motion::CollisionChecker>(Checker());
  std::unique_ptr<motion::Planner> planner = motion::MakePlanner(motion::PlannerKind::kBoth);
  planner->Setup(checker);
  const motion::PositionGoals goals =
      motion::GoalsForPosition(Robot(), Eigen::Vector3d(120, 40, 20), JointVector::Zero());
  motion::PlanningRequest request;
  request.start = JointVector::Zero();
  request.goals = goals.goals;
  const motion::MotionSummary m = motion::PlanMotion(
      *planner, *checker, request, motion::TrajectoryOptions(), motion::Deadline(1.0));
  EXPECT_TRUE(m.ok()) << m.message;
  return m.trajectory;
}

// Over the board and back out, every joint moving (2.6 s at the limits).
motion::JointTrajectory Sweep() {
  const motion::TrajectorySummary r = motion::MakeTrajectory(
      Robot(), {Deg(0, 0, 0), Deg(-50, 40, -30), Deg(-20, 60, 20), Deg(30, 20, -10)},
      motion::TrajectoryOptions());
  EXPECT_TRUE(r.ok()) << r.message;
  return r.trajectory;
}

// The first hold (a setpoint of duration 0) the arm received at or after t_s [s], or -1.
double HoldTime(const nlohmann::json& record, double t_s) {
  for (const nlohmann::json& e : record["setpoints"]) {
    if (e["t_s"].get<double>() >= t_s && e["duration_ms"].get<double>() == 0.0) {
      return e["t_s"].get<double>();
    }
  }
  return -1.0;
}

void ExpectNothingOutOfLimits(const nlohmann::json& record) {
  EXPECT_EQ(record["limit_violations"], 0);
  for (const nlohmann::json& e : record["setpoints"]) {
    for (int j = 0; j < 3; ++j) {
      const double q = DegToRad(e["q_deg"][j].get<double>());
      EXPECT_GE(q, Robot().joint(j).min - 1e-6) << e.dump();
      EXPECT_LE(q, Robot().joint(j).max + 1e-6) << e.dump();
    }
  }
}

TEST(ArmUdpTest, APlannedTrajectoryIsFollowedWithinHalfADegreeRms) {
  Armsim armsim({});
  ASSERT_GT(armsim.port(), 0) << armsim.Log();
  driver::UdpTransport udp("127.0.0.1", armsim.port());
  driver::ArmDriver arm(udp, Robot());
  // Refused before anything is sent: J3 past its limit.
  EXPECT_EQ(arm.MoveTo(Deg(0, 0, 80), Checker()).refusal, driver::Refusal::kOutsideLimits);
  const motion::JointTrajectory trajectory = Planned();
  const driver::ExecutionSummary s = arm.Execute(trajectory, Checker());
  const nlohmann::json record = armsim.Stop();
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  std::printf("[ figures  ] over UDP at %.0f Hz: %s\n", arm.options().control_rate_hz,
              s.BriefReport().c_str());
  for (int j = 0; j < 3; ++j) {
    EXPECT_LT(RadToDeg(s.rms_error[j]), kRmsGoalDeg) << "joint " << j;
    RecordProperty("rms_error_deg_J" + std::to_string(j + 1),
                   std::to_string(RadToDeg(s.rms_error[j])));
  }
  EXPECT_LT((s.final_position - trajectory.End()).cwiseAbs().maxCoeff(), DegToRad(0.5));
  // The arm received every setpoint the driver sent (no faults injected), none out of limits.
  EXPECT_EQ(static_cast<int>(record["setpoints"].size()), s.setpoints_sent);
  ExpectNothingOutOfLimits(record);
  EXPECT_EQ(record["collisions"], 0);
}

TEST(ArmUdpTest, WithFivePercentLostTheDriverCompletesOrFaultsCleanly) {
  Armsim armsim({"--drop", "0.05", "--seed", "7"});
  ASSERT_GT(armsim.port(), 0) << armsim.Log();
  driver::UdpTransport udp("127.0.0.1", armsim.port());
  driver::ArmDriver arm(udp, Robot());
  const driver::ExecutionSummary s = arm.Execute(Planned(), Checker());
  const nlohmann::json record = armsim.Stop();
  std::printf("[ figures  ] over UDP, 5 %% lost: %s\n", s.BriefReport().c_str());
  EXPECT_GT(record["server"]["dropped"].get<int>(), 0);
  if (s.ok()) {
    for (int j = 0; j < 3; ++j) EXPECT_LT(RadToDeg(s.rms_error[j]), kRmsGoalDeg) << "joint " << j;
    EXPECT_GT(s.replies_missed, 0);
  } else {
    EXPECT_EQ(s.status, ExecutionStatus::kFaulted) << s.BriefReport();
    EXPECT_NE(s.fault.kind, FaultKind::kNone);
    EXPECT_FALSE(s.message.empty());
  }
  EXPECT_LE(static_cast<int>(record["setpoints"].size()), s.setpoints_sent);
  ExpectNothingOutOfLimits(record);
  EXPECT_EQ(record["collisions"], 0);
}

TEST(ArmUdpTest, AStalledJointIsCaughtWithin100Ms) {
  Armsim armsim({"--stall-joint", "2", "--stall-after-s", "1.0"});
  ASSERT_GT(armsim.port(), 0) << armsim.Log();
  driver::UdpTransport udp("127.0.0.1", armsim.port());
  driver::ArmDriver arm(udp, Robot());
  const driver::ExecutionSummary s = arm.Execute(Sweep(), Checker());
  const nlohmann::json record = armsim.Stop();
  ASSERT_EQ(s.status, ExecutionStatus::kFaulted) << s.BriefReport();
  EXPECT_TRUE(s.fault.kind == FaultKind::kStall || s.fault.kind == FaultKind::kPathTolerance)
      << s.message;
  EXPECT_EQ(s.fault.joint, 1) << s.message;
  ASSERT_TRUE(record["stall_start_s"].is_number());
  const double stall = record["stall_start_s"].get<double>();
  const double hold = HoldTime(record, stall);
  ASSERT_GT(hold, 0.0) << "no hold after the stall";
  std::printf("[ figures  ] stall of J2 at %.3f s, hold received %.1f ms later: %s\n", stall,
              (hold - stall) * 1e3, s.message.c_str());
  EXPECT_LT(hold - stall, kDetectionGoalS);
  ExpectNothingOutOfLimits(record);
}

TEST(ArmUdpTest, ACollisionWithAnUnknownObstacleStopsTheArmWithin100Ms) {
  const motion::JointTrajectory sweep = Sweep();
  const Eigen::Vector3d p = motion::ToolPosition(Robot(), sweep.Position(0.5 * sweep.duration()));
  Armsim armsim({"--obstacle", fmt::format("{},{},{},15", p.x(), p.y(), p.z())});
  ASSERT_GT(armsim.port(), 0) << armsim.Log();
  driver::UdpTransport udp("127.0.0.1", armsim.port());
  driver::ArmDriver arm(udp, Robot());
  const driver::ExecutionSummary s = arm.Execute(sweep, Checker());
  const nlohmann::json record = armsim.Stop();
  ASSERT_EQ(s.status, ExecutionStatus::kFaulted) << s.BriefReport();
  ASSERT_GE(record["collisions"].get<int>(), 1);
  const nlohmann::json& hit = record["contacts"][0];
  EXPECT_EQ(hit["object"], "injected obstacle 0");
  EXPECT_TRUE(hit["blocking"].get<bool>());
  const double start = hit["start_s"].get<double>();
  const double hold = HoldTime(record, start);
  ASSERT_GT(hold, 0.0) << "no hold after the contact";
  std::printf("[ figures  ] contact at %.3f s, hold received %.1f ms later: %s\n", start,
              (hold - start) * 1e3, s.message.c_str());
  EXPECT_LT(hold - start, kDetectionGoalS);
  EXPECT_GT(hit["min_distance_mm"].get<double>(), -0.5);  // it was never pushed into the body
  ExpectNothingOutOfLimits(record);
}

}  // namespace
}  // namespace pickplace
