// Collision and clearance queries for the arm in a CollisionWorld: is a configuration valid,
// how much clearance does it have (with the gradient, for optimisation), and is a whole motion
// valid (continuous, not sampled).
//
//   CollisionChecker checker(model, world);
//   checker.IsValid(q);                       // joint limits and every margin
//   const ClearanceReport r = checker.Clearance(q);
//   if (r.clearance < 0) spdlog::info("{}", checker.Describe(r));   // "gripper vs bin red wall"
//   checker.IsMotionValid(q_a, q_b);          // the straight joint-space segment, exactly
//
// Valid: within the joint limits, every moving arm body (upper arm, forearm, gripper, held ball)
// at least `clearance` from every world object, non-adjacent arm bodies at least
// `self_clearance` apart (ArmCollisionSpec; the column is checked against the moving bodies
// only). Clearance is the smallest distance minus its margin: > 0 valid, <= 0 in collision.
//
// Motions are checked by conservative advancement: a motion that moves no point of a body farther
// than the body's clearance is free for it. How far a body moves over a piece is bounded from its
// lever arms about J1 and J2 at the piece's ends, capped by ArmCollisionModel::SweepRate
// (ArmCollisionModel::SweepLength). Pieces are bisected until each is certified from its two ends
// or a configuration in collision is found, breadth-first (a collision shows up early) unless the
// certified prefix is asked for. No resolution can let a thin obstacle through; the cost grows
// only where the arm passes close to something. World objects are rejected through a
// bounding-box hierarchy, then by box and sphere, before any exact distance.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "pickplace/motion/arm_collision_model.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/robot_model.h"

namespace pickplace::motion {

struct CollisionOptions {
  // Deepest bisection of a motion check: a piece 2^-depth of the motion that still cannot be
  // certified counts as in collision (it then passes within ~1e-10 mm of an obstacle).
  int max_bisection_depth = 40;
  // Check the non-adjacent arm-body pairs. Off only for a checker of some objects alone whose
  // arm-arm pairs another checker has already certified (a roadmap's per-query obstacles,
  // roadmap.h): it then answers for the world's objects and the joint limits only.
  bool self_collision = true;

  bool IsValid(std::string* why) const;
};

// What the arm is doing with the world's balls: one may be exempt (it is being grasped) and one
// may be held (it then moves with the tool point).
struct GraspState {
  int exempt_object = -1;    // index of a world object to ignore (the ball being picked), or -1
  double held_radius = 0.0;  // [mm] > 0: a ball of this radius is held at the tool point
};

// Which pair decides the clearance.
struct ClearanceReport {
  double clearance = 0.0;  // smallest (distance - margin) over all checked pairs [mm]
  double distance = 0.0;   // that pair's distance [mm] (<= 0: touching or overlapping)
  ArmBody body = ArmBody::kGripper;
  int object = -1;                        // world object index, or -1 for an arm-arm pair
  ArmBody other_body = ArmBody::kColumn;  // the other arm body when object == -1
  bool within_limits = true;              // q inside the joint limits
  Eigen::Vector3d point_arm = Eigen::Vector3d::Zero();    // closest point on `body` [mm]
  Eigen::Vector3d point_other = Eigen::Vector3d::Zero();  // closest point on the other [mm]
  // Unit direction from the other shape towards `body` along which the distance grows; zero
  // when they overlap without one.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

class CollisionChecker {
 public:
  CollisionChecker(const RobotModel& model, CollisionWorld world,
                   const CollisionOptions& options = CollisionOptions());
  CollisionChecker(const CollisionChecker&) = default;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  const RobotModel& robot() const { return arm_.robot(); }
  const ArmCollisionModel& arm() const { return arm_; }
  const CollisionWorld& world() const { return world_; }
  const CollisionOptions& options() const { return options_; }
  const GraspState& grasp() const { return grasp_; }
  void set_grasp(const GraspState& grasp);
  // An inactive object is ignored from now on (a ball that was picked and dropped in a bin).
  void SetObjectActive(int object, bool active);
  bool object_active(int object) const { return active_[object]; }

  // Within the joint limits and every margin.
  bool IsValid(const JointVector& q) const;
  // The pair that decides the clearance at q; exact over all pairs.
  ClearanceReport Clearance(const JointVector& q) const;
  // Clearance at q and, when `gradient` is non-null, its gradient with respect to q [mm/rad]
  // (from the deciding pair's closest points; zero where the shapes overlap without a direction).
  double ClearanceWithGradient(const JointVector& q, JointVector* gradient) const;
  // "gripper vs bin red wall +x: clearance -1.20 mm" etc.
  std::string Describe(const ClearanceReport& report) const;

  // The straight joint-space segment q_a -> q_b, continuously. Both ends must be within limits.
  bool IsMotionValid(const JointVector& q_a, const JointVector& q_b) const;
  // The same, and the largest fraction s in [0, 1] such that q_a + s' (q_b - q_a) is certified
  // valid for every s' <= s (s = 1 when the whole segment is valid).
  bool IsMotionValid(const JointVector& q_a, const JointVector& q_b, double* last_valid) const;

