#include "pickplace/motion/collision_checker.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pickplace/core/error.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();
// A half-space normal must be a unit vector to this tolerance.
constexpr double kUnitTolerance = 1e-9;
// Smallest cap on a group's clearance in a motion check [mm]: a group that does not move still
// needs a positive clearance, and values this small are as good as exact for that.
constexpr double kMinCap = 1e-9;
// Deepest bisection a caller may ask for: 2^-60 of a motion is below double resolution.
constexpr int kMaxDepthLimit = 60;
// Points and pieces a motion check holds without reallocating (a median valid segment splits
// into ~17).
constexpr size_t kBreadthFirstReserve = 64;
// Objects per leaf of the object hierarchy: below this a box test costs about what it saves.
constexpr int kBvhLeafSize = 2;
// Stack of the hierarchy's traversal: a median-split tree over up to 2^32 objects.
constexpr int kMaxBvhDepth = 64;

bool AllFinite(const Vector3d& v) { return v.allFinite(); }

// Throws naming the object when its shape is malformed.
void ValidateShape(const CollisionObject& object, int index) {
  const auto fail = [&](const std::string& what) {
    throw Error(fmt::format("collision world: object {} '{}': {}", index, object.name, what));
  };
  struct Visitor {
    decltype(fail)& f;
    void operator()(const Sphere& s) const {
      if (!AllFinite(s.center) || !std::isfinite(s.radius) || s.radius < 0.0)
        f(fmt::format("sphere radius must be finite and >= 0, got {}", s.radius));
    }
    void operator()(const Capsule& c) const {
      if (!AllFinite(c.a) || !AllFinite(c.b) || !std::isfinite(c.radius) || c.radius < 0.0)
        f(fmt::format("capsule must be finite with radius >= 0, got radius {}", c.radius));
    }
    void operator()(const Box& b) const {
      if (!b.frame_T_box.matrix().allFinite() || !AllFinite(b.half_size) ||
          (b.half_size.array() < 0.0).any())
        f("box pose and half sizes must be finite, half sizes >= 0");
    }
    void operator()(const Cylinder& c) const {
      if (!c.frame_T_cylinder.matrix().allFinite() || !std::isfinite(c.radius) || c.radius < 0.0 ||
          !std::isfinite(c.half_length) || c.half_length < 0.0)
        f("cylinder pose, radius and half length must be finite and >= 0");
    }
    void operator()(const HalfSpace& h) const {
      if (!AllFinite(h.normal) || std::abs(h.normal.norm() - 1.0) > kUnitTolerance ||
          !std::isfinite(h.offset))
        f("half-space normal must be a unit vector and its offset finite");
    }
  };
  std::visit(Visitor{fail}, object.shape);
}

double SphereGap(const Sphere& a, const Sphere& b) {
  return (a.center - b.center).norm() - a.radius - b.radius;
}

// Whether two axis-aligned boxes are farther apart than `threshold` [mm] (squared, no square
// roots; disjoint boxes beat any negative threshold).
[[gnu::always_inline]] inline bool BoxesBeyond(const Eigen::AlignedBox3d& a,
                                               const Eigen::AlignedBox3d& b, double threshold) {
  const Vector3d gap = (a.min() - b.max()).cwiseMax(b.min() - a.max());
  const double gap_sq = gap.cwiseMax(0.0).squaredNorm();
  return gap_sq > 0.0 && (threshold < 0.0 || gap_sq > threshold * threshold);
}

// Distance of point p from the line through o along unit direction z [mm].
double AxisDistance(const Vector3d& p, const Vector3d& o, const Vector3d& z) {
  const Vector3d d = p - o;
  return (d - d.dot(z) * z).norm();
}

}  // namespace

bool CollisionOptions::IsValid(std::string* why) const {
  if (max_bisection_depth < 1 || max_bisection_depth > kMaxDepthLimit) {
    *why = fmt::format("max_bisection_depth must be in [1, {}], got {}", kMaxDepthLimit,
                       max_bisection_depth);
    return false;
  }
  return true;
}

