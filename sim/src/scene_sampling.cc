#include "pickplace/sim/scene_sampling.h"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include "internal/hash_random.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/shape_distance.h"

namespace pickplace::sim {
namespace {

using internal::Rng;

// Balls placed "touching" sit this far apart beyond contact, so they touch in the image without
// overlapping in space [mm].
constexpr double kTouchGapMm = 0.2;
// Random ball positions are redrawn this many times to avoid overlapping another ball.
constexpr int kPlacementAttempts = 100;
// The gripper hovering over a ball: tool height above the ball's top and lateral offset range
// [mm], chosen so the jaws hide part of the ball without touching it.
constexpr double kHoverMinAboveMm = 12.0;
constexpr double kHoverMaxAboveMm = 30.0;
constexpr double kHoverMaxLateralMm = 14.0;
// Uneven light: the lamp wanders this far from its nominal place between scenes [mm].
constexpr double kLampWanderMm = 120.0;
// Plate corners of a hand-held board stay this far above the table [mm].
constexpr double kTableClearanceMm = 2.0;
// Calibration views: the R2 sequence's steps (1/g and 1/g^2 with g the plastic number, the
// two-dimensional golden ratio: Roberts 2018, the most even additive recurrence in the square),
// the golden ratio's step for the tilt directions, and the jitter of both (fraction of the aim
// region, of a turn), small against the spacing of a few dozen views.
constexpr double kPlasticNumber = 1.32471795724474602596;
constexpr double kR2StepX = 1.0 / kPlasticNumber;
constexpr double kR2StepY = 1.0 / (kPlasticNumber * kPlasticNumber);
constexpr double kGoldenStep = 0.61803398874989484820;
constexpr double kAimJitter = 0.04;
constexpr double kTiltDirectionJitter = 0.05;
// Sorted balls set aside in view: the centre lies beyond the printed sheet's edge by
// min + (max - min) u^2 with u uniform, so they crowd towards the edge (40% within 10 mm) [mm];
// a ball on the table keeps kTableGapMm from the plate's edge [mm]; the whole ball stays
// kInViewBorderPx inside the image [px].
constexpr double kSetAsideMinGapMm = 1.0;
constexpr double kSetAsideMaxGapMm = 60.0;
constexpr double kTableGapMm = 1.0;
constexpr double kInViewBorderPx = 2.0;
// ... and at least this share of it is seen (not behind the arm's column or a bin's wall),
// measured with a coarse truth: silhouette points and coverage grid step [px].
constexpr double kSetAsideMinVisible = 0.95;
constexpr int kProbeSilhouettePoints = 90;
constexpr double kProbeCoverageStepPx = 1.0;

bool Fail(std::string* why, std::string message) {
  if (why != nullptr) *why = std::move(message);
  return false;
}

bool IsFraction(double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; }

Eigen::Vector3d RandomJointAngles(const motion::RobotModel& robot, Rng& rng) {
  Eigen::Vector3d q;
  for (int i = 0; i < 3; ++i) q[i] = rng.Uniform(robot.joint(i).min, robot.joint(i).max);
  return q;
}

// A unit vector at angle `tilt` from `axis`, towards direction `phi` around it [rad].
Eigen::Vector3d Tilted(const Eigen::Vector3d& axis, double tilt, double phi) {
  const Eigen::Vector3d e1 = axis.unitOrthogonal();
  const Eigen::Vector3d e2 = axis.cross(e1);
  return (std::cos(tilt) * axis + std::sin(tilt) * (std::cos(phi) * e1 + std::sin(phi) * e2))
      .normalized();
}

double Fraction(double x) { return x - std::floor(x); }

bool OverlapsAny(const std::vector<Ball>& balls, const Eigen::Vector3d& p, double r) {
  for (const Ball& b : balls) {
    if ((b.p_base - p).norm() < b.radius_mm + r) return true;
  }
  return false;
}

// Signed distance of point p from the rectangle [lo, hi] with corners rounded by `corner` (< 0
// inside) [mm].
double RoundedRectDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& lo,
                           const Eigen::Vector2d& hi, double corner) {
  const Eigen::Vector2d half = 0.5 * (hi - lo);
  const Eigen::Vector2d q =
      (p - 0.5 * (lo + hi)).cwiseAbs() - half + Eigen::Vector2d::Constant(corner);
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - corner;
}

// A place for a sorted ball of radius r left in the camera's view beside the printed sheet (see
// BallSceneOptions::set_aside_fraction), in the base frame; nullopt when this draw is unusable
// (over the plate's edge, in a bin, an obstacle or the arm's column, not fully in the image, or
// hidden). `probe` is the scene without balls, used to measure what the camera sees of it;
// `obstacles` is the cell's collision world (motion::MakeCollisionWorld).
std::optional<Eigen::Vector3d> SetAsidePosition(const Twin& twin, Scene* probe,
                                                const motion::CollisionWorld& obstacles,
                                                const std::string& color, double r, Rng& rng) {
  const Scene& scene = *probe;
  const cell::WorkCell& cell = twin.cell();
  const cell::Board& board = cell.board;
  const double s = board.square_mm, m = board.margin_mm;
  const Eigen::Vector2d lo(-s - m, -s - m);
  const Eigen::Vector2d hi(board.InnerCols() * s + m, board.InnerRows() * s + m);
  const Eigen::Vector2d size = hi - lo;
  const double u = rng.Uniform();
  const double gap = kSetAsideMinGapMm + (kSetAsideMaxGapMm - kSetAsideMinGapMm) * u * u;
  // A side of the sheet in proportion to its length, a point along it running on past its ends
  // (the corners' squares), then `gap` out from it.
  const double t = rng.Uniform(0.0, 2.0 * (size.x() + size.y()));
  Eigen::Vector2d p;
  if (t < 2.0 * size.x()) {
    p.x() = lo.x() + rng.Uniform(-gap, size.x() + gap);
    p.y() = t < size.x() ? lo.y() - gap : hi.y() + gap;
  } else {
    p.x() = t < 2.0 * size.x() + size.y() ? lo.x() - gap : hi.x() + gap;
    p.y() = lo.y() + rng.Uniform(-gap, size.y() + gap);
  }
  // Resting on the plate when the point under its centre is on it, else on the table clear of
  // the plate's edge.
  const double from_plate =
      RoundedRectDistance(p, cell.plate.min_mm, cell.plate.max_mm, cell.plate.corner_radius_mm);
  Eigen::Vector3d p_base;
  if (from_plate <= 0.0) {
    p_base = scene.base_T_board * Eigen::Vector3d(p.x(), p.y(), -r);  // board z runs down
  } else if (from_plate >= r + kTableGapMm) {
    p_base = scene.base_T_board * Eigen::Vector3d(p.x(), p.y(), 0.0);
    p_base.z() = cell.table_z_mm + r;
  } else {
    return std::nullopt;
  }
  // Not in a bin (its whole volume, opening included) and clear of every obstacle.
  const motion::Sphere ball{p_base, r};
  for (const cell::Bin& bin : cell.bins) {
    Eigen::Isometry3d base_T_bin = Eigen::Isometry3d::Identity();
    base_T_bin.translation() << bin.center_mm, cell.table_z_mm + 0.5 * bin.size_mm.z();
    if (motion::ShapeDistance(ball, motion::Box{base_T_bin, 0.5 * bin.size_mm}).distance < 0.0) {
      return std::nullopt;
    }
  }
  for (const motion::CollisionObject& o : obstacles.objects) {
    if (o.kind == motion::ObjectKind::kObstacle &&
        motion::ShapeDistance(ball, o.shape).distance < 0.0) {
      return std::nullopt;
    }
  }
  // The arm's base column (the links above it stand clear of the table at rest).
  if (scene.arm && (p_base - scene.arm->column.a).head<2>().norm() < scene.arm->column.radius + r) {
    return std::nullopt;
  }
  // The centre and the ball's extreme points along the base axes all inside the image.
  const Eigen::Isometry3d camera_T_base = cell.base_T_camera.inverse();
  for (int i = -1; i < 6; ++i) {
    Eigen::Vector3d q = p_base;
    if (i >= 0) q[i / 2] += i % 2 == 0 ? r : -r;
    Eigen::Vector2d uv;
    if (!twin.lens().Project(camera_T_base * q, &uv) ||
        !twin.lens().IsInImage(uv, kInViewBorderPx)) {
      return std::nullopt;
    }
  }
  TruthOptions coarse;
  coarse.silhouette_points = kProbeSilhouettePoints;
  coarse.coverage_step_px = kProbeCoverageStepPx;
  probe->balls = {{color, r, p_base, false}};
  const double visible = ComputeTruth(*probe, twin.lens(), coarse).balls[0].visible_fraction;
  probe->balls.clear();
  if (visible < kSetAsideMinVisible) return std::nullopt;
  return p_base;
}

}  // namespace

