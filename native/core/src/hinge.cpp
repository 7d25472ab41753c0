#include "polypipe/hinge.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "polypipe/errors.h"

namespace polypipe {

namespace {

// Box corner c has x bit 0, y bit 1, z bit 2. Faces list corners CCW from
// outside; faces 4 (+z) and 5 (-z) belong to the first and second axis arc.
constexpr int kBoxFaces[6][4] = {{1, 3, 7, 5}, {0, 4, 6, 2}, {2, 6, 7, 3},
                                 {0, 1, 5, 4}, {4, 5, 7, 6}, {0, 2, 3, 1}};
constexpr int kAxisFace[2] = {4, 5};
const Eigen::Vector2d kSquare[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};

Eigen::Vector3d corner_offset(const HingeFrame& f, int corner, double aspect) {
  return (corner & 1 ? 1.0 : -1.0) * f.x + (corner & 2 ? 1.0 : -1.0) * f.y +
         (corner & 4 ? aspect : -aspect) * f.z;
}

// Point on a box face from its square coordinates, relative to the node.
Eigen::Vector3d box_point(const HingeFrame& f, int face, const Eigen::Vector2d& uv, double aspect) {
  const auto c = [&](int k) { return corner_offset(f, kBoxFaces[face][k], aspect); };
  return (1 - uv.x()) * (1 - uv.y()) * c(0) + uv.x() * (1 - uv.y()) * c(1) +
         uv.x() * uv.y() * c(2) + (1 - uv.x()) * uv.y() * c(3);
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

struct ArcPoint {
  int slot;
  Eigen::Vector2d uv;
};

struct BoxHit {
  int face;
  Eigen::Vector2d uv;
};

// Where the ray from the node along `d` leaves the box: face and coordinates.
BoxHit intersect_box(const HingeFrame& f, const Eigen::Vector3d& d, double aspect) {
  const Eigen::Vector3d local(d.dot(f.x), d.dot(f.y), d.dot(f.z));
  const double limits[3] = {1.0, 1.0, aspect};
  double best = std::numeric_limits<double>::infinity();
  int face = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(local[k]) < 1e-12) continue;
    const double s = limits[k] / std::abs(local[k]);
    if (s < best) best = s, face = 2 * k + (local[k] > 0 ? 0 : 1);
  }
  const Eigen::Vector3d p = best * d;
  const Eigen::Vector3d c0 = corner_offset(f, kBoxFaces[face][0], aspect);
  const Eigen::Vector3d e1 = corner_offset(f, kBoxFaces[face][1], aspect) - c0;
  const Eigen::Vector3d e3 = corner_offset(f, kBoxFaces[face][3], aspect) - c0;
  Eigen::Vector2d uv((p - c0).dot(e1) / e1.squaredNorm(), (p - c0).dot(e3) / e3.squaredNorm());
  return {face, uv.cwiseMax(0.0).cwiseMin(1.0)};
}

// Quintic subdivision of one box face, recursively.
class FaceSubdivider {
 public:
  FaceSubdivider(const Skeleton& s, int node, int box_face, HingeLayout& layout,
                 const HingeOptions& options)
      : skeleton_(s), node_(node), box_face_(box_face), layout_(layout), options_(options) {}

  void run(const std::array<int, 4>& quad, const std::vector<ArcPoint>& arcs, int depth) {
    if (arcs.size() <= 1) {
      add_face(quad, arcs.empty() ? -1 : arcs[0].slot);
      return;
    }
    if (depth >= options_.max_depth) throw inseparable(arcs);
    std::array<Eigen::Vector2d, 4> p;
    for (int k = 0; k < 4; ++k) p[k] = uv_of(quad[k]);
    const Eigen::Vector2d c = (p[0] + p[1] + p[2] + p[3]) / 4.0;

    std::vector<double> rho(arcs.size());
    std::vector<int> sector(arcs.size());
    for (size_t i = 0; i < arcs.size(); ++i) {
      rho[i] = gauge(p, c, arcs[i].uv);
      sector[i] = sector_of(p, c, arcs[i].uv);
    }
    const double h = best_scale(rho, sector);
    ++layout_.subdivisions;

    // The new vertices sit around the arc nearest the centroid.
    const size_t nearest = std::min_element(rho.begin(), rho.end()) - rho.begin();
    std::array<int, 4> inner;
    for (int k = 0; k < 4; ++k) {
      inner[k] = static_cast<int>(layout_.vertices.size());
      HingeVertex v;
      v.box_face = box_face_;
      v.uv = c + h * (p[k] - c);
      v.center_uv = c;
      v.anchor_slot = arcs[nearest].slot;
      layout_.vertices.push_back(v);
    }
    std::vector<ArcPoint> inside, trapezoid[4];
    for (size_t i = 0; i < arcs.size(); ++i)
      (rho[i] < h ? inside : trapezoid[sector[i]]).push_back(arcs[i]);
    run(inner, inside, depth + 1);
    for (int k = 0; k < 4; ++k)
      run({quad[k], quad[(k + 1) % 4], inner[(k + 1) % 4], inner[k]}, trapezoid[k], depth + 1);
  }

