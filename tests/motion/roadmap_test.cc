// The roadmap of the static lab cell and its lazy search for queries with added obstacles: what
// the build certifies (checked densely and independently), which query worlds it covers, that
// every path it returns is valid in the whole query world, each non-success status from a case
// built for it, and OmplPlanner's use of it.
#include "pickplace/motion/roadmap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <utility>

#include "pickplace/core/error.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/ompl_planner.h"
#include "pickplace/testing/motion_worlds.h"
#include "pickplace/testing/test_support.h"
#include "planning_support.h"

namespace pickplace::motion {
namespace {

using testing::DenselyValid;

// A small roadmap keeps the dense checks of every edge affordable (the default has 1000 nodes).
constexpr int kTestNodes = 300;
constexpr int kTestNeighbors = 8;
constexpr int kQueries = 200;
constexpr int kMaxExtraObstacles = 10;
// Generous: the tests are about validity, planning_benchmark about speed [s].
constexpr double kBudget = 1.0 * pickplace::testing::kTimeScale;

const RobotModel& Model() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

RoadmapOptions TestOptions() {
  RoadmapOptions options;
  options.nodes = kTestNodes;
  options.neighbors = kTestNeighbors;
  return options;
}

const std::shared_ptr<const Roadmap>& LabRoadmap() {
  static const std::shared_ptr<const Roadmap> roadmap =
      Roadmap::Build(CollisionChecker(Model(), testing::LabWorld()), TestOptions());
  return roadmap;
}

// A ball as the lab's (config/colors.yaml: radius_mm 10) [mm].
constexpr double kHeldRadius = 10.0;

// The lab roadmap built holding a ball: for carrying motions.
const std::shared_ptr<const Roadmap>& HeldBallRoadmap() {
  static const std::shared_ptr<const Roadmap> roadmap = [] {
    CollisionChecker cell(Model(), testing::LabWorld());
    cell.set_grasp({-1, kHeldRadius});
    return Roadmap::Build(cell, TestOptions());
  }();
  return roadmap;
}

// The lab world with `extras` random obstacles appended (what a roadmap of the lab covers).
std::shared_ptr<CollisionChecker> QueryChecker(int extras, std::mt19937_64& rng) {
  CollisionWorld world = testing::LabWorld();
  testing::AddRandomObstacles(&world, extras, rng);
  return std::make_shared<CollisionChecker>(Model(), std::move(world));
}

TEST(RoadmapTest, BuildCertifiesEveryNodeAndEdge) {
  const CollisionChecker cell(Model(), testing::LabWorld());
  RoadmapSummary summary;
  const std::shared_ptr<const Roadmap> roadmap = Roadmap::Build(cell, TestOptions(), &summary);
  EXPECT_EQ(summary.nodes, kTestNodes);
  EXPECT_EQ(roadmap->num_nodes(), kTestNodes);
  EXPECT_GE(summary.samples, kTestNodes);
  EXPECT_EQ(summary.edges, roadmap->num_edges());
  EXPECT_LE(summary.edges, summary.candidate_edges);
  // At least every node's nearest neighbour pairs are candidates, at most all k of them.
  EXPECT_GE(summary.candidate_edges, kTestNodes / 2);
  EXPECT_LE(summary.candidate_edges, kTestNodes * kTestNeighbors);
  EXPECT_GE(summary.components, 1);
  EXPECT_LE(summary.largest_component, kTestNodes);
  // The lab cell's free space is one piece, and the roadmap says so.
  EXPECT_GT(summary.largest_component, kTestNodes * 9 / 10) << summary.BriefReport();

  std::string why;
  for (int i = 0; i < roadmap->num_nodes(); ++i) {
    ASSERT_TRUE(cell.IsValid(roadmap->node(i))) << "node " << i;
  }
  std::vector<int> degree(roadmap->num_nodes(), 0);
  for (int e = 0; e < roadmap->num_edges(); ++e) {
    const Roadmap::Edge& edge = roadmap->edge(e);
    ASSERT_LT(edge.a, edge.b);
    EXPECT_NEAR(edge.length, (roadmap->node(edge.a) - roadmap->node(edge.b)).norm(), 1e-12);
    ASSERT_TRUE(DenselyValid(cell, {roadmap->node(edge.a), roadmap->node(edge.b)},
                             PathCurve::kLinear, &why))
        << "edge " << e << ": " << why;
    ++degree[edge.a];
    ++degree[edge.b];
  }
  // The adjacency lists every edge at both of its nodes.
  for (int i = 0; i < roadmap->num_nodes(); ++i) {
    EXPECT_EQ(roadmap->incidence_end(i) - roadmap->incidence_begin(i), degree[i]);
    for (const Roadmap::Incidence* it = roadmap->incidence_begin(i);
         it != roadmap->incidence_end(i); ++it) {
      const Roadmap::Edge& edge = roadmap->edge(it->edge);
      EXPECT_TRUE((edge.a == i && edge.b == it->neighbor) ||
                  (edge.b == i && edge.a == it->neighbor));
    }
  }
}

// Built holding a ball, the roadmap certifies the ball too, and covers a ball as large or
// smaller, or none.
TEST(RoadmapTest, AHeldBallRoadmapCertifiesTheBallAndCoversSmallerOnes) {
  const Roadmap& roadmap = *HeldBallRoadmap();
  EXPECT_EQ(roadmap.held_radius(), kHeldRadius);
  EXPECT_EQ(LabRoadmap()->held_radius(), 0.0);
  CollisionChecker held(Model(), testing::LabWorld());
  held.set_grasp({-1, kHeldRadius});
  for (int i = 0; i < roadmap.num_nodes(); ++i) {
    ASSERT_TRUE(held.IsValid(roadmap.node(i))) << "node " << i;
  }
  std::string why;
  constexpr int kEdgeStride = 7;  // a sample of the edges keeps the dense checks affordable
  for (int e = 0; e < roadmap.num_edges(); e += kEdgeStride) {
    const Roadmap::Edge& edge = roadmap.edge(e);
    ASSERT_TRUE(
        DenselyValid(held, {roadmap.node(edge.a), roadmap.node(edge.b)}, PathCurve::kLinear, &why))
        << "edge " << e << ": " << why;
  }
  // Covers: no ball, a smaller one, the same; not a larger one (nor the empty-handed roadmap a
  // ball at all).
  CollisionChecker query(Model(), testing::LabWorld());
  for (const double radius : {0.0, kHeldRadius / 2, kHeldRadius}) {
    query.set_grasp({-1, radius});
    EXPECT_TRUE(roadmap.Covers(query, &why)) << radius << " mm: " << why;
  }
  query.set_grasp({-1, kHeldRadius + 0.5});
  EXPECT_FALSE(roadmap.Covers(query, &why));
  EXPECT_NE(why.find("larger than the roadmap's"), std::string::npos) << why;
  query.set_grasp({-1, kHeldRadius / 2});
  EXPECT_FALSE(LabRoadmap()->Covers(query, &why));
  EXPECT_NE(why.find("holds a ball"), std::string::npos) << why;
}

TEST(RoadmapTest, BuildIsDeterministicAndNearestIsExact) {
  const CollisionChecker cell(Model(), testing::LabWorld());
  RoadmapOptions options = TestOptions();
  options.nodes = 100;
  const auto a = Roadmap::Build(cell, options);
  const auto b = Roadmap::Build(cell, options);
  ASSERT_EQ(a->num_nodes(), b->num_nodes());
  ASSERT_EQ(a->num_edges(), b->num_edges());
  for (int i = 0; i < a->num_nodes(); ++i) EXPECT_EQ(a->node(i), b->node(i));
  options.seed += 1;
  const auto c = Roadmap::Build(cell, options);
  EXPECT_NE(a->node(0), c->node(0));

  std::mt19937_64 rng(pickplace::testing::TestSeed());
  std::vector<int> nearest, order(a->num_nodes());
  for (int trial = 0; trial < 60; ++trial) {
    const JointVector q = testing::RandomWithinLimits(Model(), rng);
    // Few, more than the options allow (64), and more than there are nodes.
    const int k = trial < 50 ? 1 + trial % 20 : (trial < 55 ? 65 + trial : a->num_nodes() + trial);
    a->Nearest(q, k, &nearest);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
      return (a->node(x) - q).squaredNorm() < (a->node(y) - q).squaredNorm();
    });
    ASSERT_EQ(static_cast<int>(nearest.size()), std::min(k, a->num_nodes())) << "k " << k;
    for (int i = 0; i < std::min(k, a->num_nodes()); ++i) {
      EXPECT_DOUBLE_EQ((a->node(nearest[i]) - q).squaredNorm(),
                       (a->node(order[i]) - q).squaredNorm());
    }
  }
}