bool CalibrationViewOptions::IsValid(std::string* why) const {
  if (!(min_distance_mm > 0.0 && max_distance_mm >= min_distance_mm)) {
    return Fail(why, fmt::format("distances must satisfy 0 < min <= max, got {} and {}",
                                 min_distance_mm, max_distance_mm));
  }
  if (!(min_tilt_deg >= 0.0 && max_tilt_deg >= min_tilt_deg && max_tilt_deg < 85.0)) {
    return Fail(why, fmt::format("tilts must satisfy 0 <= min_tilt_deg <= max_tilt_deg < 85, got "
                                 "{} and {}",
                                 min_tilt_deg, max_tilt_deg));
  }
  if (!(max_roll_deg >= 0.0 && max_roll_deg <= 180.0)) {
    return Fail(why, fmt::format("max_roll_deg must be in [0, 180], got {}", max_roll_deg));
  }
  if (!(aim_margin >= 0.0 && aim_margin < 0.5)) {
    return Fail(why, fmt::format("aim_margin must be in [0, 0.5), got {}", aim_margin));
  }
  if (!IsFraction(arm_probability)) return Fail(why, "arm_probability must be in [0, 1]");
  if (min_visible_corners < 0 || max_attempts < 1) {
    return Fail(why, "min_visible_corners must be >= 0 and max_attempts >= 1");
  }
  return true;
}

