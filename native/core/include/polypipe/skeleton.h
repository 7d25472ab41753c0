// The sketched curve skeleton: bones of an armature become arcs, their joints
// nodes (Yao, Chu, Ju, Lee 2009, "Compatible quadrangulation by sketching",
// section "Sketching").
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace polypipe {

// One bone as drawn by the artist, in the mesh's coordinates.
struct Bone {
  std::string name;
  Eigen::Vector3d head = Eigen::Vector3d::Zero();
  Eigen::Vector3d tail = Eigen::Vector3d::Zero();
  std::string parent;      // kept for round trips; does not affect connectivity
  bool axis_head = false;  // one of the two axis arcs of the node at the head
  bool axis_tail = false;  // one of the two axis arcs of the node at the tail
};

struct SkeletonOptions {
  // Joints closer than this (absolute, in mesh units) are one node. The
  // pipeline sets it from a fraction of the mesh's bounding-box diagonal.
  double merge_distance = 1e-3;
};

struct SkeletonNode {
  Eigen::Vector3d position;
  std::vector<int> arcs;              // incident arcs
  std::array<int, 2> axis = {-1, -1}; // for valence >= 3: the two axis arcs
  bool axis_from_artist = false;
  int valence() const { return static_cast<int>(arcs.size()); }
};

struct SkeletonArc {
  std::array<int, 2> nodes;  // [0] towards the bone's head, [1] towards its tail
  int bone = -1;             // index into Skeleton::bones
  int part = 0;              // 0 for an unsplit bone; 0, 1, 2 for the pieces of a split one
  int other(int node) const { return nodes[0] == node ? nodes[1] : nodes[0]; }
};

// The skeleton graph. Bones are sorted by name so that skeletons of equal
// connectivity number their nodes and arcs identically.
struct Skeleton {
  std::vector<Bone> bones;
  std::vector<SkeletonNode> nodes;
  std::vector<SkeletonArc> arcs;
  int rings = 0;  // independent cycles: #arcs - #nodes + 1

  // Unit vector from `node` along `arc`.
  Eigen::Vector3d direction(int node, int arc) const;
  // Unit tangent at `node` for a path arriving through `arc`: at a node of
  // valence 2 the mean of the arriving and leaving directions, else the
  // arriving direction.
  Eigen::Vector3d tangent(int node, int arriving_arc) const;
  // Name of the bone an arc comes from, with the piece for split bones.
  std::string arc_name(int arc) const;
  // Names of the bones meeting at a node, for messages.
  std::string describe_node(int node) const;
};

// Builds the graph: merges joints, checks bones, picks default axes, and
// splits every path between two nodes of valence >= 3 so that it has at least
// two interior nodes (the paper splits such arcs in the middle; two nodes give
// each hinge its own face and a pipe between them, which keeps rings of two
// arcs between the same hinges manifold). Throws SkeletonError.
Skeleton build_skeleton(std::vector<Bone> bones, const SkeletonOptions& options = {});

// Uses the reference's axes at every node and checks that the connectivity is
// the same (same bones, joined the same way). Throws CompatibilityError naming
// the first bone that differs and `model`.
void match_skeleton(Skeleton& skeleton, const Skeleton& reference, const std::string& model);

}  // namespace polypipe