TEST(RoadmapTest, CoversOnlyTheSameArmAndWorldsThatStartWithItsObjects) {
  const Roadmap& roadmap = *LabRoadmap();
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 1);
  std::string why;
  EXPECT_TRUE(roadmap.Covers(*QueryChecker(0, rng), &why)) << why;
  EXPECT_TRUE(roadmap.Covers(*QueryChecker(kMaxExtraObstacles, rng), &why)) << why;

  // An object missing, or one moved by a micrometre.
  CollisionWorld fewer = testing::LabWorld();
  fewer.objects.pop_back();
  EXPECT_FALSE(roadmap.Covers(CollisionChecker(Model(), fewer), &why));
  EXPECT_NE(why.find("fewer"), std::string::npos) << why;
  CollisionWorld moved = testing::LabWorld();
  const int o = moved.size() - 1;
  std::visit(
      [](auto& shape) {
        using T = std::decay_t<decltype(shape)>;
        if constexpr (std::is_same_v<T, Sphere>) shape.center.x() += 1e-3;
        if constexpr (std::is_same_v<T, Capsule>) shape.a.x() += 1e-3;
        if constexpr (std::is_same_v<T, Box>) shape.frame_T_box.translation().x() += 1e-3;
        if constexpr (std::is_same_v<T, Cylinder>) shape.frame_T_cylinder.translation().x() += 1e-3;
        if constexpr (std::is_same_v<T, HalfSpace>) shape.offset += 1e-3;
      },
      moved.objects[o].shape);
  EXPECT_FALSE(roadmap.Covers(CollisionChecker(Model(), moved), &why));
  EXPECT_NE(why.find(moved.objects[o].name), std::string::npos) << why;

  // A larger margin, or a held ball.
  RobotDescription wider = Model().description();
  wider.collision.clearance += 1.0;
  EXPECT_FALSE(roadmap.Covers(CollisionChecker(RobotModel(wider), testing::LabWorld()), &why));
  EXPECT_NE(why.find("arm"), std::string::npos) << why;
  auto holding = QueryChecker(2, rng);
  holding->set_grasp({-1, 10.0});
  EXPECT_FALSE(roadmap.Covers(*holding, &why));
  EXPECT_NE(why.find("holds a ball"), std::string::npos) << why;
  EXPECT_THROW({ RoadmapSearch search(LabRoadmap(), holding); }, Error);
}

