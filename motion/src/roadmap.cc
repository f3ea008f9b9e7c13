#include "pickplace/motion/roadmap.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <utility>

#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::motion {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Limits that keep a build's cost and memory sane (a roadmap is O(nodes^2) to connect here).
constexpr int kMaxNodes = 100000;
constexpr int kMaxNeighbors = 64;
// The search asks the termination condition every this many queue pops (a clock read costs about
// as much as a pop; a pop and its relaxations well under a microsecond).
constexpr int kPopsPerTerminationCheck = 64;
// Beyond this the weighted search is a greedy best-first search in all but name.
constexpr double kMaxSearchWeight = 10.0;
// Pieces an edge's bounding boxes are built from: the bodies are posed at the ends of each, and
// the boxes grown by how far a point can get within half a piece, an eighth of the edge's sweep
// bound with 4 pieces (the two ends grown by the whole bound before). Its share of the search's
// speed-up was not measured alone; the edges a search checks still mostly pass the box test.
constexpr int kEdgeBoxPieces = 4;

// Exact equality of two shapes' parameters: the roadmap's certification holds only for the very
// same object.
bool SameShape(const Shape& a, const Shape& b) {
  if (a.index() != b.index()) return false;
  struct Visitor {
    const Shape& other;
    bool operator()(const Sphere& s) const {
      const auto& o = std::get<Sphere>(other);
      return s.center == o.center && s.radius == o.radius;
    }
    bool operator()(const Capsule& c) const {
      const auto& o = std::get<Capsule>(other);
      return c.a == o.a && c.b == o.b && c.radius == o.radius;
    }
    bool operator()(const Box& x) const {
      const auto& o = std::get<Box>(other);
      return x.frame_T_box.matrix() == o.frame_T_box.matrix() && x.half_size == o.half_size;
    }
    bool operator()(const Cylinder& c) const {
      const auto& o = std::get<Cylinder>(other);
      return c.frame_T_cylinder.matrix() == o.frame_T_cylinder.matrix() && c.radius == o.radius &&
             c.half_length == o.half_length;
    }
    bool operator()(const HalfSpace& h) const {
      const auto& o = std::get<HalfSpace>(other);
      return h.normal == o.normal && h.offset == o.offset;
    }
  };
  return std::visit(Visitor{b}, a);
}

// What the certification depends on in an arm description; "" when equal, else the field.
std::string ArmDifference(const RobotDescription& a, const RobotDescription& b) {
  for (int i = 0; i < kNumDhRows; ++i) {
    const DhRow &x = a.dh[i], &y = b.dh[i];
    if (x.theta_offset != y.theta_offset || x.d != y.d || x.a != y.a || x.alpha != y.alpha)
      return fmt::format("dh[{}]", i);
  }
  for (int i = 0; i < kNumJoints; ++i) {
    if (a.joints[i].min != b.joints[i].min || a.joints[i].max != b.joints[i].max)
      return fmt::format("joints[{}] limits", i);
  }
  const ArmCollisionSpec &x = a.collision, &y = b.collision;
  if (x.clearance != y.clearance || x.self_clearance != y.self_clearance ||
      x.column_radius != y.column_radius || x.upper_arm_radius != y.upper_arm_radius ||
      x.forearm_radius != y.forearm_radius || x.forearm_end != y.forearm_end ||
      x.gripper_center != y.gripper_center || x.gripper_size != y.gripper_size)
    return "collision volumes or margins";
  return "";
}

constexpr std::array<ArmBody, Roadmap::kMovingBodies> kMoving = {
    ArmBody::kUpperArm, ArmBody::kForearm, ArmBody::kGripper};

// The held ball (held_radius > 0) goes into the gripper's box: it moves with the gripper.
constexpr int kHeldWith = 2;
static_assert(kMoving[kHeldWith] == ArmBody::kGripper);

Roadmap::BodyBoxes PosedBoxes(const ArmCollisionModel& arm, const JointVector& q,
                              double held_radius) {
  const PosedArm posed = arm.Pose(q, held_radius);
  Roadmap::BodyBoxes boxes;
  for (int b = 0; b < Roadmap::kMovingBodies; ++b) boxes[b] = BoundingBox(posed.Body(kMoving[b]));
  if (posed.holding) boxes[kHeldWith].extend(BoundingBox(posed.Body(ArmBody::kHeld)));
  return boxes;
}

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

