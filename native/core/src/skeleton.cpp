#include "polypipe/skeleton.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <sstream>

#include "polypipe/errors.h"
#include "find_root.h"

namespace polypipe {

Eigen::Vector3d Skeleton::direction(int node, int arc) const {
  const int other = arcs[arc].other(node);
  return (nodes[other].position - nodes[node].position).normalized();
}

Eigen::Vector3d Skeleton::tangent(int node, int arriving_arc) const {
  const Eigen::Vector3d in = -direction(node, arriving_arc);
  if (nodes[node].valence() != 2) return in;
  const auto& a = nodes[node].arcs;
  const Eigen::Vector3d out = direction(node, a[0] == arriving_arc ? a[1] : a[0]);
  const Eigen::Vector3d mean = in + out;
  return mean.norm() > 1e-6 ? mean.normalized() : in;  // a hairpin keeps the arriving direction
}

std::string Skeleton::arc_name(int arc) const {
  const SkeletonArc& a = arcs[arc];
  const std::string& name = bones[a.bone].name;
  int pieces = 0;
  for (const auto& b : arcs) pieces += b.bone == a.bone;
  return pieces > 1 ? name + " (part " + std::to_string(a.part + 1) + ")" : name;
}

std::string Skeleton::describe_node(int node) const {
  std::set<std::string> names;
  for (int a : nodes[node].arcs) names.insert("'" + bones[arcs[a].bone].name + "'");
  std::ostringstream out;
  out << "the joint of ";
  bool first = true;
  for (const auto& n : names) {
    out << (first ? "" : ", ") << n;
    first = false;
  }
  return out.str();
}

namespace {

using detail::find_root;

void check_bones(const std::vector<Bone>& bones, double merge_distance) {
  if (bones.empty()) throw SkeletonError("the skeleton has no bones");
  std::set<std::string> names;
  for (const Bone& b : bones) {
    if (b.name.empty()) throw SkeletonError("a bone has no name");
    if (!names.insert(b.name).second)
      throw SkeletonError("two bones are named '" + b.name + "'", b.name);
    if (!b.head.allFinite() || !b.tail.allFinite())
      throw SkeletonError("bone '" + b.name + "' has NaN or infinite coordinates", b.name);
    const double length = (b.tail - b.head).norm();
    if (length <= merge_distance) {
      std::ostringstream msg;
      msg << "bone '" << b.name << "' is too short (" << length
          << ") : it must be longer than the joint merge tolerance (" << merge_distance << ")";
      throw SkeletonError(msg.str(), b.name);
    }
  }
}

// Merges bone ends closer than the tolerance; endpoint 2i is bone i's head,
// 2i+1 its tail. Nodes are numbered by first appearance.
std::vector<int> merge_joints(const std::vector<Bone>& bones, double merge_distance,
                              std::vector<SkeletonNode>& nodes) {
  const int n = static_cast<int>(bones.size()) * 2;
  auto point = [&](int e) -> const Eigen::Vector3d& {
    return e % 2 == 0 ? bones[e / 2].head : bones[e / 2].tail;
  };
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if ((point(i) - point(j)).norm() <= merge_distance)
        parent[find_root(parent, j)] = find_root(parent, i);
  std::vector<int> node_of_root(n, -1), node_of(n), count;
  for (int e = 0; e < n; ++e) {
    const int r = find_root(parent, e);
    if (node_of_root[r] < 0) {
      node_of_root[r] = static_cast<int>(nodes.size());
      nodes.push_back({Eigen::Vector3d::Zero(), {}, {-1, -1}, false});
      count.push_back(0);
    }
    node_of[e] = node_of_root[r];
    nodes[node_of[e]].position += point(e);
    ++count[node_of[e]];
  }
  for (size_t k = 0; k < nodes.size(); ++k) nodes[k].position /= count[k];
  return node_of;
}

// Shortest distance between segments [p0, p1] and [q0, q1] (Ericson,
// "Real-Time Collision Detection", 5.1.9), for segments of non-zero length.
double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                        const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double c = d1.dot(r), b = d1.dot(d2), denom = a * e - b * b;
  double s = denom > 1e-12 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0) t = 0, s = std::clamp(-c / a, 0.0, 1.0);
  else if (t > 1) t = 1, s = std::clamp((b - c) / a, 0.0, 1.0);
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

// Bones meet only at joints: two bones without a common joint that touch
// would give intersecting pipes. "Touch" is a tenth of the merge tolerance:
// authored fixtures pass bones within a third of it (diplodocus' thigh past
// its spine) and still get a valid poly-pipe.
void check_no_crossings(const std::vector<Bone>& bones, const std::vector<int>& node_of,
                        double merge_distance) {
  const double touching = 0.1 * merge_distance;
  for (size_t i = 0; i < bones.size(); ++i)
    for (size_t j = i + 1; j < bones.size(); ++j) {
      const int hi = node_of[2 * i], ti = node_of[2 * i + 1];
      const int hj = node_of[2 * j], tj = node_of[2 * j + 1];
      if (hi == hj || hi == tj || ti == hj || ti == tj) continue;
      const double d = segment_distance(bones[i].head, bones[i].tail, bones[j].head, bones[j].tail);
      if (d <= touching) {
        std::ostringstream msg;
        msg << "bones '" << bones[i].name << "' and '" << bones[j].name
            << "' cross (they come within " << d << " of each other away from any joint); bones "
            << "may only meet at joints: join them there or move one";
        throw SkeletonError(msg.str(), bones[i].name);
      }
    }
}

void check_connected(const Skeleton& s) {
  std::vector<char> seen(s.nodes.size(), 0);
  std::vector<int> stack = {0};
  seen[0] = 1;
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    for (int a : s.nodes[v].arcs) {
      const int w = s.arcs[a].other(v);
      if (!seen[w]) seen[w] = 1, stack.push_back(w);
    }
  }
  for (const SkeletonArc& a : s.arcs)
    if (!seen[a.nodes[0]]) {
      const std::string& name = s.bones[a.bone].name;
      throw SkeletonError("the skeleton is not connected: bone '" + name +
                              "' is not joined to bone '" + s.bones[0].name + "'",
                          name);
    }
}