CollisionChecker::CollisionChecker(const RobotModel& model, CollisionWorld world,
                                   const CollisionOptions& options)
    : arm_(model), world_(std::move(world)), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("CollisionOptions: " + why);
  for (int i = 0; i < world_.size(); ++i) {
    ValidateShape(world_.objects[i], i);
    object_bounds_.push_back(BoundingSphere(world_.objects[i].shape));
    object_boxes_.push_back(BoundingBox(world_.objects[i].shape));
    object_unbounded_.push_back(std::holds_alternative<HalfSpace>(world_.objects[i].shape));
  }
  active_.assign(world_.size(), true);
  for (int i = 0; i < world_.size(); ++i) {
    (object_unbounded_[i] ? unbounded_objects_ : bvh_objects_).push_back(i);
  }
  if (!bvh_objects_.empty()) BuildBvh(0, static_cast<int>(bvh_objects_.size()));
  BuildGroups();
}

int CollisionChecker::BuildBvh(int first, int count) {
  const int index = static_cast<int>(bvh_.size());
  bvh_.emplace_back();
  Eigen::AlignedBox3d box, centres;
  for (int k = first; k < first + count; ++k) {
    const Eigen::AlignedBox3d& b = object_boxes_[bvh_objects_[k]];
    box.extend(b);
    centres.extend(b.center());
  }
  bvh_[index].box = box;
  if (count <= kBvhLeafSize) {
    bvh_[index].first = first;
    bvh_[index].count = count;
    return index;
  }
  // Median split along the widest spread of the box centres.
  int axis = 0;
  centres.sizes().maxCoeff(&axis);
  const auto begin = bvh_objects_.begin() + first;
  std::nth_element(begin, begin + count / 2, begin + count, [&](int a, int b) {
    return object_boxes_[a].center()[axis] < object_boxes_[b].center()[axis];
  });
  const int left = BuildBvh(first, count / 2);
  const int right = BuildBvh(first + count / 2, count - count / 2);
  bvh_[index].left = left;
  bvh_[index].right = right;
  return index;
}

template <typename Threshold, typename Visit>
bool CollisionChecker::VisitNear(const BodyBound& bound, const Threshold& threshold,
                                 const Visit& visit) const {
  for (int o : unbounded_objects_) {
    if (!visit(o)) return false;
  }
  if (bvh_.empty()) return true;
  std::array<int, kMaxBvhDepth> stack;
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const BvhNode& node = bvh_[stack[--top]];
    if (BoxesBeyond(bound.box, node.box, threshold())) continue;
    if (node.left < 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        if (!visit(bvh_objects_[k])) return false;
      }
      continue;
    }
    stack[top++] = node.right;
    stack[top++] = node.left;
  }
  return true;
}

void CollisionChecker::set_grasp(const GraspState& grasp) {
  if (grasp.exempt_object < -1 || grasp.exempt_object >= world_.size()) {
    throw Error(fmt::format("grasp: exempt object {} is not in the world ({} objects)",
                            grasp.exempt_object, world_.size()));
  }
  if (!std::isfinite(grasp.held_radius) || grasp.held_radius < 0.0) {
    throw Error(
        fmt::format("grasp: held radius must be finite and >= 0, got {} mm", grasp.held_radius));
  }
  grasp_ = grasp;
  BuildGroups();
}

void CollisionChecker::SetObjectActive(int object, bool active) {
  if (object < 0 || object >= world_.size()) {
    throw Error(fmt::format("collision world: no object {} ({} objects)", object, world_.size()));
  }
  active_[object] = active;
}

