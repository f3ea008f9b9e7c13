#include "pickplace/tasks/tictactoe_player.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/tasks/run_program.h"
#include "pickplace/vision/board_region.h"

namespace pickplace::tasks {
namespace {

using Eigen::Vector3d;
using motion::JointVector;

const cell::TicTacToeLayout& LayoutOf(const cell::WorkCell& cell) {
  if (!cell.tictactoe) {
    throw Error("the work cell has no tictactoe section (the grid and the robot's supply squares)");
  }
  return *cell.tictactoe;
}

std::string SquareName(const Eigen::Vector2i& s) { return fmt::format("[{}, {}]", s.x(), s.y()); }

// The planner's world: the cell and every piece on the board, each its own object, smaller by
// the difference between the cell's clearance and the pieces' (see SortOptions).
struct PieceWorld {
  motion::CollisionWorld world;
  std::vector<int> object_of_piece;
};

PieceWorld WorldWith(const motion::CollisionWorld& cell_world, const std::vector<SeenPiece>& pieces,
                     double shrink_mm) {
  PieceWorld w{cell_world, {}};
  for (size_t i = 0; i < pieces.size(); ++i) {
    w.object_of_piece.push_back(w.world.AddBall(fmt::format("piece {} ({})", i, pieces[i].color),
                                                pieces[i].p_base,
                                                std::max(0.0, pieces[i].radius_mm - shrink_mm)));
  }
  return w;
}

}  // namespace

bool TicTacToeOptions::IsValid(std::string* why) const {
  const auto fail = [&](std::string m) {
    if (why) *why = "TicTacToeOptions::" + m;
    return false;
  };
  if (first != Mark::kPerson && first != Mark::kRobot) return fail("first must be person or robot");
  if (!(drop_height_mm >= 0.0 && std::isfinite(drop_height_mm))) {
    return fail(fmt::format("drop_height_mm must be >= 0, got {}", drop_height_mm));
  }
  if (!(supply_radius_mm > 0.0 && std::isfinite(supply_radius_mm))) {
    return fail(fmt::format("supply_radius_mm must be > 0, got {}", supply_radius_mm));
  }
  if (!(ball_clearance_mm >= 0.0 && std::isfinite(ball_clearance_mm))) {
    return fail(fmt::format("ball_clearance_mm must be >= 0, got {}", ball_clearance_mm));
  }
  if (max_place_attempts < 1) {
    return fail(fmt::format("max_place_attempts must be >= 1, got {}", max_place_attempts));
  }
  if (max_wait_photos < 1) {
    return fail(fmt::format("max_wait_photos must be >= 1, got {}", max_wait_photos));
  }
  if (!(photo_interval_s >= 0.0 && std::isfinite(photo_interval_s))) {
    return fail(fmt::format("photo_interval_s must be >= 0, got {}", photo_interval_s));
  }
  std::string inner;
  if (!pick_place.IsValid(&inner)) return fail("pick_place: " + inner);
  return true;
}

const char* ToString(PieceOwner owner) {
  switch (owner) {
    case PieceOwner::kPerson:
      return "person";
    case PieceOwner::kRobot:
      return "robot";
    case PieceOwner::kOther:
      return "other";
  }
  return "?";
}

const char* ToString(PiecePlace place) {
  switch (place) {
    case PiecePlace::kCell:
      return "cell";
    case PiecePlace::kSupply:
      return "supply";
    case PiecePlace::kOffGrid:
      return "off_grid";
  }
  return "?";
}

const char* ToString(TicTacToeTermination termination) {
  switch (termination) {
    case TicTacToeTermination::kGameOver:
      return "game over";
    case TicTacToeTermination::kPersonTimeout:
      return "person timeout";
    case TicTacToeTermination::kSupplyEmpty:
      return "supply empty";
    case TicTacToeTermination::kCannotPlace:
      return "cannot place";
    case TicTacToeTermination::kDriverFault:
      return "driver fault";
    case TicTacToeTermination::kCameraFault:
      return "camera fault";
  }
  return "?";
}

const char* TicTacToeSummary::Result() const {
  switch (Evaluate(position)) {
    case Outcome::kRobotWins:
      return "robot_wins";
    case Outcome::kPersonWins:
      return "robot_loses";
    case Outcome::kDraw:
      return "draw";
    case Outcome::kOngoing:
      break;
  }
  return "unfinished";
}

std::string TicTacToeSummary::BriefReport() const {
  std::string out =
      fmt::format("{}: {} after {} moves", ToString(termination), Result(), moves.size());
  if (!notices.empty()) {
    out += fmt::format("; {} problem{} noticed", notices.size(), notices.size() == 1 ? "" : "s");
  }
  out +=
      fmt::format("; {} photos; arm time {:.1f} s; wall {:.2f} s", photos, arm_time_s, wall_time_s);
  if (!message.empty()) out += ": " + message;
  return out;
}

std::string ToString(const Position& p) {
  std::string out;
  for (int c = 0; c < kCells; ++c) {
    if (c > 0 && c % 3 == 0) out += '/';
    out += p.cells[c] == Mark::kPerson ? 'P' : (p.cells[c] == Mark::kRobot ? 'R' : '.');
  }
  return out;
}

TicTacToePlayer::TicTacToePlayer(cell::WorkCell cell, motion::RobotModel model,
                                 vision::ColorClasses colors, TicTacToeOptions options)
    : cell_(std::move(cell)),
      model_(std::move(model)),
      colors_(std::move(colors)),
      options_(std::move(options)),
      localizer_(cell_) {
  LayoutOf(cell_);
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
}

TicTacToePlayer::~TicTacToePlayer() = default;

Vector3d TicTacToePlayer::CellPoint(int cell, double radius_mm) const {
  const Eigen::Vector2d c = layout().CellCenter(cell_.board, cell);
  return cell_.BallOnBoard(c.x(), c.y(), radius_mm);
}

Vector3d TicTacToePlayer::SupplyPoint(int slot, double radius_mm) const {
  const Eigen::Vector2d c = layout().SupplyCenter(cell_.board, slot);
  return cell_.BallOnBoard(c.x(), c.y(), radius_mm);
}

void TicTacToePlayer::CheckSetup() const {
  const cell::TicTacToeLayout& t = layout();
  for (const auto& [field, color] :
       {std::pair{"person_color", t.person_color}, std::pair{"robot_color", t.robot_color}}) {
    if (colors_.Find(color) < 0) {
      std::string names;
      for (const vision::ColorClass& c : colors_.classes()) {
        names += (names.empty() ? "" : ", ") + c.name;
      }
      throw Error(
          fmt::format("tictactoe.{} '{}' is not a colour class (known: {})", field, color, names));
    }
  }
  // Every cell and square occupied but the one concerned: the most crowded board a move meets.
  const motion::CollisionWorld cell_world = motion::MakeCollisionWorld(cell_);
  const double robot_r = cell_.BallRadius(t.robot_color);
  const double person_r = cell_.BallRadius(t.person_color);
  const double shrink = std::max(0.0, model_.collision().clearance - options_.ball_clearance_mm);
  const int slots = static_cast<int>(t.supply_squares.size());
  const auto crowded = [&](int free_cell, int target_slot, int* target) {
    std::vector<SeenPiece> pieces;
    for (int c = 0; c < kCells; ++c) {
      if (c != free_cell) {
        pieces.push_back(
            {"", PieceOwner::kPerson, CellPoint(c, person_r), person_r, PiecePlace::kCell, c});
      }
    }
    for (int s = 0; s < slots; ++s) {
      if (s == target_slot) *target = static_cast<int>(pieces.size());
      pieces.push_back(
          {"", PieceOwner::kRobot, SupplyPoint(s, robot_r), robot_r, PiecePlace::kSupply, s});
    }
    return WorldWith(cell_world, pieces, shrink);
  };
  const auto planner_for = [&](const PieceWorld& w) {
    auto checker = std::make_shared<motion::CollisionChecker>(model_, w.world);
    return motion::PickPlacePlanner(checker, motion::MakePlanner(motion::PlannerKind::kBoth),
                                    options_.pick_place);
  };
  const JointVector& q0 = options_.pick_place.camera_clear_q;
  for (int s = 0; s < slots; ++s) {
    int target = -1;
    const PieceWorld w = crowded(-1, s, &target);
    motion::PickPlacePlanner planner = planner_for(w);
    const motion::PrimitiveSummary pick = planner.Pick(q0, w.object_of_piece[target], robot_r);
    if (!pick.ok()) {
      throw Error(fmt::format("tictactoe.supply_squares[{}] (square {}): no pick: {}", s,
                              SquareName(t.supply_squares[s]), pick.message));
    }
  }
  for (int c = 0; c < kCells; ++c) {
    int target = -1;
    const PieceWorld w = crowded(c, 0, &target);
    motion::PickPlacePlanner planner = planner_for(w);
    const motion::PrimitiveSummary pick = planner.Pick(q0, w.object_of_piece[target], robot_r);
    const motion::PrimitiveSummary place =
        pick.ok()
            ? planner.Place(pick.program.final_q, CellPoint(c, robot_r + options_.drop_height_mm))
            : pick;
    if (!place.ok()) {
      const Eigen::Vector2i square =
          t.origin_square + Eigen::Vector2i(c % 3, c / 3) * t.cell_squares;
      throw Error(fmt::format("tictactoe: cell {} (square {}): no place: {}", c, SquareName(square),
                              place.message));
    }
  }
}

GridReading TicTacToePlayer::Read(const vision::BallDetectionResult& detected) const {
  const cell::TicTacToeLayout& t = layout();
  const Eigen::Isometry3d board_T_base = cell_.base_T_board.inverse();
  GridReading r;
  for (const vision::DetectedBall& b : detected.balls) {
    if (b.region != vision::BallRegion::kOnBoard) continue;
    SeenPiece piece;
    piece.color = colors_.Name(b.color);  // "unknown": neither player's
    piece.radius_mm = cell_.BallRadius(piece.color);
    const calib::BallLocation at = localizer_.Locate(b.center_px, piece.radius_mm);
    if (!at.ok()) continue;
    piece.p_base = at.p_base;
    piece.owner = piece.color == t.person_color  ? PieceOwner::kPerson
                  : piece.color == t.robot_color ? PieceOwner::kRobot
                                                 : PieceOwner::kOther;
    const Eigen::Vector2d xy = (board_T_base * at.p_base).head<2>();
    const int cell = t.CellAt(cell_.board, xy);
    if (cell >= 0) {
      piece.place = PiecePlace::kCell;
      piece.index = cell;
      std::array<int, kCells>& counts = piece.owner == PieceOwner::kPerson  ? r.grid.person
                                        : piece.owner == PieceOwner::kRobot ? r.grid.robot
                                                                            : r.grid.other;
      ++counts[cell];
    } else {
      int slot = -1;
      if (piece.owner == PieceOwner::kRobot) {
        double best = options_.supply_radius_mm;
        for (int s = 0; s < static_cast<int>(t.supply_squares.size()); ++s) {
          const double d = (t.SupplyCenter(cell_.board, s) - xy).norm();
          if (d <= best) {
            best = d;
            slot = s;
          }
        }
      }
      if (slot >= 0) {
        piece.place = PiecePlace::kSupply;
        piece.index = slot;
        ++r.supply;
      } else {
        piece.place = PiecePlace::kOffGrid;
        int& count = piece.owner == PieceOwner::kPerson  ? r.grid.person_off_grid
                     : piece.owner == PieceOwner::kRobot ? r.grid.robot_off_grid
                                                         : r.grid.other_off_grid;
        ++count;
      }
    }
    r.pieces.push_back(piece);
  }
  return r;
}

TicTacToeSummary TicTacToePlayer::Run(vision::FrameSource& camera, driver::ArmDriver& arm,
                                      const TicTacToeHooks& hooks) {
  const Stopwatch wall;
  const cell::TicTacToeLayout& t = layout();
  TicTacToeSummary summary;
  summary.position.to_move = options_.first;
  Position& position = summary.position;
  const auto say = [&](const std::string& line) {
    if (hooks.progress) hooks.progress(line);
  };
  driver::Clock& clock = arm.transport().clock();
  double t_start = clock.NowS();
  const auto finish = [&](TicTacToeTermination termination, std::string message) {
    summary.termination = termination;
    summary.message = std::move(message);
    summary.outcome = Evaluate(position);
    summary.arm_time_s = clock.NowS() - t_start;
    summary.wall_time_s = wall.ElapsedSeconds();
    return summary;
  };

  vision::BallDetector detector(colors_);
  const vision::BoardRegion region = vision::BoardRegion::FromWorkCell(cell_);
  const motion::CollisionWorld cell_world = motion::MakeCollisionWorld(cell_);
  const double shrink = std::max(0.0, model_.collision().clearance - options_.ball_clearance_mm);

  driver::ArmState state;
  if (const driver::LinkOutcome link = arm.ReadState(&state); !link.ok()) {
    return finish(TicTacToeTermination::kDriverFault, "the arm does not answer: " + link.message);
  }
  JointVector q = state.position;
  t_start = clock.NowS();

  const auto run = [&](const motion::MotionProgram& program, motion::CollisionChecker& checker,
                       std::string* why) {
    const ProgramRun r = RunProgram(program, arm, checker);
    summary.motion_time_s += r.motion_s;
    if (!r.ok) *why = r.message;
    if (r.ok) q = program.final_q;
    return r.ok;
  };
  const auto planner_for = [&](const motion::CollisionWorld& world) {
    auto checker = std::make_shared<motion::CollisionChecker>(model_, world);
    return std::pair{checker, std::make_unique<motion::PickPlacePlanner>(
                                  checker, motion::MakePlanner(motion::PlannerKind::kBoth),
                                  options_.pick_place)};
  };
  const auto clear_camera = [&](std::string* why) {
    auto [checker, planner] = planner_for(cell_world);
    const Stopwatch plan_time;
    const motion::PrimitiveSummary move = planner->MoveToCameraClear(q);
    summary.planning_time_s += plan_time.ElapsedSeconds();
    if (!move.ok()) {
      *why = "cannot move to the camera-clear pose: " + move.message;
      return false;
    }
    return run(move.program, *checker, why);
  };

  std::string why;
  if (!clear_camera(&why)) return finish(TicTacToeTermination::kDriverFault, why);

  GridReading reading;
  int photo = -1;
  const auto take_photo = [&](std::string* why) {
    vision::Frame frame;
    if (const vision::FrameStatus fs = camera.Grab(&frame, why); fs != vision::FrameStatus::kOk) {
      if (why->empty()) *why = vision::ToString(fs);
      return false;
    }
    photo = summary.photos++;
    const vision::BallDetectionResult detected = detector.Detect(frame.image_bgr, &region);
    if (hooks.photo) hooks.photo(frame, detected);
    reading = Read(detected);
    return true;
  };

  // Photos until the position is legal: returns the judgement of the last one (kUnchanged, or
  // kPersonMoved when the person is to move), or nullopt with *stop set.
  GameJudgement last;
  std::optional<TicTacToeTermination> stop;
  const auto wait_for_person = [&]() -> std::optional<GameJudgement> {
    for (int w = 0; w < options_.max_wait_photos; ++w) {
      if (w > 0) clock.SleepUntilS(clock.NowS() + options_.photo_interval_s);
      if (hooks.person) hooks.person(position, last);
      if (!take_photo(&why)) {
        stop = TicTacToeTermination::kCameraFault;
        return std::nullopt;
      }
      const GameJudgement j = JudgeObservation(position, reading.grid);
      const bool open = !summary.notices.empty() && summary.notices.back().resolved_photo < 0;
      if (IsProblem(j.verdict)) {
        if (!open || summary.notices.back().message != j.message) {
          if (open) summary.notices.back().resolved_photo = photo;  // another problem now
          summary.notices.push_back({j.verdict, j.cell, j.message, photo, clock.NowS() - t_start});
          say(fmt::format("noticed: {}; waiting for a legal position", j.message));
        }
        last = j;
        continue;
      }
      if (open) {
        summary.notices.back().resolved_photo = photo;
        say("the position is legal again");
      }
      last = j;
      if (j.verdict == Verdict::kPersonMoved || position.to_move == Mark::kRobot) return j;
    }
    stop = TicTacToeTermination::kPersonTimeout;
    why = fmt::format(
        "no {} after {} photos",
        position.to_move == Mark::kPerson ? "legal move from the person" : "legal position",
        options_.max_wait_photos);
    return std::nullopt;
  };

  say(fmt::format("new game: {} first; the robot plays {}, the person {}",
                  options_.first == Mark::kPerson ? "the person" : "the robot", t.robot_color,
                  t.person_color));
  bool seen_board = false;
  while (Evaluate(position) == Outcome::kOngoing) {
    if (position.to_move == Mark::kPerson || !seen_board) {
      const std::optional<GameJudgement> j = wait_for_person();
      if (!j) return finish(*stop, why);
      if (!seen_board) {
        seen_board = true;
        const int needed = options_.first == Mark::kRobot
                               ? cell::TicTacToeLayout::kMaxRobotPieces
                               : cell::TicTacToeLayout::kMaxRobotPieces - 1;
        if (reading.supply < needed) {
          say(fmt::format("the supply holds {} robot pieces; a game may need {}", reading.supply,
                          needed));
        }
      }
      if (j->verdict == Verdict::kPersonMoved) {
        position = j->position;
        summary.moves.push_back({Mark::kPerson, j->cell, photo, clock.NowS() - t_start, 1});
        say(fmt::format("person: cell {} ({})", j->cell, ToString(position)));
      }
      continue;
    }

    // The robot's move.
    const int target = BestMove(position);
    say(fmt::format("robot: cell {}", target));
    int attempts = 0;
    while (true) {
      if (attempts >= options_.max_place_attempts) {
        return finish(
            TicTacToeTermination::kCannotPlace,
            fmt::format("the piece did not land on cell {} in {} attempts", target, attempts));
      }
      ++attempts;
      // Robot pieces not yet placed in the game: strays first (one that missed its cell), then
      // the supply in its squares' order.
      std::vector<int> candidates;
      for (int i = 0; i < static_cast<int>(reading.pieces.size()); ++i) {
        const SeenPiece& p = reading.pieces[i];
        if (p.owner != PieceOwner::kRobot || p.place == PiecePlace::kSupply) continue;
        if (p.place == PiecePlace::kCell && position.cells[p.index] == Mark::kRobot) continue;
        candidates.push_back(i);
      }
      std::vector<int> supply;
      for (int i = 0; i < static_cast<int>(reading.pieces.size()); ++i) {
        if (reading.pieces[i].owner == PieceOwner::kRobot &&
            reading.pieces[i].place == PiecePlace::kSupply) {
          supply.push_back(i);
        }
      }
      std::stable_sort(supply.begin(), supply.end(), [&](int a, int b) {
        return reading.pieces[a].index < reading.pieces[b].index;
      });
      candidates.insert(candidates.end(), supply.begin(), supply.end());
      if (candidates.empty()) {
        return finish(TicTacToeTermination::kSupplyEmpty,
                      "no robot piece left in the supply or on the board");
      }
      const PieceWorld world = WorldWith(cell_world, reading.pieces, shrink);
      auto [checker, planner] = planner_for(world.world);
      motion::PrimitiveSummary pick;
      std::string reasons;
      int chosen = -1;
      for (int i : candidates) {
        const Stopwatch plan_time;
        pick = planner->Pick(q, world.object_of_piece[i], reading.pieces[i].radius_mm);
        summary.planning_time_s += plan_time.ElapsedSeconds();
        if (pick.ok()) {
          chosen = i;
          break;
        }
        reasons += (reasons.empty() ? "" : "; ") + pick.message;
      }
      if (chosen < 0) {
        return finish(TicTacToeTermination::kCannotPlace,
                      "no robot piece can be picked: " + reasons);
      }
      const SeenPiece& piece = reading.pieces[chosen];
      say(fmt::format("robot: picking its piece at ({:.1f}, {:.1f}) mm ({}{})", piece.p_base.x(),
                      piece.p_base.y(), ToString(piece.place),
                      piece.place == PiecePlace::kSupply
                          ? " " + SquareName(t.supply_squares[piece.index])
                          : std::string()));
      if (!run(pick.program, *checker, &why)) {
        return finish(TicTacToeTermination::kDriverFault, why);
      }
      const Stopwatch plan_time;
      const motion::PrimitiveSummary place =
          planner->Place(q, CellPoint(target, piece.radius_mm + options_.drop_height_mm));
      summary.planning_time_s += plan_time.ElapsedSeconds();
      if (!place.ok()) {
        return finish(TicTacToeTermination::kCannotPlace,
                      fmt::format("holding a piece, no way to cell {}: {}", target, place.message));
      }
      if (!run(place.program, *checker, &why)) {
        return finish(TicTacToeTermination::kDriverFault, why);
      }
      if (!clear_camera(&why)) return finish(TicTacToeTermination::kDriverFault, why);
      // The photo that shows whether it landed.
      if (!take_photo(&why)) return finish(TicTacToeTermination::kCameraFault, why);
      if (reading.grid.robot[target] > 0) break;
      say(fmt::format("robot: the piece is not on cell {} (a missed grasp or a drop); again",
                      target));
    }
    position = Play(position, target);
    summary.moves.push_back({Mark::kRobot, target, photo, clock.NowS() - t_start, attempts});
    say(fmt::format("robot: placed on cell {} ({})", target, ToString(position)));
  }
  const Outcome outcome = Evaluate(position);
  say(fmt::format("game over: {}", outcome == Outcome::kRobotWins    ? "the robot wins"
                                   : outcome == Outcome::kPersonWins ? "the person wins"
                                                                     : "a draw"));
  return finish(TicTacToeTermination::kGameOver, "");
}

}  // namespace pickplace::tasks