bool BallSceneOptions::IsValid(std::string* why) const {
  if (balls < 0) return Fail(why, fmt::format("balls must be >= 0, got {}", balls));
  if (colors.empty()) return Fail(why, "colors must not be empty");
  if (!IsFraction(off_board_fraction) || !IsFraction(set_aside_fraction) ||
      !IsFraction(touching_fraction) || !IsFraction(gripper_probability)) {
    return Fail(why,
                "off_board_fraction, set_aside_fraction, touching_fraction and "
                "gripper_probability must be in [0, 1]");
  }
  if (!(min_light > 0.0 && max_light >= min_light)) {
    return Fail(why, fmt::format("light range must satisfy 0 < min <= max, got {} and {}",
                                 min_light, max_light));
  }
  if (!(max_tint >= 0.0 && max_tint < 1.0)) {
    return Fail(why, fmt::format("max_tint must be in [0, 1), got {}", max_tint));
  }
  for (const double r : radii_mm) {
    if (!(r > 0.0)) return Fail(why, fmt::format("radii_mm must be > 0, got {}", r));
  }
  if (!IsFraction(variant_fraction)) return Fail(why, "variant_fraction must be in [0, 1]");
  if (distractors < 0)
    return Fail(why, fmt::format("distractors must be >= 0, got {}", distractors));
  return true;
}

BallSceneOptions BallSceneOptions::LabVariety() {
  constexpr double kLabTint = 0.25;
  constexpr double kLabVariantFraction = 2.0 / 3.0;
  constexpr int kLabDistractors = 2;
  BallSceneOptions o;
  o.radii_mm = {10.0, 11.5, 12.5};
  o.variant_fraction = kLabVariantFraction;
  o.max_tint = kLabTint;
  o.distractors = kLabDistractors;
  return o;
}

bool GripperSequenceOptions::IsValid(std::string* why) const {
  if (color.empty()) return Fail(why, "color must not be empty");
  if (!IsFraction(min_visible_fraction)) return Fail(why, "min_visible_fraction must be in [0, 1]");
  if (max_attempts < 1) return Fail(why, "max_attempts must be >= 1");
  return true;
}