void CollisionChecker::BuildGroups() {
  groups_.clear();
  const ArmCollisionSpec& spec = arm_.spec();
  const double held = grasp_.held_radius;
  const bool holding = held > 0.0;
  for (int b = 0; b < kNumArmBodies; ++b) {
    body_rate_[b] = arm_.SweepRate(ArmBody(b), held);
    body_offset_[b] = arm_.PlaneOffset(ArmBody(b), held);
  }
  const auto world_group = [&](ArmBody body) {
    groups_.push_back(Group{body, false, body, spec.clearance, 0});
  };
  // Arm-arm pairs: both bodies may move, so their sweeps over the joints they do not share add
  // up (SweepLengths).
  const auto self_group = [&](ArmBody a, ArmBody b) {
    if (!options_.self_collision) return;
    groups_.push_back(Group{a, true, b, spec.self_clearance, arm_.SharedJoints(a, b)});
  };
  world_group(ArmBody::kUpperArm);
  world_group(ArmBody::kForearm);
  world_group(ArmBody::kGripper);
  if (holding) world_group(ArmBody::kHeld);
  // Adjacent bodies (column-upper arm, upper arm-forearm, forearm-gripper, gripper-held ball)
  // touch by construction and are not checked.
  self_group(ArmBody::kGripper, ArmBody::kColumn);
  self_group(ArmBody::kGripper, ArmBody::kUpperArm);
  self_group(ArmBody::kForearm, ArmBody::kColumn);
  if (holding) {
    self_group(ArmBody::kHeld, ArmBody::kColumn);
    self_group(ArmBody::kHeld, ArmBody::kUpperArm);
  }
}

bool CollisionChecker::IsValid(const JointVector& q) const {
  if (!robot().WithinLimits(q, kJointLimitTolerance)) return false;
  const PosedArm arm = arm_.Pose(q, grasp_.held_radius);
  for (const Group& g : groups_) {
    const Shape shape = arm.Body(g.body);
    const BodyBound bound{arm.Bound(g.body), BoundingBox(shape)};
    if (g.self) {
      if (SphereGap(bound.sphere, arm.Bound(g.other)) > g.margin) continue;
      if (ShapeGap(shape, arm.Body(g.other)) <= g.margin) return false;
      continue;
    }
    const bool free = VisitNear(
        bound, [&] { return g.margin; },
        [&](int o) {
          if (Ignored(o) || BoundBeyond(bound, o, g.margin)) return true;
          return ShapeGap(shape, world_.objects[o].shape) > g.margin;
        });
    if (!free) return false;
  }
  return true;
}

bool CollisionChecker::BoundBeyond(const BodyBound& bound, int o, double threshold) const {
  if (object_unbounded_[o]) return false;
  const Eigen::AlignedBox3d& box = object_boxes_[o];
  if (BoxesBeyond(bound.box, box, threshold)) return true;
  // gap > threshold  <=>  |d| > threshold + radius.
  const Sphere& sphere = bound.sphere;
  const double reach = threshold + sphere.radius;
  if (reach < 0.0) return true;
  const Vector3d outside = sphere.center - sphere.center.cwiseMax(box.min()).cwiseMin(box.max());
  if (outside.squaredNorm() > reach * reach) return true;
  const double sphere_reach = reach + object_bounds_[o].radius;
  return (sphere.center - object_bounds_[o].center).squaredNorm() > sphere_reach * sphere_reach;
}

