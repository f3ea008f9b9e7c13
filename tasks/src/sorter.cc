#include "pickplace/tasks/sorter.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "pickplace/calib/localization.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/tasks/run_program.h"
#include "pickplace/vision/board_region.h"

namespace pickplace::tasks {
namespace {

using Eigen::Vector3d;
using motion::JointVector;

constexpr const char* kUnknownColorName = "unknown";
// The deepest the arm may press into a ball on the board [mm] (SortOptions::ball_clearance_mm).
constexpr double kMaxBallPushMm = 5.0;

// A ball seen in one photo, on the board.
struct Seen {
  std::string color;
  Vector3d p_base = Vector3d::Zero();
  double radius_mm = 0.0;
  int match = -1;  // the ball record it was matched to
};

// Where the arm's tool is at q, for ordering [mm].
Vector3d Tool(const motion::RobotModel& model, const JointVector& q) {
  return motion::ToolPosition(model, q);
}

// Runs a program through the driver and books its times into the summary.
bool RunAndBook(const motion::MotionProgram& program, driver::ArmDriver& arm,
                motion::CollisionChecker& checker, SortSummary* summary, std::string* why) {
  const ProgramRun run = RunProgram(program, arm, checker);
  summary->motion_time_s += run.motion_s;
  summary->bound_time_s += run.bound_s;
  if (!run.ok) *why = run.message;
  return run.ok;
}

}  // namespace

bool SortOptions::IsValid(std::string* why) const {
  const auto fail = [&](std::string m) {
    if (why) *why = "SortOptions::" + m;
    return false;
  };
  if (max_attempts < 1) return fail(fmt::format("max_attempts must be >= 1, got {}", max_attempts));
  if (!(same_place_mm > 0.0 && moved_mm >= same_place_mm && std::isfinite(moved_mm))) {
    return fail(
        fmt::format("need 0 < same_place_mm <= moved_mm, got {} and {}", same_place_mm, moved_mm));
  }
  if (max_photos < 1) return fail(fmt::format("max_photos must be >= 1, got {}", max_photos));
  if (!(drop_height_mm >= 0.0 && std::isfinite(drop_height_mm))) {
    return fail(fmt::format("drop_height_mm must be >= 0, got {}", drop_height_mm));
  }
  if (!(ball_clearance_mm >= -kMaxBallPushMm && std::isfinite(ball_clearance_mm))) {
    return fail(
        fmt::format("ball_clearance_mm must be >= -{} (a push deeper than that moves a "
                    "ball too far), got {}",
                    kMaxBallPushMm, ball_clearance_mm));
  }
  std::string inner;
  if (!pick_place.IsValid(&inner)) return fail("pick_place: " + inner);
  return true;
}

const char* ToString(BallOutcome outcome) {
  switch (outcome) {
    case BallOutcome::kPending:
      return "pending";
    case BallOutcome::kSorted:
      return "sorted";
    case BallOutcome::kSkipped:
      return "skipped";
    case BallOutcome::kFailed:
      return "failed";
  }
  return "?";
}

const char* ToString(SortTermination termination) {
  switch (termination) {
    case SortTermination::kBoardEmpty:
      return "board empty";
    case SortTermination::kDriverFault:
      return "driver fault";
    case SortTermination::kCameraFault:
      return "camera fault";
    case SortTermination::kPhotoLimit:
      return "photo limit";
  }
  return "?";
}

std::string SortSummary::BriefReport() const {
  std::string out =
      fmt::format("{}: {} of {} balls sorted", ToString(termination), sorted, balls.size());
  if (skipped > 0) out += fmt::format(", {} skipped", skipped);
  if (failed > 0) out += fmt::format(", {} failed", failed);
  out += fmt::format("; {} photos; arm time {:.1f} s ({:.1f} balls/min", photos, arm_time_s,
                     BallsPerMinute());
  if (motion_time_s > 0.0 && bound_time_s > 0.0) {
    out += fmt::format(", motion at {:.0f} % of the limits' bound",
                       100.0 * bound_time_s / motion_time_s);
  }
  out += fmt::format("); wall {:.2f} s", wall_time_s);
  if (!message.empty()) out += ": " + message;
  return out;
}

Sorter::Sorter(cell::WorkCell cell, motion::RobotModel model, vision::ColorClasses colors,
               SortOptions options)
    : cell_(std::move(cell)),
      model_(std::move(model)),
      colors_(std::move(colors)),
      options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
}