void choose_axes(Skeleton& s) {
  for (int v = 0; v < static_cast<int>(s.nodes.size()); ++v) {
    SkeletonNode& node = s.nodes[v];
    std::vector<int> marked;
    for (int a : node.arcs) {
      const SkeletonArc& arc = s.arcs[a];
      const Bone& bone = s.bones[arc.bone];
      if (arc.nodes[0] == v ? bone.axis_head : bone.axis_tail) marked.push_back(a);
    }
    if (node.valence() < 3) {
      // Only a branching joint has axes: a mark elsewhere is a leftover or a
      // mark on the wrong end, and silently ignoring it would hide that.
      if (!marked.empty()) {
        const SkeletonArc& arc = s.arcs[marked[0]];
        const std::string& name = s.bones[arc.bone].name;
        throw SkeletonError("bone '" + name + "' marks its " + (arc.nodes[0] == v ? "head" : "tail") +
                                " as an axis, but that joint is not a branching joint (" +
                                std::to_string(node.valence()) +
                                " bone(s) meet there, axes need 3 or more); clear the mark or "
                                "mark the bone's other end",
                            name);
      }
      continue;
    }
    if (marked.size() == 2) {
      node.axis = {marked[0], marked[1]};
      node.axis_from_artist = true;
      continue;
    }
    if (!marked.empty())
      throw SkeletonError("at " + s.describe_node(v) + ", " + std::to_string(marked.size()) +
                              " bone ends are marked as axis; mark exactly two or none",
                          s.bones[s.arcs[marked[0]].bone].name);
    double best = 2.0;
    for (size_t i = 0; i < node.arcs.size(); ++i)
      for (size_t j = i + 1; j < node.arcs.size(); ++j) {
        const double c = s.direction(v, node.arcs[i]).dot(s.direction(v, node.arcs[j]));
        if (c < best) best = c, node.axis = {node.arcs[i], node.arcs[j]};
      }
  }
}

// Splits `arc` at the given fractions along it (from nodes[0] to nodes[1]).
// The piece at nodes[0] keeps the arc's index so that axis references there
// stay valid; the axis reference at nodes[1] moves to the last piece.
void split_arc(Skeleton& s, int arc, const std::vector<double>& fractions) {
  const SkeletonArc original = s.arcs[arc];
  const Eigen::Vector3d p0 = s.nodes[original.nodes[0]].position;
  const Eigen::Vector3d p1 = s.nodes[original.nodes[1]].position;
  const int end = original.nodes[1];
  // Pieces of this bone after the split one move up to keep parts in order.
  const int pieces = static_cast<int>(fractions.size());
  for (auto& a : s.arcs)
    if (a.bone == original.bone && a.part > original.part) a.part += pieces;
  int previous_node = original.nodes[0];
  int previous_arc = arc;
  for (int k = 0; k < pieces; ++k) {
    const int node = static_cast<int>(s.nodes.size());
    s.nodes.push_back({p0 + fractions[k] * (p1 - p0), {}, {-1, -1}, false});
    s.arcs[previous_arc].nodes = {previous_node, node};
    s.nodes[node].arcs.push_back(previous_arc);
    const int next_arc = static_cast<int>(s.arcs.size());
    s.arcs.push_back({{node, end}, original.bone, original.part + k + 1});
    s.nodes[node].arcs.push_back(next_arc);
    previous_node = node;
    previous_arc = next_arc;
  }
  SkeletonNode& end_node = s.nodes[end];
  std::replace(end_node.arcs.begin(), end_node.arcs.end(), arc, previous_arc);
  for (int& a : end_node.axis)
    if (a == arc) a = previous_arc;
}

