// A probabilistic roadmap of a static work cell, built once at set-up, and its lazy search for
// queries in that cell plus per-query obstacles (balls, a box someone put down): Lazy PRM (Bohlin
// & Kavraki 2000) with the static part certified in advance.
//
//   const CollisionChecker cell_checker(model, motion::MakeCollisionWorld(cell));
//   RoadmapSummary summary;
//   std::shared_ptr<const Roadmap> roadmap = Roadmap::Build(cell_checker, {}, &summary);
//   spdlog::info("{}", summary.BriefReport());     // "roadmap: 1000 nodes, 8742 edges, 0.07 s"
//   // Later, a query world that starts with the cell's objects and adds its own:
//   RoadmapSearch search(roadmap, query_checker);   // query_checker: shared_ptr<const ...>
//   const RoadmapSearchSummary r = search.FindPath(q_start, {q_goal}, Deadline(0.01));
//
// Nodes and edges are certified against the cell's world at build time. A query world the roadmap
// covers (Roadmap::Covers: its first objects are the cell's) differs only by the objects it adds,
// so the search checks nodes and edges against those alone; the edges that join the start and
// goals are checked against the whole world. As in Lazy PRM, edges are checked only on the
// shortest path found so far; an invalid one is removed and the search repeated. OmplPlanner
// searches its roadmaps after the straight segment. OMPL's LazyPRM, which checks everything
// against the whole world, misses the planner's goal (benchmarks/README.md, planning).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/planner.h"

namespace pickplace::motion {

struct RoadmapOptions {
  // Valid configurations sampled uniformly in the joint-limit box (fewer when
  // max_samples_per_node runs out): 1000 are ~0.28 rad apart in the RBE3001's 21 rad^3.
  int nodes = 1000;
  // Each node is joined to its `neighbors` nearest nodes (joint-space distance) where the
  // straight segment between them is valid.
  int neighbors = 15;
  // Nodes the start and each goal of a query may join, nearest first. Joins are checked lazily
  // (only those on a candidate path), so a generous number costs only where the near ones fail.
  int connect_neighbors = 40;
  // Weight of the distance-to-goal heuristic in the A* search (1: shortest roadmap path; w > 1:
  // fewer nodes reached, for a path at most w times longer, which the planner then shortens).
  double search_weight = 2.0;
  // Seed of the node sampler (the roadmap is a deterministic function of it and the cell).
  uint64_t seed = 20261213;
  // Uniform samples drawn per requested node before the build gives up on filling the roadmap
  // (a cell whose free space is a tiny share of the box).
  int max_samples_per_node = 200;

  bool IsValid(std::string* why) const;
};

// What Build() did.
struct RoadmapSummary {
  int nodes = 0;              // valid configurations kept
  int samples = 0;            // uniform samples drawn to find them
  int candidate_edges = 0;    // distinct nearest-neighbour pairs checked
  int edges = 0;              // those whose segment is valid
  int components = 0;         // connected components of the roadmap
  int largest_component = 0;  // nodes in the largest one
  double build_time_s = 0.0;

  // "roadmap: 1000 nodes (1234 samples), 8742 of 8743 edges valid, 1 component, 0.07 s".
  std::string BriefReport() const;
};

class Roadmap {
 public:
  // Samples and connects a roadmap certified against `checker`'s world, with the ball the checker
  // holds, if any (a roadmap for carrying motions: it covers checkers that hold a ball as large
  // or smaller, or none, since a smaller ball at the same tool point lies inside the larger).
  // Throws pickplace::Error when the options are invalid, or when the checker ignores an object
  // or the arm-arm pairs (what it certifies must hold for every checker Covers() accepts).
  static std::shared_ptr<const Roadmap> Build(const CollisionChecker& checker,
                                              const RoadmapOptions& options = RoadmapOptions(),
                                              RoadmapSummary* summary = nullptr);

  // Whether the certification carries over to `checker`: the same arm description (DH rows,
  // limits, collision volumes and margins), a held ball no larger than the
  // roadmap's (none when it was built empty-handed), and its world's first objects are this
  // roadmap's objects, in order and with the same kinds and shapes (an object it ignores, exempt or
  // inactive, only removes obstacles). `why` (may be null) receives the first difference.
  bool Covers(const CollisionChecker& checker, std::string* why = nullptr) const;

  const RoadmapOptions& options() const { return options_; }
  // Radius of the ball the certifying checker held [mm]; 0 when it held none.
  double held_radius() const { return held_radius_; }
  // The world the roadmap is certified against.
  const CollisionWorld& world() const { return world_; }
  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  int num_edges() const { return static_cast<int>(edges_.size()); }
  const JointVector& node(int i) const { return nodes_[i]; }