Sorter::~Sorter() = default;

void Sorter::CheckSetup() const {
  for (const vision::ColorClass& c : colors_.classes()) {
    if (cell_.FindBin(c.name) == nullptr) {
      throw Error(fmt::format("colour '{}' has no bin in the work cell (bins: {})", c.name, [&] {
        std::string names;
        for (const cell::Bin& b : cell_.bins) names += (names.empty() ? "" : ", ") + b.color;
        return names.empty() ? std::string("none") : names;
      }()));
    }
  }
  double largest = cell_.default_ball_radius_mm;
  for (const auto& [color, r] : cell_.ball_radius_mm) largest = std::max(largest, r);
  motion::CollisionChecker checker(model_, motion::MakeCollisionWorld(cell_));
  checker.set_grasp(motion::GraspState{-1, largest});
  for (const cell::Bin& bin : cell_.bins) {
    const Vector3d drop = cell::BinDropPoint(cell_, bin, largest, options_.drop_height_mm);
    const Vector3d above = drop + Vector3d(0, 0, options_.pick_place.approach_height_mm);
    bool ok = false;
    std::string reason = "no joint angles put the tool there";
    for (const Vector3d& p : {above, drop}) {
      const motion::IkSummary ik = motion::SolveIk(model_, p, options_.pick_place.camera_clear_q);
      ok = false;
      for (const motion::IkSolution& s : ik.Solutions()) {
        if (!s.within_limits()) continue;
        if (checker.IsValid(s.q)) {
          ok = true;
          break;
        }
        reason = checker.Describe(checker.Clearance(s.q));
      }
      if (ik.Best() == nullptr) reason = ik.message;
      if (!ok) break;
    }
    if (!ok) {
      throw Error(fmt::format("bin '{}' at ({:.0f}, {:.0f}) mm is out of reach: {}", bin.color,
                              bin.center_mm.x(), bin.center_mm.y(), reason));
    }
  }
}