TEST(RoadmapSearchTest, RandomQueriesGiveValidPaths) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  std::mt19937_64 rng(seed);
  int found = 0, needed_added_checks = 0;
  for (int i = 0; i < kQueries; ++i) {
    const auto checker = QueryChecker(i % (kMaxExtraObstacles + 1), rng);
    const auto start = testing::RandomValidConfiguration(*checker, rng);
    const auto goal = testing::RandomValidConfiguration(*checker, rng);
    if (!start || !goal) continue;
    RoadmapSearch search(LabRoadmap(), checker);
    const RoadmapSearchSummary r = search.FindPath(*start, {*goal}, Deadline(kBudget));
    ASSERT_TRUE(r.termination == RoadmapSearchTermination::kFound ||
                r.termination == RoadmapSearchTermination::kNoPath)
        << ToString(r.termination);
    if (!r.ok()) continue;
    ++found;
    needed_added_checks += r.nodes_checked > 0;
    ASSERT_GE(r.path.size(), 3u);
    EXPECT_EQ(r.path.front(), *start);
    EXPECT_EQ(r.path.back(), *goal);
    EXPECT_EQ(r.goal_index, 0);
    EXPECT_GE(r.searches, 1);
    EXPECT_GE(r.connections_checked, 2);
    std::string why;
    EXPECT_TRUE(DenselyValid(*checker, r.path, PathCurve::kLinear, &why))
        << "query " << i << ": " << why;
  }
  RecordProperty("found", found);
  // Random obstacles can wall a start or goal off; most queries are connected.
  EXPECT_GE(found, kQueries * 3 / 4);
  EXPECT_GT(needed_added_checks, kQueries / 2);
}