void CollisionChecker::GroupClearances(const JointVector& q, const GroupValues& cap,
                                       GroupMask groups, CurvePoint* point) const {
  GroupValues* out = &point->clearance;
  Levers* levers = &point->levers;
  const PosedArm arm = arm_.Pose(q, grasp_.held_radius);
  // Each body's shape, bounds and lever arms once (several groups share a body), for the bodies
  // of the groups asked for alone: deep in a motion check one group is left, and the pieces that
  // read this point ask for no other (their groups are a subset of the ones asked for here).
  std::array<bool, kNumArmBodies> needed{};
  for (size_t gi = 0; gi < groups_.size(); ++gi) {
    if (!(groups & (GroupMask{1} << gi))) continue;
    needed[static_cast<int>(groups_[gi].body)] = true;
    if (groups_[gi].self) needed[static_cast<int>(groups_[gi].other)] = true;
  }
  std::array<Shape, kNumArmBodies> shapes;
  std::array<BodyBound, kNumArmBodies> bounds;
  for (int b = 0; b < kNumArmBodies; ++b) {
    if (!needed[b]) continue;
    shapes[b] = arm.Body(ArmBody(b));
    bounds[b] = {arm.Bound(ArmBody(b)), BoundingBox(shapes[b])};
  }
  for (size_t gi = 0; gi < groups_.size(); ++gi) {
    if (!(groups & (GroupMask{1} << gi))) {  // not asked for: +infinity
      (*out)[gi] = kInf;
      continue;
    }
    const Group& g = groups_[gi];
    const Shape& shape = shapes[static_cast<int>(g.body)];
    const BodyBound& bound = bounds[static_cast<int>(g.body)];
    // The gripper box's exact distances need GJK: its bounding sphere's closed-form distance to
    // the object is a tighter lower bound than the bounding-volume gap, and far cheaper.
    const bool refine_bound = g.body == ArmBody::kGripper;
    double best = cap[gi];
    if (g.self) {
      if (SphereGap(bound.sphere, bounds[static_cast<int>(g.other)].sphere) - g.margin < best) {
        best = std::min(best, ShapeGap(shape, shapes[static_cast<int>(g.other)]) - g.margin);
      }
    } else {
      const auto consider = [&](int o) {
        if (Ignored(o)) return;
        if (BoundBeyond(bound, o, best + g.margin)) return;
        if (refine_bound && ShapeGap(bound.sphere, world_.objects[o].shape) - g.margin >= best) {
          return;
        }
        best = std::min(best, ShapeGap(shape, world_.objects[o].shape) - g.margin);
      };
      VisitNear(
          bound, [&] { return best + g.margin; },
          [&](int o) {
            consider(o);
            return true;
          });
    }
    (*out)[gi] = best;
  }
  // Every point of a body lies within its bounding sphere: the sphere's centre's distance from
  // an axis plus its radius bounds the points' distances from it.
  const Isometry3<double>& j1 = arm.frames[1];  // J1 turns about T1's z, J2 about T2's
  const Isometry3<double>& j2 = arm.frames[2];
  for (int b = 0; b < kNumArmBodies; ++b) {
    if (!needed[b]) {  // unknown: SweepLengths falls back on the body's SweepRate
      (*levers)[b] = {kInf, kInf};
      continue;
    }
    const Sphere& s = bounds[b].sphere;
    (*levers)[b] = {AxisDistance(s.center, j1.translation(), j1.linear().col(2)) + s.radius,
                    AxisDistance(s.center, j2.translation(), j2.linear().col(2)) + s.radius};
  }
}

void CollisionChecker::SweepLengths(const JointVector& travel, const Levers& a, const Levers* b,
                                    GroupValues* lengths) const {
  // A point's distance from the J2 axis changes only when J3 moves it (J1 and J2 turn the axis
  // with it or about it), its distance from the J1 axis only when J2 or J3 do; so over the motion
  // the lever arms stay within their values at an end plus what the later joints can add. The
  // configuration-independent rates (SweepRate) bound them as well.
  std::array<double, kNumArmBodies> body_length{};
  std::array<JointVector, kNumArmBodies> levers;  // per body, its points' distances from the axes
  for (int k = 0; k < kNumArmBodies; ++k) {
    const JointVector& rate = body_rate_[k];
    double lever1 = a[k][0], lever2 = a[k][1];
    if (b != nullptr) {
      lever1 = std::min(lever1, (*b)[k][0]);
      lever2 = std::min(lever2, (*b)[k][1]);
    }
    const double r3 = rate[2];
    const double r2 = std::min(rate[1], lever2 + r3 * travel[2]);
    const double r1 = std::min(rate[0], lever1 + r2 * travel[1] + r3 * travel[2]);
    levers[k] = JointVector(r1, r2, r3);
    body_length[k] = ArmCollisionModel::SweepLength(levers[k], travel, body_offset_[k]);
  }
  for (size_t g = 0; g < groups_.size(); ++g) {
    const Group& group = groups_[g];
    const int body = static_cast<int>(group.body);
    double length = body_length[body];
    if (group.self) {
      const int other = static_cast<int>(group.other);
      if (group.shared_joints == 0) {
        length += body_length[other];
      } else {
        // Seen from the body the shared joints carry both with, the pair moves only by the
        // later joints (the triangle inequality's sum: J1 is not among them).
        length = 0.0;
        for (int j = group.shared_joints; j < kNumJoints; ++j) {
          length += (levers[body][j] + levers[other][j]) * travel[j];
        }
      }
    }
    (*lengths)[g] = std::max(length, kMinCap);
  }
}