// Every path between two nodes of valence >= 3 gets at least two interior
// nodes. Which arc is split depends on connectivity only (not on lengths), so
// skeletons of equal connectivity stay equal.
void split_hinge_to_hinge_paths(Skeleton& s) {
  const int original_arcs = static_cast<int>(s.arcs.size());
  std::vector<char> visited(original_arcs, 0);
  for (int v = 0; v < static_cast<int>(s.nodes.size()); ++v) {
    if (s.nodes[v].valence() < 3) continue;
    for (int first : std::vector<int>(s.nodes[v].arcs)) {
      if (first >= original_arcs || visited[first]) continue;
      std::vector<int> path = {first};
      int node = s.arcs[first].other(v);
      while (s.nodes[node].valence() == 2) {
        const auto& arcs = s.nodes[node].arcs;
        const int next = arcs[0] == path.back() ? arcs[1] : arcs[0];
        path.push_back(next);
        node = s.arcs[next].other(node);
      }
      for (int a : path) visited[a] = 1;
      if (s.nodes[node].valence() < 3) continue;
      if (path.size() == 1) split_arc(s, path[0], {1.0 / 3.0, 2.0 / 3.0});
      else if (path.size() == 2) split_arc(s, std::min(path[0], path[1]), {0.5});
    }
  }
}

}  // namespace

Skeleton build_skeleton(std::vector<Bone> bones, const SkeletonOptions& options) {
  check_bones(bones, options.merge_distance);
  std::stable_sort(bones.begin(), bones.end(),
                   [](const Bone& a, const Bone& b) { return a.name < b.name; });
  Skeleton s;
  s.bones = std::move(bones);
  const std::vector<int> node_of = merge_joints(s.bones, options.merge_distance, s.nodes);
  for (int b = 0; b < static_cast<int>(s.bones.size()); ++b) {
    const int h = node_of[2 * b], t = node_of[2 * b + 1];
    if (h == t)
      throw SkeletonError("bone '" + s.bones[b].name +
                              "' starts and ends at the same joint (its ends were merged)",
                          s.bones[b].name);
    s.arcs.push_back({{h, t}, b, 0});
    s.nodes[h].arcs.push_back(b);
    s.nodes[t].arcs.push_back(b);
  }
  check_connected(s);
  check_no_crossings(s.bones, node_of, options.merge_distance);
  s.rings = static_cast<int>(s.arcs.size()) - static_cast<int>(s.nodes.size()) + 1;
  choose_axes(s);
  split_hinge_to_hinge_paths(s);
  return s;
}

void match_skeleton(Skeleton& skeleton, const Skeleton& reference, const std::string& model) {
  const std::string who = "model '" + model + "'";
  // Bones are sorted by name in both: walk them together to find the first
  // missing and the first extra name.
  std::string missing, extra;
  for (size_t i = 0, j = 0; i < skeleton.bones.size() || j < reference.bones.size();) {
    const bool ours_left = i < skeleton.bones.size(), theirs_left = j < reference.bones.size();
    if (ours_left && theirs_left && skeleton.bones[i].name == reference.bones[j].name) {
      ++i, ++j;
    } else if (!ours_left || (theirs_left && reference.bones[j].name < skeleton.bones[i].name)) {
      if (missing.empty()) missing = reference.bones[j].name;
      ++j;
    } else {
      if (extra.empty()) extra = skeleton.bones[i].name;
      ++i;
    }
  }
  if (!missing.empty() || !extra.empty()) {
    std::string msg = who;
    if (!missing.empty()) msg += " has no bone '" + missing + "' (the reference has it)";
    if (!missing.empty() && !extra.empty()) msg += " and";
    if (!extra.empty()) msg += " has bone '" + extra + "' that the reference lacks";
    throw CompatibilityError(msg + "; bones correspond by name");
  }
  if (skeleton.nodes.size() != reference.nodes.size() ||
      skeleton.arcs.size() != reference.arcs.size()) {
    // Find the first bone whose ends meet other bones than in the reference.
    for (size_t a = 0; a < std::min(skeleton.arcs.size(), reference.arcs.size()); ++a)
      if (skeleton.arcs[a].nodes != reference.arcs[a].nodes)
        throw CompatibilityError(who + ": bone '" + skeleton.arc_name(a) +
                                 "' is joined to other bones than in the reference");
    throw CompatibilityError(who + " has " + std::to_string(skeleton.nodes.size()) +
                             " joints where the reference has " +
                             std::to_string(reference.nodes.size()));
  }
  for (size_t a = 0; a < skeleton.arcs.size(); ++a)
    if (skeleton.arcs[a].nodes != reference.arcs[a].nodes)
      throw CompatibilityError(who + ": bone '" + skeleton.arc_name(a) +
                               "' is joined to other bones than in the reference (check that "
                               "its head and tail point the same way)");
  for (size_t v = 0; v < skeleton.nodes.size(); ++v) {
    skeleton.nodes[v].axis = reference.nodes[v].axis;
    skeleton.nodes[v].axis_from_artist = reference.nodes[v].axis_from_artist;
  }
}

}  // namespace polypipe