// Carrying motions: a roadmap built holding a ball gives paths valid with the ball the query's
// arm holds, the one being carried exempt; the planner goes to it where the empty-handed one does
// not cover the checker.
TEST(RoadmapSearchTest, CarryingQueriesOnAHeldBallRoadmapGiveValidPaths) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  std::mt19937_64 rng(seed + 6);
  int found = 0, tried = 0, by_held_roadmap = 0, by_empty_roadmap = 0;
  constexpr int kCarryQueries = kQueries / 2;
  for (int i = 0; i < kCarryQueries; ++i) {
    const auto checker = QueryChecker(i % (kMaxExtraObstacles + 1), rng);
    // The planner with both, set up empty-handed, as PickPlacePlanner's is: the empty-handed
    // roadmap first, which then stops covering the checker when it picks the ball up.
    OmplPlannerOptions options;
    options.try_direct = false;
    options.try_detours = false;
    OmplPlanner planner(options);
    planner.set_roadmaps({LabRoadmap(), HeldBallRoadmap()});
    planner.Setup(checker);
    // The ball carried: the held radius, the smaller one or none, cycling; an added object
    // stands for the ball being carried, exempt, as PickPlacePlanner does.
    const double radius = std::array<double, 3>{kHeldRadius, kHeldRadius / 2, 0.0}[i % 3];
    const int first_extra = LabRoadmap()->world().size();
    const bool has_extra = checker->world().size() > first_extra;
    checker->set_grasp({has_extra ? first_extra : -1, radius});
    const auto start = testing::RandomValidConfiguration(*checker, rng);
    const auto goal = testing::RandomValidConfiguration(*checker, rng);
    if (!start || !goal) continue;
    ++tried;
    RoadmapSearch search(HeldBallRoadmap(), checker);
    RoadmapSearchSummary r = search.FindPath(*start, {*goal}, Deadline(kBudget));
    ASSERT_TRUE(r.termination == RoadmapSearchTermination::kFound ||
                r.termination == RoadmapSearchTermination::kNoPath)
        << ToString(r.termination);
    if (r.ok()) {
      ++found;
      std::string why;
      EXPECT_TRUE(DenselyValid(*checker, r.path, PathCurve::kLinear, &why))
          << "query " << i << " (ball " << radius << " mm): " << why;
    }
    const PlanSummary p = planner.Solve({*start, {*goal}, {}}, Deadline(kBudget / 10));
    if (radius > 0.0) {
      EXPECT_FALSE(p.stage == PlanStage::kRoadmap && p.roadmap == 0) << "query " << i;
    }
    by_held_roadmap += p.stage == PlanStage::kRoadmap && p.roadmap == 1;
    by_empty_roadmap += p.stage == PlanStage::kRoadmap && p.roadmap == 0;
    if (p.ok()) {
      std::string why;
      EXPECT_TRUE(DenselyValid(*checker, p.path, p.curve, &why))
          << "query " << i << " (ball " << radius << " mm, " << p.StageName() << "): " << why;
    }
  }
  RecordProperty("found", found);
  EXPECT_GE(found, tried * 3 / 4);
  EXPECT_GT(by_held_roadmap, tried / 2);
  EXPECT_GT(by_empty_roadmap, 0);
}

TEST(RoadmapSearchTest, SeveralGoalsAndTheExemptBall) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 2);
  // A world with room for the arm (an obstacle over the shoulder leaves none).
  std::shared_ptr<CollisionChecker> checker;
  std::optional<JointVector> touch;
  for (int attempt = 0; attempt < 20 && !touch; ++attempt) {
    checker = QueryChecker(4, rng);
    touch = testing::RandomValidConfiguration(*checker, rng);
  }
  ASSERT_TRUE(touch.has_value());
  // A ball in the added objects, exempt: configurations touching it are valid, and so is a path.
  const JointVector q_touch = *touch;
  const PosedArm posed = checker->arm().Pose(q_touch);
  CollisionWorld world = checker->world();
  const int ball = world.AddBall("ball", posed.gripper.frame_T_box.translation(), 12.0);
  auto with_ball = std::make_shared<CollisionChecker>(Model(), std::move(world));
  ASSERT_FALSE(with_ball->IsValid(q_touch));
  with_ball->set_grasp({ball, 0.0});
  ASSERT_TRUE(with_ball->IsValid(q_touch));
  RoadmapSearch search(LabRoadmap(), with_ball);
  const auto start = testing::RandomValidConfiguration(*with_ball, rng);
  const auto other = testing::RandomValidConfiguration(*with_ball, rng);
  ASSERT_TRUE(start && other);
  const RoadmapSearchSummary r = search.FindPath(*start, {*other, q_touch}, Deadline(kBudget));
  ASSERT_TRUE(r.ok()) << ToString(r.termination);
  ASSERT_TRUE(r.goal_index == 0 || r.goal_index == 1);
  EXPECT_EQ(r.path.back(), r.goal_index == 0 ? *other : q_touch);
  std::string why;
  EXPECT_TRUE(DenselyValid(*with_ball, r.path, PathCurve::kLinear, &why)) << why;
}