ClearanceReport CollisionChecker::Clearance(const JointVector& q) const {
  ClearanceReport report;
  report.clearance = kInf;
  report.distance = kInf;
  report.within_limits = robot().WithinLimits(q, kJointLimitTolerance);
  const PosedArm arm = arm_.Pose(q, grasp_.held_radius);
  const auto consider = [&](const Group& g, int object, const ShapeDistanceResult& r) {
    const double clearance = r.distance - g.margin;
    if (clearance >= report.clearance) return;
    report.clearance = clearance;
    report.distance = r.distance;
    report.body = g.body;
    report.object = object;
    report.other_body = g.other;
    report.point_arm = r.point_a;
    report.point_other = r.point_b;
    report.normal = r.normal;
  };
  for (const Group& g : groups_) {
    const Shape shape = arm.Body(g.body);
    const BodyBound bound{arm.Bound(g.body), BoundingBox(shape)};
    if (g.self) {
      consider(g, -1, ShapeDistance(shape, arm.Body(g.other)));
      continue;
    }
    VisitNear(
        bound, [&] { return report.clearance + g.margin; },
        [&](int o) {
          // A pair whose bounding volumes are farther apart than the best so far cannot decide.
          if (Ignored(o) || BoundBeyond(bound, o, report.clearance + g.margin)) return true;
          consider(g, o, ShapeDistance(shape, world_.objects[o].shape));
          return true;
        });
  }
  return report;
}

double CollisionChecker::ClearanceWithGradient(const JointVector& q, JointVector* gradient) const {
  const ClearanceReport r = Clearance(q);
  if (gradient != nullptr) {
    gradient->setZero();
    if (r.normal.squaredNorm() > 0.0) {
      const PosedArm arm = arm_.Pose(q, grasp_.held_radius);
      Eigen::Matrix3d J = arm.PointJacobian(r.body, r.point_arm);
      if (r.object < 0) J -= arm.PointJacobian(r.other_body, r.point_other);
      *gradient = J.transpose() * r.normal;
    }
  }
  return r.clearance;
}

std::string CollisionChecker::Describe(const ClearanceReport& report) const {
  const std::string other =
      report.object >= 0 ? fmt::format("{} '{}'", ToString(world_.objects[report.object].kind),
                                       world_.objects[report.object].name)
                         : std::string(ToString(report.other_body));
  return fmt::format("{} vs {}: clearance {:.2f} mm (distance {:.2f} mm){}", ToString(report.body),
                     other, report.clearance, report.distance,
                     report.within_limits ? "" : ", outside the joint limits");
}

bool CollisionChecker::IsMotionValid(const JointVector& q_a, const JointVector& q_b) const {
  return IsMotionValid(q_a, q_b, nullptr);
}

bool CollisionChecker::IsMotionValid(const JointVector& q_a, const JointVector& q_b,
                                     double* last_valid) const {
  const JointVector delta = q_b - q_a;
  const JointVector speed = delta.cwiseAbs();
  return IsCurveValid([&](double s) -> JointVector { return q_a + s * delta; },
                      [&](double, double) { return speed; }, 0.0, 1.0, last_valid);
}