bool RoadmapOptions::IsValid(std::string* why) const {
  if (nodes < 2 || nodes > kMaxNodes) {
    *why = fmt::format("nodes must be in [2, {}], got {}", kMaxNodes, nodes);
    return false;
  }
  if (neighbors < 1 || neighbors > kMaxNeighbors) {
    *why = fmt::format("neighbors must be in [1, {}], got {}", kMaxNeighbors, neighbors);
    return false;
  }
  if (connect_neighbors < 1 || connect_neighbors > kMaxNeighbors) {
    *why = fmt::format("connect_neighbors must be in [1, {}], got {}", kMaxNeighbors,
                       connect_neighbors);
    return false;
  }
  if (!(search_weight >= 1.0 && search_weight <= kMaxSearchWeight)) {
    *why = fmt::format("search_weight must be in [1, {}], got {}", kMaxSearchWeight, search_weight);
    return false;
  }
  if (shortcut_reach < 0) {
    *why = fmt::format("shortcut_reach must be >= 0, got {}", shortcut_reach);
    return false;
  }
  if (max_samples_per_node < 1) {
    *why = fmt::format("max_samples_per_node must be >= 1, got {}", max_samples_per_node);
    return false;
  }
  return true;
}

std::string RoadmapSummary::BriefReport() const {
  return fmt::format(
      "roadmap: {} nodes ({} samples), {} of {} edges valid, {} component{} (largest {} nodes), "
      "{:.2f} s",
      nodes, samples, edges, candidate_edges, components, components == 1 ? "" : "s",
      largest_component, build_time_s);
}

const char* ToString(RoadmapSearchStatus status) {
  switch (status) {
    case RoadmapSearchStatus::kFound:
      return "found";
    case RoadmapSearchStatus::kNoPath:
      return "no path";
    case RoadmapSearchStatus::kTerminated:
      return "terminated";
    case RoadmapSearchStatus::kNotCovered:
      return "not covered";
  }
  return "?";
}

Roadmap::Roadmap(const RobotModel& robot, CollisionWorld world, const RoadmapOptions& options)
    : robot_(robot), world_(std::move(world)), options_(options) {}