  struct Edge {
    int a = 0, b = 0;     // node indices, a < b
    double length = 0.0;  // joint-space length [rad]
  };
  const Edge& edge(int e) const { return edges_[e]; }
  // Node i's incident edges: adjacency_[offsets_[i] .. offsets_[i + 1]).
  struct Incidence {
    int neighbor = 0;
    int edge = 0;
    double length = 0.0;  // edge(edge).length, here so the search reads one array [rad]
  };
  const Incidence* incidence_begin(int i) const { return adjacency_.data() + offsets_[i]; }
  const Incidence* incidence_end(int i) const { return adjacency_.data() + offsets_[i + 1]; }
  // The `k` nodes nearest `q` (joint-space distance), nearest first.
  void Nearest(const JointVector& q, int k, std::vector<int>* out) const;

 private:
  Roadmap(const RobotModel& robot, CollisionWorld world, const RoadmapOptions& options);
  RobotModel robot_;
  CollisionWorld world_;
  RoadmapOptions options_;
  double held_radius_ = 0.0;  // [mm], of the certifying checker
  std::vector<JointVector> nodes_;
  std::vector<Edge> edges_;
  std::vector<int> offsets_;  // size num_nodes() + 1
  std::vector<Incidence> adjacency_;
};

enum class RoadmapSearchTermination {
  kFound,       // a path, every segment certified for the query world
  kNoPath,      // the roadmap holds no valid path between them for this query
  kTerminated,  // the termination condition ended the search
  kNotCovered,  // the query's checker has changed since set-up (it holds a larger ball than the
                // roadmap's) and the roadmap no longer covers it
};
const char* ToString(RoadmapSearchTermination termination);  // "found", "no path", ...

struct RoadmapSearchSummary {
  RoadmapSearchTermination termination = RoadmapSearchTermination::kNoPath;
  std::vector<JointVector> path;  // start, roadmap nodes, the reached goal [rad]
  int goal_index = -1;            // index into the goals given to FindPath
  int searches = 0;               // shortest-path searches run (1 + edges found invalid)
  int nodes_checked = 0;          // roadmap nodes checked against the added objects
  int edges_checked = 0;          // roadmap edges checked against the added objects
  int connections_checked = 0;    // start / goal edges checked against the whole query world

  bool ok() const { return termination == RoadmapSearchTermination::kFound; }
};

// Lazy search of one roadmap for queries against one checker. Holds the checker of the added
// objects and the per-query marks; not thread-safe (one per planner).
class RoadmapSearch {
 public:
  // `checker` must be covered by the roadmap (Roadmap::Covers); throws pickplace::Error otherwise.
  RoadmapSearch(std::shared_ptr<const Roadmap> roadmap,
                std::shared_ptr<const CollisionChecker> checker);
  ~RoadmapSearch();

  // A path from `start` to one of `goals` (all valid configurations of the query world) through
  // the roadmap; its segments are valid as straight joint-space segments.
  RoadmapSearchSummary FindPath(const JointVector& start, const std::vector<JointVector>& goals,
                                const Deadline& deadline);

  const Roadmap& roadmap() const { return *roadmap_; }

 private:
  // Mirrors the query checker's held ball and exempt and inactive added objects into the added
  // objects' checker (built on the first search: a fallback roadmap that is never searched costs
  // nothing).
  void SyncAddedObjects();

  std::shared_ptr<const Roadmap> roadmap_;
  std::shared_ptr<const CollisionChecker> checker_;
  std::unique_ptr<CollisionChecker> added_;  // the query world's objects beyond the roadmap's
  int first_added_ = 0;                      // index of the first added object in checker_'s world
  bool nothing_added_ = true;  // no added object in force: every roadmap node and edge is valid
  // Per node, the search's state: its cost, parents and heuristic, valid in the search (visit,
  // closed) or query (heuristic_query, check_query, near_goal_query) whose stamp they carry, and
  // the verdict of its check against the added objects. Stamps instead of clearing.
  struct NodeState {
    double cost = 0.0;
    double heuristic = 0.0;
    int parent = -1;
    int parent_edge = -1;
    uint32_t visit = 0;
    uint32_t closed = 0;
    uint32_t heuristic_query = 0;
    uint32_t check_query = 0;
    uint32_t near_goal_query = 0;
    bool valid = false;
  };
  struct EdgeState {
    uint32_t check_query = 0;
    bool valid = false;
  };
  std::vector<NodeState> node_;
  std::vector<EdgeState> edge_;
  uint32_t query_ = 0;
  uint32_t search_ = 0;
};

}  // namespace pickplace::motion