  // Any continuous motion q(t), t in [t0, t1], given by its position and, for any sub-interval,
  // a bound on each joint's speed |dq_j/dt| over it [rad per unit of t]. Returns whether it is
  // valid; `last_valid` (may be null) receives the end of the certified prefix.
  using CurvePosition = std::function<JointVector(double t)>;
  using CurveSpeedBound = std::function<JointVector(double t0, double t1)>;
  bool IsCurveValid(const CurvePosition& position, const CurveSpeedBound& speed_bound, double t0,
                    double t1, double* last_valid = nullptr) const;

 private:
  // A body against the world, or a pair of arm bodies: the unit the motion check certifies.
  struct Group {
    ArmBody body = ArmBody::kGripper;
    bool self = false;  // an arm-arm pair (body, other)
    ArmBody other = ArmBody::kColumn;
    double margin = 0.0;  // [mm]
    // A self pair's leading joints that move both bodies together (ArmCollisionModel::
    // SharedJoints): their travel leaves the pair's distance unchanged.
    int shared_joints = 0;
  };
  static constexpr int kMaxGroups = 9;
  using GroupValues = std::array<double, kMaxGroups>;
  using GroupMask = uint32_t;  // bit g: group g
  static_assert(kMaxGroups <= 32, "GroupMask holds a bit per group");
  // Per body at one configuration, upper bounds on the distance of its points from the J1 and
  // the J2 axis [mm]: the lever arms that make a motion's sweep bound configuration dependent.
  using Levers = std::array<std::array<double, 2>, kNumArmBodies>;

  void BuildGroups();
  bool Ignored(int object) const { return object == grasp_.exempt_object || !active_[object]; }
  // A posed arm body's bounding sphere and axis-aligned box (the box is the tighter one for the
  // long links, the sphere for the tilted gripper).
  struct BodyBound {
    Sphere sphere;
    Eigen::AlignedBox3d box;
  };
  // Whether an arm body inside `bound` is farther than `threshold` from object o [mm], by the
  // object's bounding sphere or its bounding box (false for unbounded objects).
  bool BoundBeyond(const BodyBound& bound, int o, double threshold) const;
  // Calls visit(o) for every unbounded object, then for each bounded one in a subtree of the
  // object hierarchy whose box is within threshold() of the body's box (threshold() is asked
  // again at every node: it shrinks as closer objects are found). visit returns false to stop;
  // then so does this.
  template <typename Threshold, typename Visit>
  bool VisitNear(const BodyBound& bound, const Threshold& threshold, const Visit& visit) const;
  // A bounding-volume hierarchy over the bounded objects: far groups (a bin's five boxes, the
  // mast's parts) are rejected with one box test.
  struct BvhNode {
    Eigen::AlignedBox3d box;
    int first = 0, count = 0;   // a leaf's objects: bvh_objects_[first, first + count)
    int left = -1, right = -1;  // children of an inner node
  };
  int BuildBvh(int first, int count);
  // A configuration the motion check evaluated, at curve parameter t: per group a lower bound on
  // its clearance, per body the lever arms.
  struct CurvePoint {
    double t = 0.0;
    GroupValues clearance{};  // [mm]
    Levers levers{};
  };
  // Evaluates the groups in `groups` at q: lower bounds on their clearances (+infinity for the
  // others), exact where below cap[g] (then min(cap, exact)), and the lever arms of those groups'
  // bodies (+infinity for the others).
  void GroupClearances(const JointVector& q, const GroupValues& cap, GroupMask groups,
                       CurvePoint* point) const;
  // How far each group's bodies can move over a motion whose joints travel at most `travel`
  // [rad], given the lever arms at one or both ends (`b` may be null) [mm].
  void SweepLengths(const JointVector& travel, const Levers& a, const Levers* b,
                    GroupValues* lengths) const;

  ArmCollisionModel arm_;
  CollisionWorld world_;
  CollisionOptions options_;
  GraspState grasp_;
  std::vector<Sphere> object_bounds_;
  std::vector<Eigen::AlignedBox3d> object_boxes_;  // axis-aligned bounds of bounded objects
  std::vector<bool> object_unbounded_;
  std::vector<int> unbounded_objects_;
  std::vector<int> bvh_objects_;  // bounded objects, in leaf order
  std::vector<BvhNode> bvh_;      // root first (empty without bounded objects)
  std::vector<bool> active_;
  std::vector<Group> groups_;
  std::array<JointVector, kNumArmBodies> body_rate_{};  // ArmCollisionModel::SweepRate per body
  std::array<double, kNumArmBodies> body_offset_{};     // ArmCollisionModel::PlaneOffset [mm]
};

}  // namespace pickplace::motion