std::shared_ptr<const Roadmap> Roadmap::Build(const CollisionChecker& checker,
                                              const RoadmapOptions& options,
                                              RoadmapSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("RoadmapOptions: " + why);
  if (!checker.options().self_collision) {
    throw Error("Roadmap::Build: the checker ignores arm-arm pairs (self_collision off)");
  }
  for (int o = 0; o < checker.world().size(); ++o) {
    if (o == checker.grasp().exempt_object || !checker.object_active(o)) {
      throw Error(fmt::format(
          "Roadmap::Build: the checker ignores object {} '{}'; build with every object active", o,
          checker.world().objects[o].name));
    }
  }
  const Stopwatch clock;
  std::shared_ptr<Roadmap> map(new Roadmap(checker.robot(), checker.world(), options));
  map->backend_ = checker.options().backend;
  map->held_radius_ = checker.grasp().held_radius;
  RoadmapSummary s;

  // Nodes: uniform samples within the limits that the cell's checker accepts.
  const RobotModel& model = checker.robot();
  std::mt19937_64 rng(options.seed);
  std::array<std::uniform_real_distribution<double>, kNumJoints> joint;
  for (int i = 0; i < kNumJoints; ++i) {
    joint[i] = std::uniform_real_distribution<double>(model.joint(i).min, model.joint(i).max);
  }
  const int64_t max_samples = int64_t{options.nodes} * options.max_samples_per_node;
  while (static_cast<int>(map->nodes_.size()) < options.nodes && s.samples < max_samples) {
    const JointVector q(joint[0](rng), joint[1](rng), joint[2](rng));
    ++s.samples;
    if (checker.IsValid(q)) map->nodes_.push_back(q);
  }
  const int n = map->num_nodes();
  s.nodes = n;

  // Edges: each node to its nearest neighbours, each distinct pair checked once.
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> near;
  const int k = std::min(options.neighbors, n - 1);
  for (int i = 0; i < n; ++i) {
    map->Nearest(map->nodes_[i], k + 1, &near);  // includes i itself
    for (int j : near) {
      if (j != i) pairs.emplace_back(std::min(i, j), std::max(i, j));
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  s.candidate_edges = static_cast<int>(pairs.size());
  std::vector<int> degree(n, 0);
  for (const auto& [a, b] : pairs) {
    if (!checker.IsMotionValid(map->nodes_[a], map->nodes_[b])) continue;
    map->edges_.push_back({a, b, (map->nodes_[a] - map->nodes_[b]).norm()});
    ++degree[a];
    ++degree[b];
  }
  s.edges = map->num_edges();

  // Adjacency in compressed rows.
  map->offsets_.assign(n + 1, 0);
  for (int i = 0; i < n; ++i) map->offsets_[i + 1] = map->offsets_[i] + degree[i];
  map->adjacency_.resize(map->offsets_[n]);
  std::vector<int> fill(map->offsets_.begin(), map->offsets_.end() - 1);
  for (int e = 0; e < map->num_edges(); ++e) {
    const Edge& edge = map->edges_[e];
    map->adjacency_[fill[edge.a]++] = {edge.b, e, edge.length};
    map->adjacency_[fill[edge.b]++] = {edge.a, e, edge.length};
  }

  // Bounding boxes: a node's bodies; an edge's bodies at kEdgeBoxPieces + 1 evenly spaced
  // configurations along it, grown by how far any of their points can get from the nearer of
  // them: a point that moves at most L along the edge (ArmCollisionModel::SweepLength of the
  // body's SweepRate) stays within L / (2 kEdgeBoxPieces) of one of them.
  const ArmCollisionModel arm(model);
  map->node_boxes_.reserve(n);
  const double held = map->held_radius_;
  for (const JointVector& q : map->nodes_) map->node_boxes_.push_back(PosedBoxes(arm, q, held));
  std::array<JointVector, kMovingBodies> rates;
  for (int b = 0; b < kMovingBodies; ++b) rates[b] = arm.SweepRate(kMoving[b]);
  std::array<double, kMovingBodies> offsets;
  for (int b = 0; b < kMovingBodies; ++b) offsets[b] = arm.PlaneOffset(kMoving[b]);
  if (held > 0.0) {
    rates[kHeldWith] = rates[kHeldWith].cwiseMax(arm.SweepRate(ArmBody::kHeld, held));
    offsets[kHeldWith] = std::max(offsets[kHeldWith], arm.PlaneOffset(ArmBody::kHeld, held));
  }
  map->edge_boxes_.reserve(map->num_edges());
  for (const Edge& e : map->edges_) {
    const JointVector& qa = map->nodes_[e.a];
    const JointVector& qb = map->nodes_[e.b];
    const JointVector travel = (qa - qb).cwiseAbs();
    BodyBoxes boxes = map->node_boxes_[e.a];
    for (int k = 1; k <= kEdgeBoxPieces; ++k) {
      const BodyBoxes at =
          k == kEdgeBoxPieces
              ? map->node_boxes_[e.b]
              : PosedBoxes(arm, qa + (static_cast<double>(k) / kEdgeBoxPieces) * (qb - qa), held);
      for (int b = 0; b < kMovingBodies; ++b) boxes[b].extend(at[b]);
    }
    for (int b = 0; b < kMovingBodies; ++b) {
      const double reach =
          ArmCollisionModel::SweepLength(rates[b], travel, offsets[b]) / (2.0 * kEdgeBoxPieces);
      boxes[b].min().array() -= reach;
      boxes[b].max().array() += reach;
    }
    map->edge_boxes_.push_back(boxes);
  }

  // Components (for the summary: a roadmap in pieces answers fewer queries).
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Edge& e : map->edges_) parent[Find(parent, e.a)] = Find(parent, e.b);
  std::vector<int> size(n, 0);
  for (int i = 0; i < n; ++i) ++size[Find(parent, i)];
  for (int i = 0; i < n; ++i) {
    if (size[i] > 0) ++s.components;
    s.largest_component = std::max(s.largest_component, size[i]);
  }
  s.build_time_s = clock.ElapsedSeconds();
  if (summary != nullptr) *summary = s;
  return map;
}

void Roadmap::Nearest(const JointVector& q, int k, std::vector<int>* out) const {
  // A sorted buffer of the best k so far: k is small, so insertion beats a heap.
  k = std::min(k, num_nodes());
  out->clear();
  if (k <= 0) return;
  if (k > kMaxNeighbors) {  // more than the options allow (a caller's own use): sort them all
    std::vector<std::pair<double, int>> all(num_nodes());
    for (int i = 0; i < num_nodes(); ++i) all[i] = {(nodes_[i] - q).squaredNorm(), i};
    std::partial_sort(all.begin(), all.begin() + k, all.end());
    for (int i = 0; i < k; ++i) out->push_back(all[i].second);
    return;
  }
  std::array<std::pair<double, int>, kMaxNeighbors + 1> best;
  int count = 0;
  for (int i = 0; i < num_nodes(); ++i) {
    const double d = (nodes_[i] - q).squaredNorm();
    if (count == k && d >= best[k - 1].first) continue;
    int pos = count < k ? count++ : k - 1;
    while (pos > 0 && best[pos - 1].first > d) {
      best[pos] = best[pos - 1];
      --pos;
    }
    best[pos] = {d, i};
  }
  for (int i = 0; i < count; ++i) out->push_back(best[i].second);
}

bool Roadmap::Covers(const CollisionChecker& checker, std::string* why) const {
  const auto fail = [&](std::string reason) {
    if (why != nullptr) *why = std::move(reason);
    return false;
  };
  const std::string arm = ArmDifference(robot_.description(), checker.robot().description());
  if (!arm.empty()) return fail("the arm differs from the roadmap's: " + arm);
  if (checker.grasp().held_radius > held_radius_) {
    return fail(held_radius_ > 0.0
                    ? fmt::format("the arm holds a ball of radius {} mm, larger than the "
                                  "roadmap's {} mm",
                                  checker.grasp().held_radius, held_radius_)
                    : "the arm holds a ball (the roadmap was built empty-handed)");
  }
  // Backends may differ slightly where they are close (FCL's box-box GJK can overestimate).
  if (checker.options().backend != backend_) {
    return fail(fmt::format("the distance backend is {}, the roadmap's {}",
                            ToString(checker.options().backend), ToString(backend_)));
  }
  if (checker.world().size() < world_.size()) {
    return fail(fmt::format("the world has {} objects, fewer than the roadmap's {}",
                            checker.world().size(), world_.size()));
  }
  for (int o = 0; o < world_.size(); ++o) {
    const CollisionObject& a = world_.objects[o];
    const CollisionObject& b = checker.world().objects[o];
    if (a.kind != b.kind || !SameShape(a.shape, b.shape)) {
      return fail(fmt::format("object {} '{}' differs from the roadmap's '{}'", o, b.name, a.name));
    }
  }
  return true;
}

RoadmapSearch::RoadmapSearch(std::shared_ptr<const Roadmap> roadmap,
                             std::shared_ptr<const CollisionChecker> checker)
    : roadmap_(std::move(roadmap)), checker_(std::move(checker)) {
  if (roadmap_ == nullptr || checker_ == nullptr) throw Error("RoadmapSearch: null argument");
  std::string why;
  if (!roadmap_->Covers(*checker_, &why)) throw Error("RoadmapSearch: not covered: " + why);
  first_added_ = roadmap_->world().size();
}

void RoadmapSearch::Prepare() {
  if (added_ != nullptr) return;
  CollisionWorld added;
  for (int o = first_added_; o < checker_->world().size(); ++o) {
    added.objects.push_back(checker_->world().objects[o]);
  }
  CollisionOptions options = checker_->options();
  options.self_collision = false;  // the roadmap certified the arm-arm pairs
  added_ = std::make_unique<CollisionChecker>(checker_->robot(), std::move(added), options);
  node_.assign(roadmap_->num_nodes(), NodeState());
  edge_.assign(roadmap_->num_edges(), EdgeState());
}

RoadmapSearch::~RoadmapSearch() = default;

void RoadmapSearch::SyncAddedObjects() {
  const GraspState& grasp = checker_->grasp();
  const int exempt = grasp.exempt_object >= first_added_ ? grasp.exempt_object - first_added_ : -1;
  if (added_->grasp().exempt_object != exempt || added_->grasp().held_radius != grasp.held_radius) {
    added_->set_grasp({exempt, grasp.held_radius});
  }
  added_boxes_.clear();
  const double margin = checker_->arm().spec().clearance;
  for (int o = 0; o < added_->world().size(); ++o) {
    const bool active = checker_->object_active(first_added_ + o);
    if (added_->object_active(o) != active) added_->SetObjectActive(o, active);
    if (!active || o == exempt) continue;
    Eigen::AlignedBox3d box = added_->object_box(o);
    box.min().array() -= margin;
    box.max().array() += margin;
    added_boxes_.push_back(box);
  }
}

BodySet RoadmapSearch::NearBodies(const Roadmap::BodyBoxes& boxes) const {
  BodySet near = 0;
  for (int b = 0; b < Roadmap::kMovingBodies; ++b) {
    for (const Eigen::AlignedBox3d& object : added_boxes_) {
      if (boxes[b].intersects(object)) {
        near |=
            b == kHeldWith ? BodyBit(kMoving[b]) | BodyBit(ArmBody::kHeld) : BodyBit(kMoving[b]);
        break;
      }
    }
  }
  return near;
}

RoadmapSearchResult RoadmapSearch::FindPath(const JointVector& start,
                                            const std::vector<JointVector>& goals,
                                            const Termination& termination) {
  RoadmapSearchResult result;
  // The one way a checker can change after set-up so that the roadmap's certification no longer
  // holds: a larger ball in the gripper (arm, world prefix and backend are fixed at construction).
  if (checker_->grasp().held_radius > roadmap_->held_radius()) {
    result.status = RoadmapSearchStatus::kNotCovered;
    return result;
  }
  Prepare();
  SyncAddedObjects();
  if (goals.empty()) return result;
  if (++query_ == 0) {  // the stamps wrapped: forget every mark
    std::fill(node_.begin(), node_.end(), NodeState());
    std::fill(edge_.begin(), edge_.end(), EdgeState());
    query_ = 1;
    search_ = 0;
  }
  const Roadmap& map = *roadmap_;
  const bool nothing_added = added_boxes_.empty();
  const int k = map.options().connect_neighbors;

  // The edges joining the start and the goals to the roadmap; -1 unknown, 0 invalid, 1 valid.
  struct Connection {
    int node = 0;
    int goal = -1;  // -1: a start connection
    double length = 0.0;
    int state = -1;
  };
  std::vector<Connection> connections;
  map.Nearest(start, k, &near_);
  for (int v : near_) connections.push_back({v, -1, (map.node(v) - start).norm(), -1});
  const size_t first_goal_connection = connections.size();
  for (size_t g = 0; g < goals.size(); ++g) {
    map.Nearest(goals[g], k, &near_);
    for (int v : near_) {
      connections.push_back({v, static_cast<int>(g), (map.node(v) - goals[g]).norm(), -1});
    }
  }
  const double weight = map.options().search_weight;
  // Computed once per node and query (a node is reached from each of its neighbours).
  const auto heuristic = [&](int v) {
    NodeState& state = node_[v];
    if (state.heuristic_query != query_) {
      double h = kInf;
      for (const JointVector& goal : goals) h = std::min(h, (goal - map.node(v)).norm());
      state.heuristic = weight * h;
      state.heuristic_query = query_;
    }
    return state.heuristic;
  };
  // Nodes are checked against the added objects when the search first pops them (reached nodes
  // outnumber popped ones by about the roadmap's degree): an obstacle's whole neighbourhood then
  // drops out in one search (checked only along found paths instead, each search would remove a
  // few of its nodes and the searches would multiply).
  const auto node_known_invalid = [&](const NodeState& state) {
    return state.checked_query == query_ && state.valid == 0;
  };
  const auto node_invalid = [&](int v) {
    if (nothing_added) return false;
    NodeState& state = node_[v];
    if (state.checked_query != query_) {
      state.checked_query = query_;
      // Only the bodies whose boxes meet an added object's: the box test has cleared the others.
      const BodySet near = NearBodies(map.node_boxes(v));
      state.valid = near == 0 || added_->IsValid(map.node(v), near);
      ++result.nodes_checked;
    }
    return state.valid == 0;
  };
  const auto edge_known_invalid = [&](int e) {
    return edge_[e].checked_query == query_ && edge_[e].valid == 0;
  };
  // Which roadmap nodes have goal connections (scanned only for those).
  for (size_t c = first_goal_connection; c < connections.size(); ++c) {
    node_[connections[c].node].near_goal_query = query_;
  }

  // Weighted A* over the roadmap from the start (entered through its connections) to any goal,
  // avoiding what this query found invalid; then the path's nodes and edges are checked, and the
  // search repeated while one is invalid.
  // Entries (f, node); node -2: a goal reached (the best one is best_goal_connection).
  std::vector<std::pair<double, int>>& open = open_;
  std::vector<int> chain;  // roadmap nodes of the path, from the goal side back to the start side
  while (true) {
    if (termination()) {
      result.status = RoadmapSearchStatus::kTerminated;
      return result;
    }
    ++result.searches;
    if (++search_ == 0) {
      for (NodeState& state : node_) state.visit = state.closed = 0;
      search_ = 1;
    }
    const auto reach = [&](int v, double cost, int parent, int edge) {
      NodeState& state = node_[v];
      if (state.closed == search_) return;
      if (state.visit == search_ && state.cost <= cost) return;
      state.visit = search_;
      state.cost = cost;
      state.parent = parent;
      state.parent_edge = edge;
      open.emplace_back(cost + heuristic(v), v);
      std::push_heap(open.begin(), open.end(), std::greater<>());
    };
    open.clear();
    for (size_t c = 0; c < first_goal_connection; ++c) {
      const Connection& con = connections[c];
      if (con.state != 0 && !node_known_invalid(node_[con.node])) {
        reach(con.node, con.length, -1, -1 - static_cast<int>(c));
      }
    }
    int best_goal_connection = -1;
    double best_goal_cost = kInf;
    int pops = 0;
    while (!open.empty()) {
      if (++pops % kPopsPerTerminationCheck == 0 && termination()) {
        result.status = RoadmapSearchStatus::kTerminated;
        return result;
      }
      std::pop_heap(open.begin(), open.end(), std::greater<>());
      const auto [f, u] = open.back();
      open.pop_back();
      if (u < 0) break;  // a goal: the first one popped is the best path's
      NodeState& at = node_[u];
      if (f > at.cost + at.heuristic) continue;  // a stale entry
      // Expanded once per search: with a consistent heuristic, weighted A* without re-expansions
      // stays within search_weight of the shortest path (Likhachev et al., ARA*), and
      // re-expanding cost the fine roadmap's queries a third of their time (paired: the slowest
      // 6.3 -> 4.4 ms; the coarse one's unchanged).
      if (at.closed == search_) continue;
      at.closed = search_;
      if (node_invalid(u)) continue;
      if (at.near_goal_query == query_) {
        for (size_t c = first_goal_connection; c < connections.size(); ++c) {
          const Connection& con = connections[c];
          if (con.node != u || con.state == 0) continue;
          const double cost = at.cost + con.length;
          if (cost < best_goal_cost) {
            best_goal_cost = cost;
            best_goal_connection = static_cast<int>(c);
            open.emplace_back(cost, -2);
            std::push_heap(open.begin(), open.end(), std::greater<>());
          }
        }
      }
      for (const Roadmap::Incidence* it = map.incidence_begin(u); it != map.incidence_end(u);
           ++it) {
        if (edge_known_invalid(it->edge) || node_known_invalid(node_[it->neighbor])) continue;
        reach(it->neighbor, at.cost + it->length, u, it->edge);
      }
    }
    if (best_goal_connection < 0) {
      result.status = RoadmapSearchStatus::kNoPath;
      return result;
    }

    // Check, cheapest first: the path's roadmap nodes and edges against the added objects, then
    // its two connections against the whole world.
    Connection& goal_con = connections[best_goal_connection];
    chain.clear();
    for (int v = goal_con.node; v >= 0; v = node_[v].parent) chain.push_back(v);
    const int start_connection = -1 - node_[chain.back()].parent_edge;
    bool valid = true;
    if (!nothing_added) {
      for (size_t i = 0; i + 1 < chain.size() && valid; ++i) {
        const int e = node_[chain[i]].parent_edge;
        EdgeState& edge = edge_[e];
        if (edge.checked_query == query_) continue;
        edge.checked_query = query_;
        const BodySet near = NearBodies(map.edge_boxes(e));
        edge.valid =
            near == 0 || added_->IsMotionValid(map.node(chain[i + 1]), map.node(chain[i]), near);
        ++result.edges_checked;
        valid = edge.valid != 0;
      }
    }
    if (!valid) continue;
    Connection& start_con = connections[start_connection];
    for (Connection* con : {&start_con, &goal_con}) {
      if (con->state >= 0) continue;
      const JointVector& end = con->goal < 0 ? start : goals[con->goal];
      con->state = checker_->IsMotionValid(end, map.node(con->node)) ? 1 : 0;
      ++result.connections_checked;
      if (con->state == 0) {
        valid = false;
        break;
      }
    }
    if (!valid) continue;

    result.status = RoadmapSearchStatus::kFound;
    result.goal_index = goal_con.goal;
    result.path.push_back(start);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) result.path.push_back(map.node(*it));
    result.path.push_back(goals[goal_con.goal]);
    return result;
  }
}