Scene SampleCalibrationView(const Twin& twin, const CalibrationViewOptions& options, uint64_t seed,
                            int view_index) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("calibration view options: " + why);
  Rng rng(seed);
  const datasets::TrueLens& lens = twin.lens();
  const cell::WorkCell& cell = twin.cell();
  const cell::Board& board = cell.board;
  const Eigen::Vector3d center_board((board.InnerCols() - 1) * 0.5 * board.square_mm,
                                     (board.InnerRows() - 1) * 0.5 * board.square_mm, 0.0);
  const std::array<Eigen::Vector3d, 4> plate_corners = {
      Eigen::Vector3d(cell.plate.min_mm.x(), cell.plate.min_mm.y(), cell.plate.thickness_mm),
      Eigen::Vector3d(cell.plate.max_mm.x(), cell.plate.min_mm.y(), cell.plate.thickness_mm),
      Eigen::Vector3d(cell.plate.min_mm.x(), cell.plate.max_mm.y(), cell.plate.thickness_mm),
      Eigen::Vector3d(cell.plate.max_mm.x(), cell.plate.max_mm.y(), cell.plate.thickness_mm)};
  // The view's place in the dance: an aim point in [0, 1]^2 of the aim region and a tilt
  // direction as a fraction of a turn.
  const bool stratified = view_index >= 0;
  const Eigen::Vector2d aim_unit = stratified
                                       ? Eigen::Vector2d(Fraction(0.5 + kR2StepX * view_index),
                                                         Fraction(0.5 + kR2StepY * view_index))
                                       : Eigen::Vector2d(rng.Uniform(), rng.Uniform());
  const double tilt_turn = stratified ? Fraction(kGoldenStep * view_index) : rng.Uniform();
  const double margin = options.aim_margin;
  TruthOptions corner_truth;
  std::optional<Scene> best;
  int best_visible = -1;
  for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
    // Jittered around the view's aim; in the second half of the attempts pulled towards an
    // untilted board at the image centre, where the corner count is easiest to reach, so a view
    // rarely ends short.
    Eigen::Vector2d unit =
        aim_unit + kAimJitter * Eigen::Vector2d(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0));
    const double pull =
        std::max(0.0, (2.0 * attempt - options.max_attempts) / options.max_attempts);
    unit = (1.0 - pull) * unit.cwiseMax(0.0).cwiseMin(1.0) + pull * Eigen::Vector2d(0.5, 0.5);
    const Eigen::Vector2d aim((margin + (1.0 - 2.0 * margin) * unit.x()) * lens.width() - 0.5,
                              (margin + (1.0 - 2.0 * margin) * unit.y()) * lens.height() - 0.5);
    Eigen::Vector3d ray;
    if (!lens.Unproject(aim, &ray)) continue;
    // Board z (into the board) points away from the camera, tilted from the viewing ray (tilts
    // shrink with the pull too: a steep board may not fit above the table at all).
    const double tilt =
        (1.0 - pull) * DegToRad(rng.Uniform(options.min_tilt_deg, options.max_tilt_deg));
    const double phi =
        2.0 * std::numbers::pi * (tilt_turn + kTiltDirectionJitter * rng.Uniform(-1.0, 1.0));
    const Eigen::Vector3d z = Tilted(ray, tilt, phi);
    // Board x starts along the image x axis, then rolls about z.
    Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z * z.x();
    x = Eigen::AngleAxisd(DegToRad(rng.Uniform(-options.max_roll_deg, options.max_roll_deg)), z) *
        x.normalized();
    Eigen::Matrix3d camera_R_board;
    camera_R_board << x, z.cross(x), z;
    // The board is held above the table: each plate corner's height is linear in the distance
    // along the ray, which bounds the distance drawn (no rejection of poses in the table).
    const Eigen::Matrix3d& base_R_camera = cell.base_T_camera.linear();
    const double ray_down = (base_R_camera * ray).z();
    double max_distance = options.max_distance_mm;
    for (const Eigen::Vector3d& corner : plate_corners) {
      const double offset_z = (base_R_camera * camera_R_board * (corner - center_board)).z();
      const double room =
          cell.base_T_camera.translation().z() + offset_z - cell.table_z_mm - kTableClearanceMm;
      if (room <= 0.0) max_distance = -1.0;  // the corner is below the table at any distance
      if (ray_down < 0.0) max_distance = std::min(max_distance, room / -ray_down);
    }
    if (max_distance < options.min_distance_mm) continue;
    const double distance = rng.Uniform(options.min_distance_mm, max_distance);
    Eigen::Isometry3d camera_T_board = Eigen::Isometry3d::Identity();
    camera_T_board.linear() = camera_R_board;
    camera_T_board.translation() = distance * ray - camera_R_board * center_board;

    Scene scene = twin.EmptyScene();
    scene.base_T_board = cell.base_T_camera * camera_T_board;
    // A cheap bound first: corners projecting into the image, before occlusion by the arm.
    int in_image = 0;
    for (int id = 0; id < board.NumInnerCorners(); ++id) {
      Eigen::Vector2d uv;
      in_image += lens.Project(camera_T_board * board.CornerPoint(id), &uv) &&
                          lens.IsInImage(uv, corner_truth.corner_border_px)
                      ? 1
                      : 0;
    }
    if (in_image < std::min(options.min_visible_corners, best_visible + 1)) continue;
    if (rng.Chance(options.arm_probability))
      twin.PoseArm(&scene, RandomJointAngles(twin.robot(), rng));
    const int visible = ComputeTruth(scene, lens, corner_truth).NumVisibleCorners();
    if (visible >= options.min_visible_corners) return scene;
    if (visible > best_visible) {
      best_visible = visible;
      best = std::move(scene);
    }
  }
  if (!best) {
    throw Error(fmt::format(
        "calibration view: no board pose above the table with corners in view in {} attempts",
        options.max_attempts));
  }
  return *best;
}