 private:
  Eigen::Vector2d uv_of(int vertex) const {
    const HingeVertex& v = layout_.vertices[vertex];
    if (v.corner < 0) return v.uv;
    for (int k = 0; k < 4; ++k)
      if (kBoxFaces[box_face_][k] == v.corner) return kSquare[k];
    return v.uv;  // unreachable: a face's corners are its box face's corners
  }

  // Smallest h such that uv lies in the quad scaled by h about c.
  static double gauge(const std::array<Eigen::Vector2d, 4>& p, const Eigen::Vector2d& c,
                      const Eigen::Vector2d& uv) {
    double rho = 0.0;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d e = p[(k + 1) % 4] - p[k];
      const double at_center = cross2(e, c - p[k]);
      rho = std::max(rho, -cross2(e, uv - c) / at_center);
    }
    return rho;
  }

  // Which triangle (c, p_k, p_k+1) holds uv.
  static int sector_of(const std::array<Eigen::Vector2d, 4>& p, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& uv) {
    for (int k = 0; k < 4; ++k)
      if (cross2(p[k] - c, uv - c) >= 0 && cross2(p[(k + 1) % 4] - c, uv - c) < 0) return k;
    return 0;  // uv at the centroid
  }

  // The h in [min_h, max_h] giving the fewest arcs on the fullest new face;
  // ties go to the h nearest 1/2 for the best-shaped quads.
  double best_scale(const std::vector<double>& rho, const std::vector<int>& sector) const {
    std::vector<double> candidates = {0.5, options_.min_h, options_.max_h};
    std::vector<double> sorted = rho;
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 0; i + 1 < sorted.size(); ++i)
      candidates.push_back(0.5 * (sorted[i] + sorted[i + 1]));
    double best_h = 0.5;
    std::pair<int, double> best_score = {std::numeric_limits<int>::max(), 0.0};
    for (double h : candidates) {
      h = std::clamp(h, options_.min_h, options_.max_h);
      int counts[5] = {0, 0, 0, 0, 0};
      for (size_t i = 0; i < rho.size(); ++i) ++counts[rho[i] < h ? 4 : sector[i]];
      const std::pair<int, double> score = {*std::max_element(counts, counts + 5),
                                            std::abs(h - 0.5)};
      if (score < best_score) best_score = score, best_h = h;
    }
    return best_h;
  }

  void add_face(const std::array<int, 4>& quad, int slot) {
    if (slot >= 0) layout_.slot_face[slot] = static_cast<int>(layout_.faces.size());
    layout_.faces.push_back(quad);
    layout_.face_slot.push_back(slot);
  }

  SkeletonError inseparable(const std::vector<ArcPoint>& arcs) const {
    std::string names;
    for (const ArcPoint& a : arcs)
      names += (names.empty() ? "'" : ", '") +
               skeleton_.bones[skeleton_.arcs[skeleton_.nodes[node_].arcs[a.slot]].bone].name + "'";
    return SkeletonError("bones " + names + " leave " + skeleton_.describe_node(node_) +
                             " in (nearly) the same direction; the hinge cannot separate them",
                         skeleton_.bones[skeleton_.arcs[skeleton_.nodes[node_].arcs[arcs[0].slot]]
                                             .bone]
                             .name);
  }

  const Skeleton& skeleton_;
  int node_, box_face_;
  HingeLayout& layout_;
  const HingeOptions& options_;
};