// The shortest path from `start` to `goal` through `map` and the joins a search may use (the
// connect_neighbors nearest nodes of each end, where the straight segment is valid): Dijkstra.
double ShortestRoadmapPath(const Roadmap& map, const CollisionChecker& checker,
                           const JointVector& start, const JointVector& goal) {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  const int k = map.options().connect_neighbors;
  std::vector<double> dist(map.num_nodes(), kNone);
  std::vector<std::pair<double, int>> open;
  std::vector<int> near;
  map.Nearest(start, k, &near);
  for (int v : near) {
    if (!checker.IsMotionValid(start, map.node(v))) continue;
    dist[v] = (map.node(v) - start).norm();
    open.emplace_back(dist[v], v);
  }
  std::make_heap(open.begin(), open.end(), std::greater<>());
  while (!open.empty()) {
    std::pop_heap(open.begin(), open.end(), std::greater<>());
    const auto [d, u] = open.back();
    open.pop_back();
    if (d > dist[u]) continue;
    for (const Roadmap::Incidence* it = map.incidence_begin(u); it != map.incidence_end(u); ++it) {
      if (d + it->length < dist[it->neighbor]) {
        dist[it->neighbor] = d + it->length;
        open.emplace_back(dist[it->neighbor], it->neighbor);
        std::push_heap(open.begin(), open.end(), std::greater<>());
      }
    }
  }
  double shortest = kNone;
  map.Nearest(goal, k, &near);
  for (int v : near) {
    if (dist[v] == kNone || !checker.IsMotionValid(map.node(v), goal)) continue;
    shortest = std::min(shortest, dist[v] + (goal - map.node(v)).norm());
  }
  return shortest;
}

TEST(RoadmapSearchTest, PathIsWithinTheSearchWeightOfTheShortest) {
  // Weighted A* that expands each node once, with a consistent heuristic, finds the shortest
  // roadmap path at weight 1 and one at most search_weight times longer above it. With nothing
  // added only the start and goal joins can fail: the reference is Dijkstra over the roadmap
  // and the valid joins.
  const uint64_t seed = pickplace::testing::TestSeed() + 6;
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  RoadmapOptions exact = TestOptions();
  exact.search_weight = 1.0;
  const std::shared_ptr<const Roadmap> unweighted =
      Roadmap::Build(CollisionChecker(Model(), testing::LabWorld()), exact);
  for (const std::shared_ptr<const Roadmap>& roadmap : {unweighted, LabRoadmap()}) {
    const double weight = roadmap->options().search_weight;
    std::mt19937_64 rng(seed);
    int compared = 0, longer = 0;  // paths compared; those longer than the shortest
    for (int i = 0; i < kQueries && compared < 60; ++i) {
      const auto checker = QueryChecker(0, rng);
      const auto start = testing::RandomValidConfiguration(*checker, rng);
      const auto goal = testing::RandomValidConfiguration(*checker, rng);
      if (!start || !goal) continue;
      RoadmapSearch search(roadmap, checker);
      const RoadmapSearchSummary r = search.FindPath(*start, {*goal}, Deadline(kBudget));
      if (!r.ok()) continue;
      const double shortest = ShortestRoadmapPath(*roadmap, *checker, *start, *goal);
      ASSERT_LT(shortest, std::numeric_limits<double>::infinity()) << "query " << i;
      const double length = PathLength(r.path);
      EXPECT_GE(length, shortest - 1e-9) << "weight " << weight << ", query " << i;
      EXPECT_LE(length, weight * shortest + 1e-9) << "weight " << weight << ", query " << i;
      longer += length > shortest + 1e-9;
      ++compared;
    }
    EXPECT_GE(compared, 40) << "weight " << weight;
    if (weight > 1.0) {
      EXPECT_GE(longer, 10);  // the weight makes paths longer (25-35 of 60 over seeds 1-6)
    }
  }
}