namespace {

// Distractors: sizes [mm], how far beyond the plate's edge their centre lies [mm], the shade
// range of their colour (times a ball colour), and the attempts to place one in view.
constexpr double kRulerLengthMm = 300.0, kRulerWidthMm = 30.0, kRulerThicknessMm = 3.0;
constexpr double kLabelLengthMm = 50.0, kLabelWidthMm = 30.0, kLabelThicknessMm = 0.3;
constexpr double kLabelPrintLengthMm = 40.0, kLabelPrintWidthMm = 8.0;
constexpr double kPartLengthMm = 40.0, kPartWidthMm = 22.0, kPartHeightMm = 30.0;
constexpr double kBinSizeMm = 60.0, kBinHeightMm = 35.0, kBinWallMm = 3.0;
constexpr double kMinBeyondPlateMm = 8.0, kMaxBeyondPlateMm = 60.0;
// Coloured parts stand this far from the arm's base axis [mm].
constexpr double kPartMinRadiusMm = 55.0, kPartMaxRadiusMm = 80.0;
constexpr double kMinShade = 0.8, kMaxShade = 1.1;
constexpr int kDistractorAttempts = 50;
// A distractor keeps this clearance from every ball [mm].
constexpr double kBallClearanceMm = 2.0;
constexpr const char* kDistractorKinds[] = {"ruler", "label", "arm_part", "bin_wall"};

cell::Box FlatBox(const Eigen::Vector3d& center_base, double yaw, const Eigen::Vector3d& size) {
  cell::Box b;
  b.frame_T_box =
      Eigen::Translation3d(center_base) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  b.half_size = 0.5 * size;
  return b;
}

// Adds distractors of random kinds on the table beside the plate (or beside the arm's base for
// coloured parts), each fully clear of the balls and with its centre in the image.
void AddDistractors(const Twin& twin, int count, Rng& rng, Scene* scene) {
  const cell::WorkCell& cell = twin.cell();
  const Eigen::Isometry3d camera_T_base = cell.base_T_camera.inverse();
  std::vector<Eigen::Vector3d> colours;
  for (const auto& [name, rgb] : scene->appearance.balls) colours.push_back(rgb);
  auto in_view = [&](const Eigen::Vector3d& p_base) {
    Eigen::Vector2d px;
    return twin.lens().Project(camera_T_base * p_base, &px) && px.x() >= 0 && px.y() >= 0 &&
           px.x() < cell.camera.width() && px.y() < cell.camera.height();
  };
  // Tall distractors lean outward in the image: their height counts as clearance too.
  auto clear_of_balls = [&](const Eigen::Vector3d& c, double reach, double height) {
    for (const Ball& b : scene->balls) {
      if ((b.p_base - c).head<2>().norm() < b.radius_mm + reach + height + kBallClearanceMm) {
        return false;
      }
    }
    return true;
  };
  for (int i = 0; i < count; ++i) {
    const std::string kind = kDistractorKinds[rng.Index(std::size(kDistractorKinds))];
    const Eigen::Vector3d colour =
        rng.Uniform(kMinShade, kMaxShade) * colours[rng.Index(static_cast<int>(colours.size()))];
    for (int attempt = 0; attempt < kDistractorAttempts; ++attempt) {
      // A point beyond a random edge of the plate, and the yaw of that edge.
      const int side = rng.Index(4);
      const Eigen::Vector2d lo = cell.plate.min_mm, hi = cell.plate.max_mm;
      const double beyond = rng.Uniform(kMinBeyondPlateMm, kMaxBeyondPlateMm);
      Eigen::Vector2d p_board;
      bool along_x = true;
      switch (side) {
        case 0:
          p_board = {rng.Uniform(lo.x(), hi.x()), lo.y() - beyond};
          break;
        case 1:
          p_board = {rng.Uniform(lo.x(), hi.x()), hi.y() + beyond};
          break;
        case 2:
          p_board = {lo.x() - beyond, rng.Uniform(lo.y(), hi.y())};
          along_x = false;
          break;
        default:
          p_board = {hi.x() + beyond, rng.Uniform(lo.y(), hi.y())};
          along_x = false;
          break;
      }
      Eigen::Vector3d c = scene->base_T_board * Eigen::Vector3d(p_board.x(), p_board.y(), 0.0);
      c.z() = cell.table_z_mm;
      const Eigen::Vector3d edge_base =
          scene->base_T_board.linear() *
          (along_x ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
      const double edge_yaw = std::atan2(edge_base.y(), edge_base.x());
      std::vector<Distractor> parts;
      double reach = 0.0;
      if (kind == "ruler") {
        // Lying along the plate's edge, beyond it by at least half its width.
        c +=
            (0.5 * kRulerWidthMm) *
            (c - scene->base_T_board * Eigen::Vector3d(p_board.x(), p_board.y(), 0.0)).normalized();
        c.z() = cell.table_z_mm + 0.5 * kRulerThicknessMm;
        parts.push_back({kind,
                         FlatBox(c, edge_yaw, {kRulerLengthMm, kRulerWidthMm, kRulerThicknessMm}),
                         colour});
        reach = 0.5 * std::hypot(kRulerLengthMm, kRulerWidthMm);
      } else if (kind == "label") {
        const double yaw = rng.Uniform(0.0, 2.0 * std::numbers::pi);
        c.z() = cell.table_z_mm + 0.5 * kLabelThicknessMm;
        parts.push_back({kind, FlatBox(c, yaw, {kLabelLengthMm, kLabelWidthMm, kLabelThicknessMm}),
                         scene->appearance.paper});
        Eigen::Vector3d print = c;
        print.z() += kLabelThicknessMm;
        parts.push_back(
            {kind,
             FlatBox(print, yaw, {kLabelPrintLengthMm, kLabelPrintWidthMm, kLabelThicknessMm}),
             colour});
        reach = 0.5 * std::hypot(kLabelLengthMm, kLabelWidthMm);
      } else if (kind == "arm_part") {
        // Beside the arm's base column, off the printed sheet, standing on the plate or the
        // table.
        const double phi = rng.Uniform(0.0, 2.0 * std::numbers::pi);
        const double radius = rng.Uniform(kPartMinRadiusMm, kPartMaxRadiusMm);
        c = Eigen::Vector3d(radius * std::cos(phi), radius * std::sin(phi), 0.0);
        reach = 0.5 * std::hypot(kPartLengthMm, kPartWidthMm);
        const Eigen::Vector3d on_board = scene->base_T_board.inverse() * c;
        const Eigen::Vector2d sheet_lo = cell.board.MinCorner(), sheet_hi = cell.board.MaxCorner();
        if (on_board.x() > sheet_lo.x() - reach && on_board.x() < sheet_hi.x() + reach &&
            on_board.y() > sheet_lo.y() - reach && on_board.y() < sheet_hi.y() + reach) {
          continue;
        }
        const bool over_plate = on_board.x() >= cell.plate.min_mm.x() - reach &&
                                on_board.x() <= cell.plate.max_mm.x() + reach &&
                                on_board.y() >= cell.plate.min_mm.y() - reach &&
                                on_board.y() <= cell.plate.max_mm.y() + reach;
        const double ground =
            over_plate
                ? (scene->base_T_board * Eigen::Vector3d(on_board.x(), on_board.y(), 0.0)).z()
                : cell.table_z_mm;
        c.z() = ground + 0.5 * kPartHeightMm;
        parts.push_back(
            {kind, FlatBox(c, phi, {kPartLengthMm, kPartWidthMm, kPartHeightMm}), colour});
      } else {
        // A coloured bin: four walls around a square, open at the top.
        const double yaw = edge_yaw;
        const Eigen::Matrix3d r =
            Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const double off = 0.5 * (kBinSizeMm - kBinWallMm);
        for (int w = 0; w < 4; ++w) {
          const Eigen::Vector3d dir = r * (w < 2 ? Eigen::Vector3d((w == 0 ? 1 : -1), 0, 0)
                                                 : Eigen::Vector3d(0, (w == 2 ? 1 : -1), 0));
          const Eigen::Vector3d wc = c + off * dir + Eigen::Vector3d(0, 0, 0.5 * kBinHeightMm);
          const Eigen::Vector3d size = w < 2
                                           ? Eigen::Vector3d(kBinWallMm, kBinSizeMm, kBinHeightMm)
                                           : Eigen::Vector3d(kBinSizeMm, kBinWallMm, kBinHeightMm);
          parts.push_back({kind, FlatBox(wc, yaw, size), colour});
        }
        reach = 0.5 * std::sqrt(2.0) * kBinSizeMm;
      }
      double height = 0.0;
      for (const Distractor& d : parts) height = std::max(height, 2.0 * d.box.half_size.z());
      if (!in_view(c) || !clear_of_balls(c, reach, height)) continue;
      scene->distractors.insert(scene->distractors.end(), parts.begin(), parts.end());
      break;
    }
  }
}

// A salt for the variety's own random stream.
constexpr uint64_t kVarietySalt = 0x9E3779B97F4A7C15ULL;

}  // namespace

Scene SampleBallScene(const Twin& twin, const BallSceneOptions& options, uint64_t seed) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("ball scene options: " + why);
  Rng rng(seed);
  Rng variety(seed ^ kVarietySalt);
  const cell::WorkCell& cell = twin.cell();
  const cell::Board& board = cell.board;
  Scene scene = twin.EmptyScene();
  // The radius of the next ball, and its shade.
  auto radius_of = [&](const std::string& color) {
    if (options.radii_mm.empty()) return cell.BallRadius(color);
    return options.radii_mm[variety.Index(static_cast<int>(options.radii_mm.size()))];
  };
  auto shade_of = [&](const std::string& color) -> std::optional<Eigen::Vector3d> {
    // A variant when the draw lands in the top variant_fraction of [0, 1).
    if (variety.Chance(1.0 - options.variant_fraction)) return std::nullopt;
    const auto it = scene.appearance.ball_variants.find(color);
    if (it == scene.appearance.ball_variants.end() || it->second.empty()) return std::nullopt;
    return it->second[variety.Index(static_cast<int>(it->second.size()))];
  };
  scene.lighting.level = rng.Uniform(options.min_light, options.max_light);
  const double tint = rng.Uniform(-options.max_tint, options.max_tint);
  scene.lighting.tint_rgb =
      scene.lighting.tint_rgb.cwiseProduct(Eigen::Vector3d(1.0 + tint, 1.0, 1.0 - tint));
  scene.lighting.lamp_base_mm.x() += rng.Uniform(-kLampWanderMm, kLampWanderMm);
  scene.lighting.lamp_base_mm.y() += rng.Uniform(-kLampWanderMm, kLampWanderMm);