void RoadmapSearch::ShortcutSplit(const std::vector<JointVector>& path, int i, int j,
                                  bool known_invalid, int* checks, const Termination& termination,
                                  std::vector<int>* kept,
                                  std::vector<std::pair<int, int>>* invalid) const {
  if (j > i + 1) {
    if (termination()) {  // out of time: the waypoints stay (their segments are valid)
      for (int k = i + 1; k <= j; ++k) kept->push_back(k);
      return;
    }
    if (!known_invalid) ++*checks;
    if (known_invalid || !checker_->IsMotionValid(path[i], path[j])) {
      invalid->emplace_back(i, j);
      const int m = (i + j) / 2;
      ShortcutSplit(path, i, m, false, checks, termination, kept, invalid);
      ShortcutSplit(path, m, j, false, checks, termination, kept, invalid);
      return;
    }
  }
  kept->push_back(j);
}

int RoadmapSearch::Shortcut(std::vector<JointVector>* path, const Termination& termination,
                            bool ends_known_invalid) {
  std::vector<JointVector>& p = *path;
  const int n = static_cast<int>(p.size());
  if (n <= 2) return 0;
  // Each candidate is checked against the whole query world at once. Checking the added objects
  // first, where most candidates fail, cost 9 % more over the lab study's roadmap queries (paired
  // median): the full check finds those collisions nearly as fast (breadth-first), and a candidate
  // that passes was checked twice.
  // First halving: the whole path, else each half, and so on (a few checks remove most of a
  // roadmap path's many short edges); then, on what is left, from each kept waypoint to the
  // farthest of the next shortcut_reach ones it sees. A segment between two kept waypoints is
  // often one the halving split (its halves were kept whole): it is known invalid and not checked
  // again (8 of the second pass's 24 checks on four of the lab study's slowest roadmap queries,
  // one of them 31 us near an obstacle).
  int checks = 0;
  std::vector<int> kept = {0};
  std::vector<std::pair<int, int>> invalid;
  ShortcutSplit(p, 0, n - 1, ends_known_invalid, &checks, termination, &kept, &invalid);
  const auto known_invalid = [&](int a, int b) {
    return std::find(invalid.begin(), invalid.end(), std::pair(a, b)) != invalid.end();
  };
  const int m = static_cast<int>(kept.size());
  std::vector<JointVector> out = {p[0]};
  const int reach = roadmap_->options().shortcut_reach;
  int i = 0;
  while (i < m - 1) {
    int next = i + 1;
    const int farthest = reach > 0 ? std::min(m - 1, i + reach) : m - 1;
    for (int j = farthest; j > i + 1 && !termination(); --j) {
      if (known_invalid(kept[i], kept[j])) continue;
      ++checks;
      if (checker_->IsMotionValid(p[kept[i]], p[kept[j]])) {
        next = j;
        break;
      }
    }
    out.push_back(p[kept[next]]);
    i = next;
  }
  p = std::move(out);
  return checks;
}

}  // namespace pickplace::motion