// A two-node roadmap of the lab cell and a query world whose added obstacles block both nodes:
// every path through the roadmap needs one of them, so its search holds none.
RoadmapOptions TwoNodeOptions() {
  RoadmapOptions tiny;
  tiny.nodes = 2;
  tiny.neighbors = 1;
  return tiny;
}
struct BlockedRoadmap {
  std::shared_ptr<const Roadmap> roadmap;
  std::shared_ptr<CollisionChecker> checker;
};
BlockedRoadmap TwoBlockedNodes() {
  BlockedRoadmap blocked;
  blocked.roadmap =
      Roadmap::Build(CollisionChecker(Model(), testing::LabWorld()), TwoNodeOptions());
  CollisionWorld world = testing::LabWorld();
  const ArmCollisionModel arm(Model());
  for (int i = 0; i < 2; ++i) {
    world.Add("blocker", ObjectKind::kObstacle,
              Sphere{arm.Pose(blocked.roadmap->node(i)).gripper.frame_T_box.translation(), 5.0});
  }
  blocked.checker = std::make_shared<CollisionChecker>(Model(), std::move(world));
  return blocked;
}

TEST(RoadmapSearchTest, EachFailureHasACaseBuiltForIt) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 3);
  auto checker = QueryChecker(0, rng);  // the lab cell alone: plenty of room
  const auto q_start = testing::RandomValidConfiguration(*checker, rng);
  const auto q_goal = testing::RandomValidConfiguration(*checker, rng);
  ASSERT_TRUE(q_start && q_goal);
  const JointVector start = *q_start, goal = *q_goal;
  {  // No time at all.
    RoadmapSearch search(LabRoadmap(), checker);
    EXPECT_EQ(search.FindPath(start, {goal}, Deadline(0.0)).termination,
              RoadmapSearchTermination::kTerminated);
  }
  {  // The arm picked a ball up after set-up: the roadmap no longer covers the checker.
    RoadmapSearch search(LabRoadmap(), checker);
    checker->set_grasp({-1, 10.0});
    EXPECT_EQ(search.FindPath(start, {goal}, Deadline(kBudget)).termination,
              RoadmapSearchTermination::kNotCovered);
    checker->set_grasp({});
    EXPECT_TRUE(search.FindPath(start, {goal}, Deadline(kBudget)).ok());
  }
  {  // A two-node roadmap whose nodes an added obstacle blocks: every path needs one of them.
    const auto [roadmap, blocked] = TwoBlockedNodes();
    const auto a = testing::RandomValidConfiguration(*blocked, rng);
    const auto b = testing::RandomValidConfiguration(*blocked, rng);
    ASSERT_TRUE(a && b);
    RoadmapSearch search(roadmap, blocked);
    const RoadmapSearchSummary r = search.FindPath(*a, {*b}, Deadline(kBudget));
    EXPECT_EQ(r.termination, RoadmapSearchTermination::kNoPath);
    EXPECT_TRUE(r.path.empty());
    EXPECT_EQ(r.nodes_checked, 2);
  }
}