Eigen::Vector3d axis_direction(const Skeleton& s, int node) {
  const SkeletonNode& n = s.nodes[node];
  const Eigen::Vector3d z = s.direction(node, n.axis[0]) - s.direction(node, n.axis[1]);
  if (z.norm() < 1e-6)
    throw SkeletonError("the two axis bones at " + s.describe_node(node) +
                            " point the same way; choose another axis",
                        s.bones[s.arcs[n.axis[0]].bone].name);
  return z.normalized();
}

bool is_axis(const SkeletonNode& n, int arc) { return arc == n.axis[0] || arc == n.axis[1]; }

Eigen::Vector3d flatten(const Eigen::Vector3d& d, const Eigen::Vector3d& z) {
  return d - d.dot(z) * z;
}

HingeFrame frame_from_x(const Eigen::Vector3d& z, const Eigen::Vector3d& x) {
  const Frame f = make_frame(z, x);
  return {f.u, f.v, z};
}

// Side face f (0..3: +x, -x, +y, -y) of the box: its outward normal.
Eigen::Vector3d side_normal(const HingeFrame& frame, int face) {
  const Eigen::Vector3d& n = face < 2 ? frame.x : frame.y;
  return face % 2 == 0 ? n : Eigen::Vector3d(-n);
}

// Per side face, the angle about the box's axis from its normal to the mean
// direction of the arcs that meet it (0 where none does).
std::array<double, 4> side_face_turns(const Skeleton& s, int node, const HingeFrame& frame,
                                      const HingeLayout& layout) {
  const SkeletonNode& n = s.nodes[node];
  std::array<Eigen::Vector3d, 4> mean;
  mean.fill(Eigen::Vector3d::Zero());
  for (size_t slot = 0; slot < n.arcs.size(); ++slot) {
    const int face = layout.slot_box_face[slot];
    if (face < 4 && !is_axis(n, n.arcs[slot]))
      mean[face] += flatten(s.direction(node, n.arcs[slot]), frame.z).normalized();
  }
  std::array<double, 4> turn{};
  for (int face = 0; face < 4; ++face) {
    const Eigen::Vector3d normal = side_normal(frame, face);
    if (mean[face].norm() > 1e-9)
      turn[face] = std::atan2(mean[face].dot(frame.z.cross(normal)), mean[face].dot(normal));
  }
  return turn;
}

}  // namespace

HingeFrame principal_hinge_frame(const Skeleton& s, int node) {
  const SkeletonNode& n = s.nodes[node];
  const Eigen::Vector3d z = axis_direction(s, node);
  Eigen::Matrix3d moment = Eigen::Matrix3d::Zero();
  for (int a : n.arcs)
    if (!is_axis(n, a)) {
      const Eigen::Vector3d p = flatten(s.direction(node, a), z);
      moment += p * p.transpose();
    }
  Eigen::Vector3d x = make_frame(z, Eigen::Vector3d::UnitX()).u;
  if (moment.trace() > 1e-12) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(moment);
    x = eig.eigenvectors().col(2);
  }
  // Deterministic sign: the first clearly off-axis arc lies on the +x side.
  for (int a : n.arcs) {
    if (is_axis(n, a)) continue;
    const double side = flatten(s.direction(node, a), z).dot(x);
    if (std::abs(side) > 1e-3) {
      if (side < 0) x = -x;
      break;
    }
  }
  return frame_from_x(z, x);
}

HingeFrame aligned_hinge_frame(const Skeleton& s, int node, const HingeLayout& reference,
                               const HingeOptions& options) {
  const SkeletonNode& n = s.nodes[node];
  const Eigen::Vector3d z = axis_direction(s, node);
  const Frame base = make_frame(z, Eigen::Vector3d::UnitX());
  const auto frame_at = [&](double angle) {
    return frame_from_x(z, std::cos(angle) * base.u + std::sin(angle) * base.v);
  };
  const auto cost = [&](double angle) {
    const HingeFrame f = frame_at(angle);
    double c = 0.0;
    for (size_t slot = 0; slot < n.arcs.size(); ++slot) {
      if (is_axis(n, n.arcs[slot])) continue;
      const Eigen::Vector3d arc = flatten(s.direction(node, n.arcs[slot]), z);
      const Eigen::Vector3d target =
          flatten(box_point(f, reference.slot_box_face[slot], reference.slot_uv[slot],
                            options.box_aspect),
                  z);
      if (arc.norm() < 1e-9 || target.norm() < 1e-9) continue;
      c += arc.norm() * (1.0 - arc.normalized().dot(target.normalized()));
    }
    return c;
  };
  constexpr int kSamples = 720;
  double best = 0.0, best_cost = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kSamples; ++i) {
    const double angle = 2 * M_PI * i / kSamples;
    const double c = cost(angle);
    if (c < best_cost) best_cost = c, best = angle;
  }
  // Golden-section refinement within one sample step.
  double lo = best - 2 * M_PI / kSamples, hi = best + 2 * M_PI / kSamples;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 40; ++it) {
    const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
    (cost(a) < cost(b) ? hi : lo) = (cost(a) < cost(b) ? b : a);
  }
  return frame_at(0.5 * (lo + hi));
}