  const double s = board.square_mm;
  auto add_on_board = [&](const std::string& color, double x, double y) {
    const double r = radius_of(color);
    scene.balls.push_back({color, r, cell.BallOnBoard(x, y, r), false, shade_of(color)});
  };
  if (options.grid) {
    int k = 0;
    for (int row = 0; row < board.InnerRows(); ++row) {
      for (int col = 0; col < board.InnerCols(); ++col, ++k) {
        add_on_board(options.colors[k % options.colors.size()], col * s, row * s);
      }
    }
  } else {
    std::vector<int> on_board;
    Scene probe = scene;  // no balls yet: for what the camera sees of a set-aside ball
    const motion::CollisionWorld obstacles = motion::MakeCollisionWorld(cell);
    for (int i = 0; i < options.balls; ++i) {
      const std::string& color = options.colors[rng.Index(static_cast<int>(options.colors.size()))];
      const double r = radius_of(color);
      const std::optional<Eigen::Vector3d> shade = shade_of(color);
      if (rng.Chance(options.off_board_fraction)) {
        // Already sorted: set aside in view beside the sheet, or in its bin when it has one,
        // else on the table beside the plate.
        const bool set_aside = rng.Chance(options.set_aside_fraction);
        const cell::Bin* bin = cell.FindBin(color);
        for (int attempt = 0; attempt < kPlacementAttempts; ++attempt) {
          Eigen::Vector3d p;
          if (set_aside) {
            const std::optional<Eigen::Vector3d> aside =
                SetAsidePosition(twin, &probe, obstacles, color, r, rng);
            if (!aside) continue;
            p = *aside;
          } else if (bin != nullptr) {
            const Eigen::Vector2d room =
                0.5 * bin->size_mm.head<2>() - Eigen::Vector2d::Constant(bin->wall_mm + r);
            p << bin->center_mm.x() + rng.Uniform(-1, 1) * std::max(0.0, room.x()),
                bin->center_mm.y() + rng.Uniform(-1, 1) * std::max(0.0, room.y()),
                cell.table_z_mm + bin->wall_mm + r;
            // A bin standing on the plate (the file stands bins on the table): the ball rests on
            // the plate's top face, which is above the bin's floor.
            const Eigen::Vector3d p_board = scene.base_T_board.inverse() * p;
            if (p_board.x() >= cell.plate.min_mm.x() && p_board.x() <= cell.plate.max_mm.x() &&
                p_board.y() >= cell.plate.min_mm.y() && p_board.y() <= cell.plate.max_mm.y()) {
              const Eigen::Vector3d top =
                  scene.base_T_board * Eigen::Vector3d(p_board.x(), p_board.y(), 0.0);
              p.z() = std::max(p.z(), top.z() + r);
            }
          } else {
            const double x = rng.Uniform(cell.plate.min_mm.x(), cell.plate.max_mm.x());
            const double y = cell.plate.max_mm.y() + r + rng.Uniform(2.0, 30.0);
            p = scene.base_T_board * Eigen::Vector3d(x, y, 0.0);
            p.z() = cell.table_z_mm + r;
          }
          if (!OverlapsAny(scene.balls, p, r)) {
            scene.balls.push_back({color, r, p, false, shade});
            break;
          }
        }
        continue;
      }
      for (int attempt = 0; attempt < kPlacementAttempts; ++attempt) {
        Eigen::Vector3d p;
        if (!on_board.empty() && rng.Chance(options.touching_fraction)) {
          const Ball& other = scene.balls[on_board[rng.Index(static_cast<int>(on_board.size()))]];
          const double phi = rng.Uniform(0.0, 2.0 * std::numbers::pi);
          const Eigen::Vector3d other_board = scene.base_T_board.inverse() * other.p_base;
          const double gap = other.radius_mm + r + kTouchGapMm;
          p = cell.BallOnBoard(other_board.x() + gap * std::cos(phi),
                               other_board.y() + gap * std::sin(phi), r);
        } else {
          p = cell.BallOnBoard(rng.Uniform(-s + r, board.InnerCols() * s - r),
                               rng.Uniform(-s + r, board.InnerRows() * s - r), r);
        }
        const Eigen::Vector3d p_board = scene.base_T_board.inverse() * p;
        const bool inside = p_board.x() >= -s + r && p_board.x() <= board.InnerCols() * s - r &&
                            p_board.y() >= -s + r && p_board.y() <= board.InnerRows() * s - r;
        // The board's top rows run under the arm's base: no ball stands inside its column.
        const bool in_column =
            scene.arm && (p - scene.arm->column.a).head<2>().norm() < scene.arm->column.radius + r;
        if (inside && !in_column && !OverlapsAny(scene.balls, p, r)) {
          on_board.push_back(static_cast<int>(scene.balls.size()));
          scene.balls.push_back({color, r, p, false, shade});
          break;
        }
      }
    }
    // The gripper hovering low over one ball, hiding part of it.
    if (!on_board.empty() && rng.Chance(options.gripper_probability)) {
      const Ball& target = scene.balls[on_board[rng.Index(static_cast<int>(on_board.size()))]];
      const double phi = rng.Uniform(0.0, 2.0 * std::numbers::pi);
      const double lateral = rng.Uniform(0.0, kHoverMaxLateralMm);
      const Eigen::Vector3d tool =
          target.p_base +
          Eigen::Vector3d(lateral * std::cos(phi), lateral * std::sin(phi),
                          target.radius_mm + rng.Uniform(kHoverMinAboveMm, kHoverMaxAboveMm));
      const motion::IkSummary ik = motion::SolveIk(twin.robot(), tool, twin.RestJointAngles());
      if (const motion::IkSolution* best = ik.Best()) twin.PoseArm(&scene, best->q);
    }
  }
  AddDistractors(twin, options.distractors, variety, &scene);
  return scene;
}

std::optional<Scene> SampleGripperScene(const Twin& twin, const GripperSequenceOptions& options,
                                        uint64_t seed) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("gripper sequence options: " + why);
  Rng rng(seed);
  const cell::WorkCell& cell = twin.cell();
  const double r = cell.BallRadius(options.color);
  const double board_top_z = cell.base_T_board.translation().z();
  for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
    const Eigen::Vector3d q = RandomJointAngles(twin.robot(), rng);
    const Eigen::Vector3d center = twin.HeldBallCenter(q);
    if (center.z() < board_top_z + std::max(options.min_height_mm, r)) continue;
    Scene scene = twin.EmptyScene();
    twin.PoseArm(&scene, q);
    scene.balls.push_back({options.color, r, center, true});
    const datasets::ImageTruth truth = ComputeTruth(scene, twin.lens());
    if (truth.balls[0].visible_fraction >= options.min_visible_fraction) return scene;
  }
  return std::nullopt;
}

}  // namespace pickplace::sim