SortSummary Sorter::Run(vision::FrameSource& camera, driver::ArmDriver& arm,
                        const SortHooks& hooks) {
  const Stopwatch wall;
  SortSummary summary;
  const auto say = [&](const std::string& line) {
    if (hooks.progress) hooks.progress(line);
  };
  const auto finish = [&](SortTermination t, std::string message) {
    summary.termination = t;
    summary.message = std::move(message);
    for (SortedBall& b : summary.balls) {
      if (b.outcome == BallOutcome::kPending) {
        b.outcome = BallOutcome::kFailed;
        b.reason = "the run stopped before it: " + summary.message;
      }
    }
    summary.sorted = summary.skipped = summary.failed = 0;
    for (const SortedBall& b : summary.balls) {
      summary.sorted += b.outcome == BallOutcome::kSorted;
      summary.skipped += b.outcome == BallOutcome::kSkipped;
      summary.failed += b.outcome == BallOutcome::kFailed;
    }
    summary.wall_time_s = wall.ElapsedSeconds();
    return summary;
  };

  vision::BallDetector detector(colors_);
  const vision::BoardRegion region = vision::BoardRegion::FromWorkCell(cell_);
  const calib::BallLocalizer localizer(cell_);
  const motion::CollisionWorld cell_world = motion::MakeCollisionWorld(cell_);
  driver::Clock& clock = arm.transport().clock();

  driver::ArmState state;
  if (const driver::LinkOutcome link = arm.ReadState(&state); !link.ok()) {
    return finish(SortTermination::kDriverFault, "the arm does not answer: " + link.message);
  }
  JointVector q = state.position;
  const double t_start = clock.NowS();

  // Plans and runs a move to the camera-clear pose from q.
  const auto clear_camera = [&](std::string* why) -> bool {
    auto checker = std::make_shared<motion::CollisionChecker>(model_, cell_world);
    motion::PickPlacePlanner planner(checker, motion::MakePlanner(motion::PlannerKind::kBoth),
                                     options_.pick_place);
    const Stopwatch plan_time;
    const motion::PrimitiveSummary move = planner.MoveToCameraClear(q);
    summary.planning_time_s += plan_time.ElapsedSeconds();
    if (!move.ok()) {
      *why = "cannot move to the camera-clear pose: " + move.message;
      return false;
    }
    if (!RunAndBook(move.program, arm, *checker, &summary, why)) return false;
    q = move.program.final_q;
    return true;
  };

  std::string why;
  if (!clear_camera(&why)) {
    summary.arm_time_s = clock.NowS() - t_start;
    return finish(SortTermination::kDriverFault, why);
  }

  int last_attempt = -1;  // the ball picked since the last photo
  std::vector<Seen> seen;
  // A ball that could not be picked in a photo (its neighbours in the way) is tried again once
  // the board has changed; these hold the photo and the planner's reason.
  std::vector<int> blocked_photo;
  std::vector<std::string> blocked_reason;
  while (true) {
    if (summary.photos >= options_.max_photos) {
      summary.arm_time_s = clock.NowS() - t_start;
      return finish(SortTermination::kPhotoLimit,
                    fmt::format("{} photos taken", options_.max_photos));
    }
    vision::Frame frame;
    if (const vision::FrameStatus fs = camera.Grab(&frame, &why); fs != vision::FrameStatus::kOk) {
      summary.arm_time_s = clock.NowS() - t_start;
      return finish(SortTermination::kCameraFault, why.empty() ? vision::ToString(fs) : why);
    }
    const int photo = summary.photos++;
    const vision::BallDetectionResult detected = detector.Detect(frame.image_bgr, &region);
    if (hooks.photo) hooks.photo(frame, detected);
    const auto truth =
        hooks.truth ? hooks.truth() : std::vector<std::pair<std::string, Vector3d>>{};

    // The balls on the board, located.
    seen.clear();
    for (const vision::DetectedBall& b : detected.balls) {
      if (b.region != vision::BallRegion::kOnBoard) continue;
      const std::string color = colors_.Name(b.color);
      // The radius for the height compensation and the grasp: the colours file's fixed one, the
      // cell's for the colour, else the measured one, else the cell's default.
      double radius = cell_.default_ball_radius_mm;
      if (b.radius_fixed) {
        radius = b.radius_mm;
      } else if (cell_.ball_radius_mm.count(color) != 0) {
        radius = cell_.ball_radius_mm.at(color);
      } else if (b.radius_mm > 0.0) {
        radius = b.radius_mm;
      }
      const calib::BallLocation at = localizer.Locate(b.center_px, radius);
      if (!at.ok()) continue;
      seen.push_back({color, at.p_base, radius, -1});
    }
    // Match them to the known balls: each known, pending ball takes the nearest unmatched
    // sighting of its colour within moved_mm.
    std::vector<int> known_of_seen(seen.size(), -1);
    std::vector<bool> known_seen(summary.balls.size(), false);
    std::vector<std::pair<double, std::pair<int, int>>> pairs;
    for (int k = 0; k < static_cast<int>(summary.balls.size()); ++k) {
      const SortedBall& b = summary.balls[k];
      if (b.outcome != BallOutcome::kPending && b.outcome != BallOutcome::kSkipped) continue;
      for (int i = 0; i < static_cast<int>(seen.size()); ++i) {
        if (seen[i].color != b.color) continue;
        const double d = (seen[i].p_base - b.detected_base).norm();
        if (d <= options_.moved_mm) pairs.push_back({d, {k, i}});
      }
    }
    std::sort(pairs.begin(), pairs.end());
    std::vector<Vector3d> now_at(summary.balls.size(), Vector3d::Zero());
    for (const auto& [d, ki] : pairs) {
      const auto [k, i] = ki;
      if (known_seen[k] || known_of_seen[i] >= 0) continue;
      known_seen[k] = true;
      known_of_seen[i] = k;
      now_at[k] = seen[i].p_base;
    }
    // A pending ball not seen near its place, and a sighting of its colour that no known ball
    // explains: the same ball, knocked further (or, for the one just picked, dropped on the way).
    // Balls that were not being moved get the first say.
    const auto find_again = [&](int k) {
      int best = -1;
      for (int i = 0; i < static_cast<int>(seen.size()); ++i) {
        if (known_of_seen[i] >= 0 || seen[i].color != summary.balls[k].color) continue;
        if (best < 0 || (seen[i].p_base - summary.balls[k].detected_base).norm() <
                            (seen[best].p_base - summary.balls[k].detected_base).norm()) {
          best = i;
        }
      }
      if (best < 0) return;
      known_seen[k] = true;
      known_of_seen[best] = k;
      now_at[k] = seen[best].p_base;
    };
    for (int k = 0; k < static_cast<int>(summary.balls.size()); ++k) {
      if (k != last_attempt && !known_seen[k] &&
          summary.balls[k].outcome == BallOutcome::kPending) {
        find_again(k);
      }
    }
    if (last_attempt >= 0 && !known_seen[last_attempt]) find_again(last_attempt);
    // The ball picked since the last photo: gone from the board means sorted; still where it
    // was means the grasp missed.
    if (last_attempt >= 0) {
      SortedBall& b = summary.balls[last_attempt];
      if (!known_seen[last_attempt]) {
        b.outcome = BallOutcome::kSorted;
        b.reason = "in its bin";
        say(fmt::format("ball {}: {} sorted ({} attempt{})", b.id, b.color, b.attempts,
                        b.attempts == 1 ? "" : "s"));
      } else {
        const double moved = (now_at[last_attempt] - b.detected_base).norm();
        const std::string what =
            moved > options_.moved_mm
                ? fmt::format("dropped on the way, found again {:.0f} mm away", moved)
                : "still on the board (missed grasp)";
        if (b.attempts >= options_.max_attempts) {
          b.outcome = BallOutcome::kSkipped;
          b.reason = fmt::format("{} after {} attempts", what, b.attempts);
          say(fmt::format("ball {}: {} skipped: {}", b.id, b.color, b.reason));
        } else {
          say(fmt::format("ball {}: {} {}, retrying", b.id, b.color, what));
        }
      }
      last_attempt = -1;
    }
    // Known balls: follow the ones that moved; pending ones not seen have left the board.
    for (int k = 0; k < static_cast<int>(summary.balls.size()); ++k) {
      SortedBall& b = summary.balls[k];
      if (b.outcome != BallOutcome::kPending) continue;
      if (!known_seen[k]) {
        b.outcome = BallOutcome::kSkipped;
        b.reason = "left the board by itself (knocked off)";
        say(fmt::format("ball {}: {} {}", b.id, b.color, b.reason));
        continue;
      }
      if ((now_at[k] - b.detected_base).norm() > options_.same_place_mm) {
        say(fmt::format("ball {}: {} moved {:.0f} mm, located again", b.id, b.color,
                        (now_at[k] - b.detected_base).norm()));
      }
      b.detected_base = now_at[k];
    }
    // New sightings are new balls (the first photo's, or a dropped or knocked one).
    for (int i = 0; i < static_cast<int>(seen.size()); ++i) {
      if (known_of_seen[i] >= 0) continue;
      SortedBall b;
      b.id = static_cast<int>(summary.balls.size());
      b.color = seen[i].color;
      b.detected_base = seen[i].p_base;
      b.radius_mm = seen[i].radius_mm;
      b.first_photo = photo;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& [color, p] : truth) {
        if (color == b.color && (p - b.detected_base).norm() < best) {
          best = (p - b.detected_base).norm();
          b.true_base = p;
        }
      }
      if (b.color == kUnknownColorName) {
        b.outcome = BallOutcome::kSkipped;
        b.reason = "unknown colour: left on the board";
      }
      summary.balls.push_back(b);
      known_of_seen[i] = b.id;
      say(fmt::format("ball {}: {} on the board at ({:.1f}, {:.1f}) mm{}", b.id, b.color,
                      b.detected_base.x(), b.detected_base.y(), photo > 0 ? " (new)" : ""));
    }
    // The world with every ball on the board, each its own object.
    motion::CollisionWorld world = cell_world;
    std::vector<int> object_of_ball(summary.balls.size(), -1);
    const double shrink = std::max(0.0, model_.collision().clearance - options_.ball_clearance_mm);
    for (int i = 0; i < static_cast<int>(seen.size()); ++i) {
      const int k = known_of_seen[i];
      object_of_ball[k] = world.AddBall(fmt::format("ball {} ({})", k, seen[i].color),
                                        seen[i].p_base, std::max(0.0, seen[i].radius_mm - shrink));
    }
    auto checker = std::make_shared<motion::CollisionChecker>(model_, world);
    motion::PickPlacePlanner planner(checker, motion::MakePlanner(motion::PlannerKind::kBoth),
                                     options_.pick_place);
    // The next ball: the nearest to the tool, counting the way on to its bin; one that cannot be
    // picked is skipped with the planner's reason and the next is tried.
    const Vector3d tool = Tool(model_, q);
    SortedBall* chosen = nullptr;
    motion::PrimitiveSummary pick;
    while (chosen == nullptr) {
      int next = -1;
      double best_cost = std::numeric_limits<double>::infinity();
      blocked_photo.resize(summary.balls.size(), -1);
      blocked_reason.resize(summary.balls.size());
      for (const SortedBall& b : summary.balls) {
        if (b.outcome != BallOutcome::kPending || object_of_ball[b.id] < 0) continue;
        if (blocked_photo[b.id] == photo) continue;
        const cell::Bin* bin = cell_.FindBin(b.color);
        if (bin == nullptr) continue;
        const Vector3d drop = cell::BinDropPoint(cell_, *bin, b.radius_mm, options_.drop_height_mm);
        const double cost = (b.detected_base - tool).norm() + (drop - b.detected_base).norm();
        if (cost < best_cost) {
          best_cost = cost;
          next = b.id;
        }
      }
      if (next < 0) {
        // What is left cannot be picked as the board stands: skipped with its reason.
        for (SortedBall& b : summary.balls) {
          if (b.outcome == BallOutcome::kPending && blocked_photo[b.id] == photo) {
            b.outcome = BallOutcome::kSkipped;
            b.reason = blocked_reason[b.id];
            say(fmt::format("ball {}: {} skipped: {}", b.id, b.color, b.reason));
          }
        }
        summary.arm_time_s = clock.NowS() - t_start;
        return finish(SortTermination::kBoardEmpty, "");
      }
      SortedBall& candidate = summary.balls[next];
      int pending = 0;
      for (const SortedBall& b : summary.balls) pending += b.outcome == BallOutcome::kPending;
      say(fmt::format("ball {} ({} left): {} at ({:.1f}, {:.1f}) mm: picking", candidate.id,
                      pending, candidate.color, candidate.detected_base.x(),
                      candidate.detected_base.y()));
      const Stopwatch plan_time;
      pick = planner.Pick(q, object_of_ball[next], candidate.radius_mm);
      summary.planning_time_s += plan_time.ElapsedSeconds();
      if (pick.ok()) {
        chosen = &candidate;
      } else {
        blocked_photo[next] = photo;
        blocked_reason[next] = "no pick: " + pick.message;
        say(fmt::format("ball {}: {} cannot be picked now: {}", candidate.id, candidate.color,
                        pick.message));
      }
    }
    SortedBall& ball = *chosen;
    ++ball.attempts;
    ball.pick_start_s = clock.NowS() - t_start;
    if (!RunAndBook(pick.program, arm, *checker, &summary, &why)) {
      summary.arm_time_s = clock.NowS() - t_start;
      return finish(SortTermination::kDriverFault, why);
    }
    q = pick.program.final_q;
    ball.pick_end_s = clock.NowS() - t_start;
    const cell::Bin& bin = *cell_.FindBin(ball.color);
    const Stopwatch plan_time;
    const motion::PrimitiveSummary place =
        planner.Place(q, cell::BinDropPoint(cell_, bin, ball.radius_mm, options_.drop_height_mm));
    summary.planning_time_s += plan_time.ElapsedSeconds();
    if (!place.ok()) {
      ball.outcome = BallOutcome::kFailed;
      ball.reason = "picked but no way to its bin: " + place.message;
      summary.arm_time_s = clock.NowS() - t_start;
      return finish(SortTermination::kDriverFault, ball.reason);
    }
    say(fmt::format("ball {}: {} to the {} bin", ball.id, ball.color, bin.color));
    if (!RunAndBook(place.program, arm, *checker, &summary, &why)) {
      summary.arm_time_s = clock.NowS() - t_start;
      return finish(SortTermination::kDriverFault, why);
    }
    ball.place_end_s = clock.NowS() - t_start;
    q = place.program.final_q;
    last_attempt = ball.id;
    if (!clear_camera(&why)) {
      summary.arm_time_s = clock.NowS() - t_start;
      return finish(SortTermination::kDriverFault, why);
    }
  }
}

}  // namespace pickplace::tasks