bool CollisionChecker::IsCurveValid(const CurvePosition& position,
                                    const CurveSpeedBound& speed_bound, double t0, double t1,
                                    double* last_valid) const {
  const GroupMask groups = (GroupMask{1} << groups_.size()) - 1;
  // A piece between two evaluated points, by their indices in `points`: small to queue, each
  // point evaluated once and read by the two pieces it ends.
  struct Piece {
    int a, b;
    int depth;
    // The groups not certified over the piece yet: a group certified over a piece is free over
    // its halves, so the midpoints below skip it (most pieces deep in a check have one group
    // near an object and the others far).
    GroupMask pending;
  };
  const int n = static_cast<int>(groups_.size());
  const auto travel = [&](double a, double b) -> JointVector {
    return speed_bound(a, b) * (b - a);
  };
  const auto any_in_collision = [&](const GroupValues& c) {
    for (int g = 0; g < n; ++g) {
      if (!(c[g] > 0.0)) return true;
    }
    return false;
  };
  if (last_valid != nullptr) *last_valid = t0;

  std::vector<CurvePoint> points;
  std::vector<Piece> queue;
  points.reserve(kBreadthFirstReserve);

  // The caps only limit where clearances must be exact: any bound of the sweep will do.
  GroupValues lengths{};
  Levers global{};
  for (auto& lever : global) lever = {kInf, kInf};
  SweepLengths(travel(t0, t1), global, nullptr, &lengths);
  points.resize(2);
  points[0].t = t0;
  points[1].t = t1;
  GroupClearances(position(t0), lengths, groups, &points[0]);
  if (any_in_collision(points[0].clearance)) return false;
  GroupClearances(position(t1), lengths, groups, &points[1]);
  if (any_in_collision(points[1].clearance)) return false;
  const Piece root{0, 1, 0, groups};

  // With a certified prefix to report: depth-first, left half first, so pieces are certified in
  // order along t. Without: breadth-first, so the midpoints are evaluated coarse to fine and a
  // collision anywhere shows up after a few evaluations instead of after certifying everything
  // before it. A valid motion costs the same either way (the same pieces are split).
  const bool in_order = last_valid != nullptr;
  std::array<Piece, kMaxDepthLimit + 2> stack;
  int top = 0;
  size_t head = 0;
  if (in_order) {
    stack[top++] = root;
  } else {
    queue.reserve(kBreadthFirstReserve);
    queue.push_back(root);
  }
  while (in_order ? top > 0 : head < queue.size()) {
    Piece piece = in_order ? stack[--top] : queue[head++];
    const CurvePoint& pa = points[piece.a];
    const CurvePoint& pb = points[piece.b];
    SweepLengths(travel(pa.t, pb.t), pa.levers, &pb.levers, &lengths);
    for (int g = 0; g < n; ++g) {
      if (lengths[g] < pa.clearance[g] + pb.clearance[g]) piece.pending &= ~(GroupMask{1} << g);
    }
    if (piece.pending == 0) {
      if (last_valid != nullptr) *last_valid = pb.t;
      continue;
    }
    if (piece.depth >= options_.max_bisection_depth) return false;
    const double tm = 0.5 * (pa.t + pb.t);
    // A clearance at tm as large as both halves' sweeps certifies them whatever the ends give.
    GroupValues left_sweep{}, right_sweep{};
    SweepLengths(travel(pa.t, tm), pa.levers, nullptr, &left_sweep);
    SweepLengths(travel(tm, pb.t), pb.levers, nullptr, &right_sweep);
    for (int g = 0; g < n; ++g) lengths[g] = std::max(left_sweep[g], right_sweep[g]);
    const int m = static_cast<int>(points.size());
    points.emplace_back().t = tm;
    GroupClearances(position(tm), lengths, piece.pending, &points[m]);
    if (any_in_collision(points[m].clearance)) return false;
    const Piece left{piece.a, m, piece.depth + 1, piece.pending};
    const Piece right{m, piece.b, piece.depth + 1, piece.pending};
    if (in_order) {
      stack[top++] = right;
      stack[top++] = left;
    } else {
      queue.push_back(left);
      queue.push_back(right);
    }
  }
  return true;
}

}  // namespace pickplace::motion