// Added objects are checked with the ball the query's arm holds: a two-node roadmap built holding
// a ball, and at each node an obstacle only the ball (not the gripper) comes too close to.
TEST(RoadmapSearchTest, AddedObjectsAreCheckedWithTheHeldBall) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 7);
  CollisionChecker cell(Model(), testing::LabWorld());
  cell.set_grasp({-1, kHeldRadius});
  const auto roadmap = Roadmap::Build(cell, TwoNodeOptions());
  const ArmCollisionModel arm(Model());
  const double clearance = Model().collision().clearance;
  constexpr double kBlockerRadius = 1.0;  // [mm]
  CollisionWorld world = testing::LabWorld();
  for (int i = 0; i < 2; ++i) {
    const JointVector& q = roadmap->node(i);
    const Eigen::Vector3d center = arm.Pose(q, kHeldRadius).held.center;
    bool placed = false;
    // A direction out of the ball along which the gripper stays clear of the blocker.
    for (int d = 0; d < 27 && !placed; ++d) {
      const Eigen::Vector3d u = Eigen::Vector3d(d % 3 - 1, d / 3 % 3 - 1, d / 9 - 1).normalized();
      if (!u.allFinite()) continue;
      CollisionWorld trial = world;
      trial.Add(
          "ball-only blocker", ObjectKind::kObstacle,
          Sphere{center + (kHeldRadius + kBlockerRadius + clearance / 2) * u, kBlockerRadius});
      CollisionChecker holding(Model(), trial), empty_handed(Model(), trial);
      holding.set_grasp({-1, kHeldRadius});
      if (empty_handed.IsValid(q) && !holding.IsValid(q)) {
        world = std::move(trial);
        placed = true;
      }
    }
    ASSERT_TRUE(placed) << "node " << i;
  }
  auto checker = std::make_shared<CollisionChecker>(Model(), std::move(world));
  checker->set_grasp({-1, kHeldRadius});
  const auto a = testing::RandomValidConfiguration(*checker, rng);
  const auto b = testing::RandomValidConfiguration(*checker, rng);
  ASSERT_TRUE(a && b);
  RoadmapSearch search(roadmap, checker);
  const RoadmapSearchSummary r = search.FindPath(*a, {*b}, Deadline(kBudget));
  EXPECT_EQ(r.termination, RoadmapSearchTermination::kNoPath);
  EXPECT_EQ(r.nodes_checked, 2);
  EXPECT_EQ(r.connections_checked, 0);  // both nodes found invalid: nothing left to join
}

TEST(RoadmapOptionsTest, RejectsBadValuesNamingTheField) {
  const auto expect_invalid = [](RoadmapOptions o, const std::string& field) {
    std::string why;
    EXPECT_FALSE(o.IsValid(&why)) << field;
    EXPECT_NE(why.find(field), std::string::npos) << why;
    EXPECT_THROW(Roadmap::Build(CollisionChecker(Model(), testing::LabWorld()), o), Error);
  };
  RoadmapOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.nodes = 1;
  expect_invalid(o, "nodes");
  o = {};
  o.neighbors = 0;
  expect_invalid(o, "neighbors");
  o = {};
  o.connect_neighbors = 1000;
  expect_invalid(o, "connect_neighbors");
  o = {};
  o.search_weight = std::nan("");
  expect_invalid(o, "search_weight");
  o = {};
  o.search_weight = 0.5;
  expect_invalid(o, "search_weight");
  o = {};
  o.max_samples_per_node = 0;
  expect_invalid(o, "max_samples_per_node");
  // A checker that ignores an object cannot certify for one that does not.
  CollisionChecker partial(Model(), testing::LabWorld());
  partial.SetObjectActive(0, false);
  EXPECT_THROW(Roadmap::Build(partial, TestOptions()), Error);
  CollisionOptions no_self;
  no_self.self_collision = false;
  EXPECT_THROW(
      Roadmap::Build(CollisionChecker(Model(), testing::LabWorld(), no_self), TestOptions()),
      Error);
}

TEST(OmplPlannerRoadmapTest, UsedWhereItCoversAndValidEverywhere) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  std::mt19937_64 rng(seed + 4);
  OmplPlanner planner;
  planner.set_roadmap(LabRoadmap());
  int by_roadmap = 0;
  constexpr int kPlannerQueries = kQueries / 2;  // each also runs the direct check and detours
  for (int i = 0; i < kPlannerQueries; ++i) {
    const auto checker = QueryChecker(kMaxExtraObstacles / 2 + i % 6, rng);
    planner.Setup(checker);
    EXPECT_EQ(planner.roadmap_unused_reason(), "");
    const auto start = testing::RandomValidConfiguration(*checker, rng);
    const auto goal = testing::RandomValidConfiguration(*checker, rng);
    if (!start || !goal) continue;
    const PlanSummary r = planner.Solve({*start, {*goal}, {}}, Deadline(kBudget / 10));
    if (!r.ok()) continue;
    by_roadmap += r.stage == PlanStage::kRoadmap;
    EXPECT_EQ(r.path.front(), *start);
    EXPECT_EQ(r.path.back(), *goal);
    std::string why;
    EXPECT_TRUE(DenselyValid(*checker, r.path, r.curve, &why)) << r.BriefReport() << ": " << why;
  }
  EXPECT_GT(by_roadmap, kPlannerQueries / 20);

  // A world the roadmap does not cover: the planner says why and plans without it.
  CollisionWorld other;
  other.Add("table", ObjectKind::kTable, HalfSpace{Eigen::Vector3d::UnitZ(), -6.0});
  planner.Setup(std::make_shared<CollisionChecker>(Model(), std::move(other)));
  EXPECT_NE(planner.roadmap_unused_reason(), "");
  const JointVector a(-1.0, 0.2, 0.1), b(1.0, 0.2, 0.1);
  const PlanSummary r = planner.Solve({a, {b}, {}}, Deadline(kBudget));
  EXPECT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_NE(r.stage, PlanStage::kRoadmap);
}