HingeLayout build_hinge_layout(const Skeleton& s, int node, const HingeFrame& frame,
                               const HingeOptions& options) {
  const SkeletonNode& n = s.nodes[node];
  HingeLayout layout;
  const size_t slots = n.arcs.size();
  layout.slot_face.assign(slots, -1);
  layout.slot_box_face.assign(slots, -1);
  layout.slot_uv.assign(slots, Eigen::Vector2d::Zero());
  for (int c = 0; c < 8; ++c) {
    HingeVertex v;
    v.corner = c;
    layout.vertices.push_back(v);
  }
  std::vector<ArcPoint> on_face[6];
  for (size_t slot = 0; slot < slots; ++slot) {
    const int arc = n.arcs[slot];
    const BoxHit hit = is_axis(n, arc)
                           ? BoxHit{kAxisFace[arc == n.axis[0] ? 0 : 1], {0.5, 0.5}}
                           : intersect_box(frame, s.direction(node, arc), options.box_aspect);
    layout.slot_box_face[slot] = hit.face;
    layout.slot_uv[slot] = hit.uv;
    on_face[hit.face].push_back({static_cast<int>(slot), hit.uv});
  }
  for (int face = 0; face < 6; ++face) {
    FaceSubdivider sub(s, node, face, layout, options);
    sub.run({kBoxFaces[face][0], kBoxFaces[face][1], kBoxFaces[face][2], kBoxFaces[face][3]},
            on_face[face], 0);
  }
  return layout;
}

std::vector<ProjectionRay> hinge_projection_rays(const Skeleton& s, int node,
                                                 const HingeFrame& frame,
                                                 const HingeLayout& layout,
                                                 const HingeOptions& options) {
  const SkeletonNode& n = s.nodes[node];
  std::vector<ProjectionRay> rays;
  rays.reserve(layout.vertices.size());
  const std::array<double, 4> turn = side_face_turns(s, node, frame, layout);
  for (const HingeVertex& v : layout.vertices) {
    const int arc = v.corner >= 0 ? n.axis[v.corner & 4 ? 0 : 1] : n.arcs[v.anchor_slot];
    const int neighbour = s.arcs[arc].other(node);
    const Eigen::Vector3d t = s.tangent(neighbour, arc);
    Eigen::Vector3d d;
    if (v.corner >= 0) {
      // The end square at the axis neighbour, turned from the box's end
      // normal onto the path's tangent there.
      // Optionally each corner is turned about the axis by a share of the
      // mean of its two side faces' turns (HingeOptions::corner_turn_share).
      const Eigen::Vector3d end_normal = v.corner & 4 ? frame.z : -frame.z;
      Eigen::Vector3d local = corner_offset(frame, v.corner, 0.0);
      if (options.corner_turn_share != 0) {
        const double corner_turn = options.corner_turn_share * 0.5 *
                                   (turn[v.corner & 1 ? 0 : 1] + turn[v.corner & 2 ? 2 : 3]);
        local = Eigen::AngleAxisd(corner_turn, frame.z) * local;
      }
      d = Eigen::Quaterniond::FromTwoVectors(end_normal, t) * local;
    } else {
      d = box_point(frame, v.box_face, v.uv, options.box_aspect) -
          box_point(frame, v.box_face, v.center_uv, options.box_aspect);
      if (flatten(d, t).norm() < 1e-6 * d.norm() || d.norm() < 1e-12)
        d = box_point(frame, v.box_face, v.uv, options.box_aspect);
    }
    d = flatten(d, t);
    if (d.norm() < 1e-9) d = make_frame(t, d).u;
    rays.push_back({s.nodes[neighbour].position, d.normalized()});
  }
  return rays;
}

}  // namespace polypipe
