#include "pickplace/motion/roadmap.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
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
// as much as a pop).
constexpr int kPopsPerTerminationCheck = 64;
// Beyond this the weighted search is a greedy best-first search in all but name.
constexpr double kMaxSearchWeight = 10.0;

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

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

bool RoadmapOptions::IsValid(std::string* why) const {
  const auto fail = [why](std::string text) {
    *why = std::move(text);
    return false;
  };
  if (nodes < 2 || nodes > kMaxNodes) {
    return fail(fmt::format("nodes must be in [2, {}], got {}", kMaxNodes, nodes));
  }
  if (neighbors < 1 || neighbors > kMaxNeighbors) {
    return fail(fmt::format("neighbors must be in [1, {}], got {}", kMaxNeighbors, neighbors));
  }
  if (connect_neighbors < 1 || connect_neighbors > kMaxNeighbors) {
    return fail(fmt::format("connect_neighbors must be in [1, {}], got {}", kMaxNeighbors,
                            connect_neighbors));
  }
  if (!(search_weight >= 1.0 && search_weight <= kMaxSearchWeight)) {
    return fail(
        fmt::format("search_weight must be in [1, {}], got {}", kMaxSearchWeight, search_weight));
  }
  if (max_samples_per_node < 1) {
    return fail(fmt::format("max_samples_per_node must be >= 1, got {}", max_samples_per_node));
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

const char* ToString(RoadmapSearchTermination termination) {
  switch (termination) {
    case RoadmapSearchTermination::kFound:
      return "found";
    case RoadmapSearchTermination::kNoPath:
      return "no path";
    case RoadmapSearchTermination::kTerminated:
      return "terminated";
    case RoadmapSearchTermination::kNotCovered:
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
  while (map->num_nodes() < options.nodes && s.samples < max_samples) {
    const JointVector q(joint[0](rng), joint[1](rng), joint[2](rng));
    ++s.samples;
    if (checker.IsValid(q)) map->nodes_.push_back(q);
  }
  const int n = map->num_nodes();
  s.nodes = n;

  // Edges: each node to its nearest neighbours, each distinct pair checked once.
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> near;
  for (int i = 0; i < n; ++i) {
    map->Nearest(map->nodes_[i], std::min(options.neighbors, n - 1) + 1, &near);  // i itself too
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
  std::vector<std::pair<double, int>> all(num_nodes());
  for (int i = 0; i < num_nodes(); ++i) all[i] = {(nodes_[i] - q).squaredNorm(), i};
  k = std::min(k, num_nodes());
  std::partial_sort(all.begin(), all.begin() + k, all.end());
  out->clear();
  for (int i = 0; i < k; ++i) out->push_back(all[i].second);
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

RoadmapSearch::~RoadmapSearch() = default;

void RoadmapSearch::SyncAddedObjects() {
  if (added_ == nullptr) {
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
  const GraspState& grasp = checker_->grasp();
  const int exempt = grasp.exempt_object >= first_added_ ? grasp.exempt_object - first_added_ : -1;
  if (added_->grasp().exempt_object != exempt || added_->grasp().held_radius != grasp.held_radius) {
    added_->set_grasp({exempt, grasp.held_radius});
  }
  nothing_added_ = true;
  for (int o = 0; o < added_->world().size(); ++o) {
    const bool active = checker_->object_active(first_added_ + o);
    if (added_->object_active(o) != active) added_->SetObjectActive(o, active);
    nothing_added_ = nothing_added_ && (!active || o == exempt);
  }
}

RoadmapSearchSummary RoadmapSearch::FindPath(const JointVector& start,
                                             const std::vector<JointVector>& goals,
                                             const Deadline& deadline) {
  RoadmapSearchSummary result;
  // The one way a checker can change after set-up so that the roadmap's certification no longer
  // holds: a larger ball in the gripper (arm and world prefix are fixed at construction).
  if (checker_->grasp().held_radius > roadmap_->held_radius()) {
    result.termination = RoadmapSearchTermination::kNotCovered;
    return result;
  }
  SyncAddedObjects();
  if (goals.empty()) return result;
  if (++query_ == 0) {  // the stamps wrapped: forget every mark
    std::fill(node_.begin(), node_.end(), NodeState());
    std::fill(edge_.begin(), edge_.end(), EdgeState());
    query_ = 1;
    search_ = 0;
  }
  const Roadmap& map = *roadmap_;
  const int k = map.options().connect_neighbors;

  // The edges joining the start and the goals to the roadmap; -1 unknown, 0 invalid, 1 valid.
  struct Connection {
    int node = 0;
    int goal = -1;  // -1: a start connection
    double length = 0.0;
    int state = -1;
  };
  std::vector<Connection> connections;
  std::vector<int> near;
  map.Nearest(start, k, &near);
  for (int v : near) connections.push_back({v, -1, (map.node(v) - start).norm(), -1});
  const size_t first_goal_connection = connections.size();
  for (size_t g = 0; g < goals.size(); ++g) {
    map.Nearest(goals[g], k, &near);
    for (int v : near) {
      connections.push_back({v, static_cast<int>(g), (map.node(v) - goals[g]).norm(), -1});
      node_[v].near_goal_query = query_;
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
  const auto known_invalid = [&](const auto& state) {
    return state.check_query == query_ && !state.valid;
  };
  // Nodes are checked against the added objects when the search first pops them: an obstacle's
  // whole neighbourhood then drops out in one search, where checking only along found paths
  // would remove a few of its nodes per search.
  const auto node_invalid = [&](int v) {
    NodeState& state = node_[v];
    if (state.check_query != query_) {
      state.check_query = query_;
      state.valid = nothing_added_ || added_->IsValid(map.node(v));
      result.nodes_checked += !nothing_added_;
    }
    return !state.valid;
  };

  // Weighted A* over the roadmap from the start (entered through its connections) to any goal,
  // avoiding what this query found invalid; then the path's edges and connections are checked,
  // and the search repeated while one is invalid. Queue entries (f, node); node -1: a goal
  // reached (the best one is best_goal).
  std::vector<std::pair<double, int>> open;
  const auto push = [&](double f, int v) {
    open.emplace_back(f, v);
    std::push_heap(open.begin(), open.end(), std::greater<>());
  };
  std::vector<int> chain;  // roadmap nodes of the path, from the goal side back to the start side
  while (true) {
    if (deadline()) {
      result.termination = RoadmapSearchTermination::kTerminated;
      return result;
    }
    ++result.searches;
    if (++search_ == 0) {
      for (NodeState& state : node_) state.visit = state.closed = 0;
      search_ = 1;
    }
    const auto reach = [&](int v, double cost, int parent, int edge) {
      NodeState& state = node_[v];
      if (state.closed == search_ || (state.visit == search_ && state.cost <= cost)) return;
      state.visit = search_;
      state.cost = cost;
      state.parent = parent;
      state.parent_edge = edge;
      push(cost + heuristic(v), v);
    };
    open.clear();
    for (size_t c = 0; c < first_goal_connection; ++c) {
      const Connection& con = connections[c];
      if (con.state != 0) reach(con.node, con.length, -1, -1 - static_cast<int>(c));
    }
    int best_goal = -1;
    double best_goal_cost = kInf;
    int pops = 0;
    while (!open.empty()) {
      if (++pops % kPopsPerTerminationCheck == 0 && deadline()) {
        result.termination = RoadmapSearchTermination::kTerminated;
        return result;
      }
      std::pop_heap(open.begin(), open.end(), std::greater<>());
      const auto [f, u] = open.back();
      open.pop_back();
      if (u < 0) break;  // a goal: the first one popped is the best path's
      NodeState& at = node_[u];
      // Expanded once per search: with a consistent heuristic, weighted A* without re-expansions
      // stays within search_weight of the shortest path (Likhachev et al., ARA*).
      if (at.closed == search_ || f > at.cost + at.heuristic) continue;
      at.closed = search_;
      if (node_invalid(u)) continue;
      if (at.near_goal_query == query_) {
        for (size_t c = first_goal_connection; c < connections.size(); ++c) {
          const Connection& con = connections[c];
          if (con.node != u || con.state == 0 || at.cost + con.length >= best_goal_cost) continue;
          best_goal_cost = at.cost + con.length;
          best_goal = static_cast<int>(c);
          push(best_goal_cost, -1);
        }
      }
      for (const Roadmap::Incidence* it = map.incidence_begin(u); it != map.incidence_end(u);
           ++it) {
        if (known_invalid(edge_[it->edge]) || known_invalid(node_[it->neighbor])) continue;
        reach(it->neighbor, at.cost + it->length, u, it->edge);
      }
    }
    if (best_goal < 0) {
      result.termination = RoadmapSearchTermination::kNoPath;
      return result;
    }

    // Check, cheapest first: the path's roadmap edges against the added objects, then its two
    // connections against the whole world.
    Connection& goal_con = connections[best_goal];
    chain.clear();
    for (int v = goal_con.node; v >= 0; v = node_[v].parent) chain.push_back(v);
    bool valid = true;
    for (size_t i = 0; i + 1 < chain.size() && valid && !nothing_added_; ++i) {
      EdgeState& edge = edge_[node_[chain[i]].parent_edge];
      if (edge.check_query == query_) continue;
      edge.check_query = query_;
      edge.valid = added_->IsMotionValid(map.node(chain[i + 1]), map.node(chain[i]));
      ++result.edges_checked;
      valid = edge.valid;
    }
    Connection& start_con = connections[-1 - node_[chain.back()].parent_edge];
    for (Connection* con : {&start_con, &goal_con}) {
      if (!valid || con->state >= 0) continue;
      const JointVector& end = con->goal < 0 ? start : goals[con->goal];
      con->state = checker_->IsMotionValid(end, map.node(con->node)) ? 1 : 0;
      ++result.connections_checked;
      valid = con->state == 1;
    }
    if (!valid) continue;

    result.termination = RoadmapSearchTermination::kFound;
    result.goal_index = goal_con.goal;
    result.path.push_back(start);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) result.path.push_back(map.node(*it));
    result.path.push_back(goals[goal_con.goal]);
    return result;
  }
}

}  // namespace pickplace::motion