// Several roadmaps: the second is searched where the first holds no path, and only there.
TEST(OmplPlannerRoadmapTest, AFinerRoadmapAnswersWhereTheCoarseOneHoldsNoPath) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  std::mt19937_64 rng(seed + 5);
  // The coarse roadmap: two nodes, each blocked by an added obstacle, so it holds no path.
  const auto [coarse, checker] = TwoBlockedNodes();
  // A query the fine roadmap (the 300-node lab one) solves.
  std::optional<JointVector> start, goal;
  for (int attempt = 0; attempt < 100 && !goal; ++attempt) {
    start = testing::RandomValidConfiguration(*checker, rng);
    goal = testing::RandomValidConfiguration(*checker, rng);
    if (!start || !goal) continue;
    RoadmapSearch fine(LabRoadmap(), checker);
    if (!fine.FindPath(*start, {*goal}, Deadline(kBudget)).ok()) goal.reset();
  }
  ASSERT_TRUE(start && goal);
  {
    RoadmapSearch search(coarse, checker);
    ASSERT_EQ(search.FindPath(*start, {*goal}, Deadline(kBudget)).termination,
              RoadmapSearchTermination::kNoPath);
  }
  OmplPlannerOptions options;
  options.try_direct = false;  // so that every query reaches the roadmaps
  options.try_detours = false;
  const auto solve = [&](std::vector<std::shared_ptr<const Roadmap>> roadmaps) {
    OmplPlanner planner(options);
    planner.set_roadmaps(std::move(roadmaps));
    planner.Setup(checker);
    EXPECT_EQ(planner.roadmap_unused_reason(), "");
    return planner.Solve({*start, {*goal}, {}}, Deadline(kBudget));
  };
  const PlanSummary fallback = solve({coarse, LabRoadmap()});
  ASSERT_TRUE(fallback.ok()) << fallback.BriefReport();
  EXPECT_EQ(fallback.stage, PlanStage::kRoadmap);
  EXPECT_EQ(fallback.roadmap, 1);
  EXPECT_EQ(solve({coarse, nullptr, LabRoadmap()}).roadmap, 2);  // counted by position
  EXPECT_EQ(fallback.path.front(), *start);
  EXPECT_EQ(fallback.path.back(), *goal);
  std::string why;
  EXPECT_TRUE(DenselyValid(*checker, fallback.path, fallback.curve, &why)) << why;
  // The first roadmap that holds a path answers; the coarse one alone leaves it to the trees.
  const PlanSummary first = solve({LabRoadmap(), coarse});
  EXPECT_EQ(first.stage, PlanStage::kRoadmap);
  EXPECT_EQ(first.roadmap, 0);
  const PlanSummary alone = solve({coarse});
  EXPECT_NE(alone.stage, PlanStage::kRoadmap) << alone.BriefReport();

  // A roadmap that does not cover the checker is named in the reason and skipped: one of a world
  // whose table plane lies lower than the lab's.
  CollisionWorld other = testing::LabWorld();
  std::get<HalfSpace>(other.objects.front().shape).offset -= 1.0;
  const auto other_roadmap =
      Roadmap::Build(CollisionChecker(Model(), std::move(other)), TwoNodeOptions());
  OmplPlanner planner(options);
  planner.set_roadmaps({coarse, other_roadmap, LabRoadmap()});
  planner.Setup(checker);
  EXPECT_EQ(planner.roadmap_unused_reason().rfind("roadmap 2: ", 0), 0u)
      << planner.roadmap_unused_reason();
  EXPECT_EQ(planner.Solve({*start, {*goal}, {}}, Deadline(kBudget)).roadmap, 2);
}

}  // namespace
}  // namespace pickplace::motion
