#include "polypipe/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>

#include <Eigen/Geometry>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polypipe/errors.h"
#include "polypipe/surface.h"

namespace polypipe {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename Faces>
void check_indices(const Faces& F, Eigen::Index num_vertices, const std::string& what) {
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= num_vertices))
    throw MeshError(what + " has vertex indices out of range");
}

// ------------------------------------------------------------ stretch --

// The affine map of one triangle from its domain to 3D (Sander et al. 2001).
struct TriangleStretch {
  double a = 0, b = 0, c = 0;  // entries of the metric tensor Ss.Ss, Ss.St, St.St
  double area_2d = 0;          // signed: negative when the domain triangle is flipped
  double area_3d = 0;

  double l2_squared() const { return (a + c) / 2; }
  double larger_singular_value() const {
    return std::sqrt(((a + c) + std::sqrt((a - c) * (a - c) + 4 * b * b)) / 2);
  }
};

double signed_area(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& p2) {
  return ((p1.x() - p0.x()) * (p2.y() - p0.y()) - (p2.x() - p0.x()) * (p1.y() - p0.y())) / 2;
}

// Caller guarantees a non-zero domain area.
TriangleStretch triangle_stretch(const Eigen::Vector3d& q0, const Eigen::Vector3d& q1,
                                 const Eigen::Vector3d& q2, const Eigen::Vector2d& p0,
                                 const Eigen::Vector2d& p1, const Eigen::Vector2d& p2) {
  TriangleStretch t;
  t.area_2d = signed_area(p0, p1, p2);
  t.area_3d = (q1 - q0).cross(q2 - q0).norm() / 2;
  const double twice = 2 * t.area_2d;
  const Eigen::Vector3d Ss =
      (q0 * (p1.y() - p2.y()) + q1 * (p2.y() - p0.y()) + q2 * (p0.y() - p1.y())) / twice;
  const Eigen::Vector3d St =
      (q0 * (p2.x() - p1.x()) + q1 * (p0.x() - p2.x()) + q2 * (p1.x() - p0.x())) / twice;
  t.a = Ss.dot(Ss);
  t.b = Ss.dot(St);
  t.c = St.dot(St);
  return t;
}

// Sums of Sander's whole-map formulas; weights let a quad's two splits count half each.
class StretchSums {
 public:
  void add(const TriangleStretch& t, double weight = 1.0) {
    l2sq_area3_ += weight * t.l2_squared() * t.area_3d;
    l2sq_ += weight * t.l2_squared();
    weight_ += weight;
    area_3d_ += weight * t.area_3d;
    area_2d_ += weight * std::abs(t.area_2d);
    linf_ = std::max(linf_, t.larger_singular_value());
  }

  // Area-weighted rms of L2(T); unweighted if every triangle has zero 3D area.
  double l2() const {
    if (area_3d_ > 0) return std::sqrt(l2sq_area3_ / area_3d_);
    return weight_ > 0 ? std::sqrt(l2sq_ / weight_) : 0.0;
  }

  void write(StretchResult& r) const {
    const double scale = area_3d_ > 0 ? std::sqrt(area_2d_ / area_3d_) : 0.0;
    r.l2 = l2();
    r.l2_normalized = r.l2 * scale;
    r.linf = linf_;
    r.linf_normalized = linf_ * scale;
    r.area_3d = area_3d_;
    r.area_2d = area_2d_;
  }

 private:
  double l2sq_area3_ = 0, l2sq_ = 0, weight_ = 0, area_3d_ = 0, area_2d_ = 0, linf_ = 0;
};

const std::array<Eigen::Vector2d, 4> kUnitSquare = {
    Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(1, 1), Eigen::Vector2d(0, 1)};
// Both splits of a quad, as corner triples; all counter-clockwise in the square.
constexpr int kBothSplits[4][3] = {{0, 1, 2}, {0, 2, 3}, {0, 1, 3}, {1, 2, 3}};

// ----------------------------------------------------------- distance --

Eigen::Vector3d corner(const RowMatrix3d& V, int index) { return V.row(index).transpose(); }

// Random points uniform by area, and the vertices used by a face.
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> uniform;
  std::vector<Eigen::Vector3d> vertices;
};

// Running sum of triangle areas: back() is the total, and a uniform draw in
// [0, back()) picks a triangle with probability proportional to its area.
std::vector<double> cumulative_areas(const TriMesh& mesh) {
  std::vector<double> cumulative(mesh.F.rows());
  double area = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d p0 = corner(mesh.V, mesh.F(f, 0));
    area += (corner(mesh.V, mesh.F(f, 1)) - p0).cross(corner(mesh.V, mesh.F(f, 2)) - p0).norm() / 2;
    cumulative[f] = area;
  }
  return cumulative;
}

int sample_count(const TriMesh& mesh, const SurfaceDistanceOptions& options) {
  if (options.samples_per_unit_area <= 0) return std::max(0, options.samples);
  const double n = std::ceil(options.samples_per_unit_area * cumulative_areas(mesh).back());
  return static_cast<int>(std::min(n, double(std::numeric_limits<int>::max())));
}

SurfaceSamples sample_surface(const TriMesh& mesh, int count, std::uint64_t seed, int side) {
  SurfaceSamples s;
  const std::vector<double> cumulative = cumulative_areas(mesh);
  const double area = cumulative.back();
  // mt19937_64 is specified bit for bit, and the conversion to [0, 1) is
  // written out, so the samples are the same on every platform.
  std::seed_seq seq{std::uint32_t(seed), std::uint32_t(seed >> 32), std::uint32_t(side)};
  std::mt19937_64 rng(seq);
  const auto uniform01 = [&rng] { return double(rng() >> 11) * 0x1.0p-53; };
  if (area > 0) {
    s.uniform.reserve(count);
    for (int i = 0; i < count; ++i) {
      const double u = uniform01() * area;
      const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u);
      const Eigen::Index f = std::min<Eigen::Index>(it - cumulative.begin(), mesh.F.rows() - 1);
      const double r = std::sqrt(uniform01()), v = uniform01();
      s.uniform.push_back((1 - r) * corner(mesh.V, mesh.F(f, 0)) +
                          r * (1 - v) * corner(mesh.V, mesh.F(f, 1)) +
                          r * v * corner(mesh.V, mesh.F(f, 2)));
    }
  }
  std::vector<char> used(mesh.V.rows(), 0);
  for (Eigen::Index i = 0; i < mesh.F.size(); ++i) used[mesh.F.data()[i]] = 1;
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
    if (used[v]) s.vertices.push_back(corner(mesh.V, static_cast<int>(v)));
  return s;
}

std::vector<double> distances_to(const std::vector<Eigen::Vector3d>& points,
                                 const SurfaceQuery& surface) {
  // SurfaceQuery built and accelerated its AABB tree in its constructor, so
  // these const queries only read it and can run concurrently.
  std::vector<double> d(points.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 1024),
                    [&](const tbb::blocked_range<size_t>& range) {
                      for (size_t i = range.begin(); i != range.end(); ++i)
                        d[i] = surface.closest_point(points[i]).distance;
                    });
  return d;
}

struct OneSided {
  double hausdorff = 0, rms = 0;
};

OneSided one_sided(const SurfaceSamples& from, const SurfaceQuery& to) {
  OneSided r;
  const std::vector<double> du = distances_to(from.uniform, to);
  const std::vector<double> dv = distances_to(from.vertices, to);
  for (double d : dv) r.hausdorff = std::max(r.hausdorff, d);
  // Serial sums keep the result independent of thread scheduling.
  double sum = 0;
  for (double d : du) {
    r.hausdorff = std::max(r.hausdorff, d);
    sum += d * d;
  }
  if (!du.empty()) {
    r.rms = std::sqrt(sum / du.size());
  } else if (!dv.empty()) {  // no area to sample: vertices are all there is
    for (double d : dv) sum += d * d;
    r.rms = std::sqrt(sum / dv.size());
  }
  return r;
}

// -------------------------------------------------------- quad quality --

// A quad's edges, edge[i] from corner i to i + 1, each computed once: corner
// i turns from edge[i] to minus edge[i - 1], which is bit for bit what
// p[i - 1] - p[i] would give.
struct QuadCorners {
  std::array<Eigen::Vector3d, 4> edge;
  std::array<double, 4> length;
  Eigen::Vector3d normal;  // unit vector area; zero if degenerate
  bool degenerate = false;
};

QuadCorners quad_corners(const std::array<Eigen::Vector3d, 4>& p) {
  QuadCorners c;
  double longest = 0, shortest = kInf;
  for (int i = 0; i < 4; ++i) {
    c.edge[i] = p[(i + 1) % 4] - p[i];
    const double l = c.edge[i].squaredNorm();
    c.length[i] = std::sqrt(l);
    longest = std::max(longest, l);
    shortest = std::min(shortest, l);
  }
  const Eigen::Vector3d n = (p[2] - p[0]).cross(p[3] - p[1]);
  // Relative test, so the verdict does not depend on the model's units.
  c.degenerate = shortest == 0 || n.norm() <= 1e-12 * longest;
  c.normal = c.degenerate ? Eigen::Vector3d::Zero() : Eigen::Vector3d(n.normalized());
  return c;
}

// The four corner positions of quad q, in order.
std::array<Eigen::Vector3d, 4> corner_positions(const QuadMesh& mesh, Eigen::Index q) {
  std::array<Eigen::Vector3d, 4> p;
  for (int i = 0; i < 4; ++i) p[i] = corner(mesh.V, mesh.Q(q, i));
  return p;
}

QuadCorners quad_corners(const QuadMesh& mesh, Eigen::Index q) { return quad_corners(corner_positions(mesh, q)); }

struct CornerMeasure {
  double angle_degrees = 0;
  double scaled_jacobian = 0;
};

// The turn of corner i's edges about the quad's normal over their lengths
// (0 for a degenerate quad). Apart from the angle: untangling asks for it
// millions of times, and the atan2 would be a tenth of its work.
double corner_scaled_jacobian(const QuadCorners& c, int i) {
  if (c.degenerate) return 0;
  const int before = (i + 3) % 4;
  return c.edge[before].cross(c.edge[i]).dot(c.normal) / (c.length[i] * c.length[before]);
}

CornerMeasure corner_measure(const QuadCorners& c, int i) {
  const Eigen::Vector3d& e1 = c.edge[i];
  const Eigen::Vector3d& before = c.edge[(i + 3) % 4];
  const Eigen::Vector3d cross = before.cross(e1);
  CornerMeasure m;
  m.angle_degrees = std::atan2(cross.norm(), -e1.dot(before)) * 180 / EIGEN_PI;
  if (c.degenerate) return m;
  m.scaled_jacobian = corner_scaled_jacobian(c, i);
  // A reflex corner turns against the quad's normal: its interior angle is the
  // outer one, so a dart's corners still sum to 360 and its deviation shows.
  if (cross.dot(c.normal) < 0) m.angle_degrees = 360 - m.angle_degrees;
  return m;
}

void add_valences(const QuadMesh& mesh, QuadQualityResult& r) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(4 * mesh.Q.rows());
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q)
    for (int i = 0; i < 4; ++i) {
      const int a = mesh.Q(q, i), b = mesh.Q(q, (i + 1) % 4);
      if (a != b) edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  std::vector<int> valence(mesh.V.rows(), 0);
  std::vector<char> boundary(mesh.V.rows(), 0);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    ++valence[edges[i].first];
    ++valence[edges[i].second];
    if (j - i == 1) boundary[edges[i].first] = boundary[edges[i].second] = 1;
    i = j;
  }
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    if (valence[v] == 0) continue;  // not used by any quad
    if (boundary[v]) {
      ++r.boundary_vertices;
      continue;
    }
    if (valence[v] != 4) ++r.irregular_vertices;
    if (static_cast<int>(r.valence_histogram.size()) <= valence[v])
      r.valence_histogram.resize(valence[v] + 1, 0);
    ++r.valence_histogram[valence[v]];
  }
}

}  // namespace

// ------------------------------------------------------------------ API --

namespace {

// Per-patch sums of one map, for StretchResult::within_patches and patch_areas.
class PatchSums {
 public:
  void add(int patch, const TriangleStretch& t, double weight = 1.0) {
    if (patch >= static_cast<int>(l2sq_area3_.size())) {
      l2sq_area3_.resize(patch + 1, 0.0);
      area_3d_.resize(patch + 1, 0.0);
      area_2d_.resize(patch + 1, 0.0);
    }
    l2sq_area3_[patch] += weight * t.l2_squared() * t.area_3d;
    area_3d_[patch] += weight * t.area_3d;
    area_2d_[patch] += weight * std::abs(t.area_2d);
  }

  void write(StretchResult& r) const {
    double weight = 0, l2sq_area3 = 0;
    for (size_t p = 0; p < area_2d_.size(); ++p) {
      if (area_2d_[p] <= 0) continue;
      weight += area_3d_[p] * area_3d_[p] / area_2d_[p];
      l2sq_area3 += l2sq_area3_[p];
    }
    if (weight <= 0 || r.area_3d <= 0) return;
    r.within_patches = std::sqrt(l2sq_area3 / weight);
    r.patch_areas = std::sqrt(weight * r.area_2d) / r.area_3d;
  }

 private:
  std::vector<double> l2sq_area3_, area_3d_, area_2d_;
};

// Both parameterization_stretch overloads; `patch` may be null.
StretchResult map_stretch(const RowMatrix3d& V3, const RowMatrix2d& UV, const RowMatrix3i& F,
                          const Eigen::VectorXi* patch, const StretchOptions& options) {
  if (V3.rows() != UV.rows())
    throw MeshError("parameterization has " + std::to_string(UV.rows()) + " UVs for " +
                    std::to_string(V3.rows()) + " vertices");
  check_indices(F, V3.rows(), "parameterization");
  if (patch && (patch->size() != F.rows() || (patch->size() > 0 && patch->minCoeff() < 0)))
    throw MeshError("parameterization has " + std::to_string(patch->size()) + " patch ids for " +
                    std::to_string(F.rows()) + " triangles, or a negative one");
  const double uv_diag =
      UV.rows() > 0 ? (UV.colwise().maxCoeff() - UV.colwise().minCoeff()).norm() : 0.0;
  const double min_area = options.degenerate_tolerance * uv_diag * uv_diag;

  StretchResult r;
  r.per_face.resize(F.rows());
  StretchSums sums;
  PatchSums by_patch;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector2d p0 = UV.row(F(f, 0)), p1 = UV.row(F(f, 1)), p2 = UV.row(F(f, 2));
    if (std::abs(signed_area(p0, p1, p2)) <= min_area) {
      ++r.degenerate;
      r.per_face[f] = kInf;
      continue;
    }
    const TriangleStretch t = triangle_stretch(corner(V3, F(f, 0)), corner(V3, F(f, 1)),
                                               corner(V3, F(f, 2)), p0, p1, p2);
    if (t.area_2d < 0) ++r.flipped;
    r.per_face[f] = std::sqrt(t.l2_squared());
    sums.add(t);
    if (patch) by_patch.add((*patch)(f), t);
  }
  sums.write(r);
  if (patch) by_patch.write(r);
  return r;
}

}  // namespace

StretchResult parameterization_stretch(const RowMatrix3d& V3, const RowMatrix2d& UV,
                                       const RowMatrix3i& F, const StretchOptions& options) {
  return map_stretch(V3, UV, F, nullptr, options);
}

StretchResult parameterization_stretch(const RowMatrix3d& V3, const RowMatrix2d& UV,
                                       const RowMatrix3i& F, const Eigen::VectorXi& patch,
                                       const StretchOptions& options) {
  return map_stretch(V3, UV, F, &patch, options);
}

StretchResult quad_mesh_stretch(const QuadMesh& mesh) {
  check_indices(mesh.Q, mesh.V.rows(), "quad mesh");
  StretchResult r;
  r.per_face.resize(mesh.Q.rows());
  StretchSums sums;
  PatchSums by_quad;
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q) {
    StretchSums quad;
    for (const auto& tri : kBothSplits) {
      const TriangleStretch t = triangle_stretch(
          corner(mesh.V, mesh.Q(q, tri[0])), corner(mesh.V, mesh.Q(q, tri[1])),
          corner(mesh.V, mesh.Q(q, tri[2])), kUnitSquare[tri[0]], kUnitSquare[tri[1]],
          kUnitSquare[tri[2]]);
      quad.add(t, 0.5);
      sums.add(t, 0.5);
      by_quad.add(static_cast<int>(q), t, 0.5);
    }
    r.per_face[q] = quad.l2();
  }
  sums.write(r);
  by_quad.write(r);
  return r;
}

namespace {

void check_distance_input(const TriMesh& a, const TriMesh& b) {
  if (a.F.rows() == 0 || b.F.rows() == 0)
    throw MeshError("surface distance needs two meshes with faces");
  check_indices(a.F, a.V.rows(), "mesh a");
  check_indices(b.F, b.V.rows(), "mesh b");
}

// Both one-sided distances; the meshes are checked.
SurfaceDistanceResult two_sided_distance(const TriMesh& a, const SurfaceQuery& qa, const TriMesh& b,
                                         const SurfaceDistanceOptions& options) {
  const SurfaceSamples sa = sample_surface(a, sample_count(a, options), options.seed, 0);
  const SurfaceSamples sb = sample_surface(b, sample_count(b, options), options.seed, 1);
  const SurfaceQuery qb(b);
  const OneSided ab = one_sided(sa, qb), ba = one_sided(sb, qa);

  SurfaceDistanceResult r;
  r.hausdorff_a_to_b = ab.hausdorff;
  r.hausdorff_b_to_a = ba.hausdorff;
  r.rms_a_to_b = ab.rms;
  r.rms_b_to_a = ba.rms;
  r.hausdorff = std::max(ab.hausdorff, ba.hausdorff);
  r.rms = std::sqrt((ab.rms * ab.rms + ba.rms * ba.rms) / 2);
  r.diagonal = bounding_box_diagonal(a.V);
  r.hausdorff_relative = r.diagonal > 0 ? r.hausdorff / r.diagonal : 0.0;
  r.rms_relative = r.diagonal > 0 ? r.rms / r.diagonal : 0.0;
  r.samples_a = static_cast<int>(sa.uniform.size() + sa.vertices.size());
  r.samples_b = static_cast<int>(sb.uniform.size() + sb.vertices.size());
  return r;
}

}  // namespace

TriMesh triangulate_shorter_diagonal(const QuadMesh& mesh) {
  TriMesh tri;
  tri.V = mesh.V;
  tri.F.resize(2 * mesh.Q.rows(), 3);
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q) {
    const auto& Q = mesh.Q;
    const double d02 = (corner(mesh.V, Q(q, 0)) - corner(mesh.V, Q(q, 2))).squaredNorm();
    const double d13 = (corner(mesh.V, Q(q, 1)) - corner(mesh.V, Q(q, 3))).squaredNorm();
    if (d02 <= d13) {
      tri.F.row(2 * q) << Q(q, 0), Q(q, 1), Q(q, 2);
      tri.F.row(2 * q + 1) << Q(q, 0), Q(q, 2), Q(q, 3);
    } else {
      tri.F.row(2 * q) << Q(q, 0), Q(q, 1), Q(q, 3);
      tri.F.row(2 * q + 1) << Q(q, 1), Q(q, 2), Q(q, 3);
    }
  }
  return tri;
}

SurfaceDistanceResult surface_distance(const TriMesh& a, const TriMesh& b,
                                       const SurfaceDistanceOptions& options) {
  check_distance_input(a, b);
  return two_sided_distance(a, SurfaceQuery(a), b, options);
}

SurfaceDistanceResult surface_distance(const TriMesh& a, const QuadMesh& b,
                                       const SurfaceDistanceOptions& options) {
  check_indices(b.Q, b.V.rows(), "quad mesh b");
  return surface_distance(a, triangulate_shorter_diagonal(b), options);
}

SurfaceDistanceResult surface_distance(const TriMesh& a, const SurfaceQuery& a_surface,
                                       const QuadMesh& b, const SurfaceDistanceOptions& options) {
  check_indices(b.Q, b.V.rows(), "quad mesh b");
  const TriMesh triangles = triangulate_shorter_diagonal(b);
  check_distance_input(a, triangles);
  return two_sided_distance(a, a_surface, triangles, options);
}

double quad_min_scaled_jacobian(const QuadMesh& mesh, Eigen::Index q) {
  return quad_min_scaled_jacobian(corner_positions(mesh, q));
}

double quad_min_scaled_jacobian(const std::array<Eigen::Vector3d, 4>& corners) {
  const QuadCorners c = quad_corners(corners);
  double smallest = 1.0;
  for (int i = 0; i < 4; ++i) smallest = std::min(smallest, corner_scaled_jacobian(c, i));
  return smallest;
}

QuadQualityResult quad_quality(const QuadMesh& mesh) {
  check_indices(mesh.Q, mesh.V.rows(), "quad mesh");
  QuadQualityResult r;
  r.per_quad_scaled_jacobian.resize(mesh.Q.rows());
  double deviation_sum = 0;
  r.min_angle = mesh.Q.rows() > 0 ? 180.0 : 0.0;
  r.min_scaled_jacobian = mesh.Q.rows() > 0 ? 1.0 : 0.0;
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q) {
    const QuadCorners c = quad_corners(mesh, q);
    double quad_min = 1.0;
    for (int i = 0; i < 4; ++i) {
      const CornerMeasure m = corner_measure(c, i);
      deviation_sum += std::abs(m.angle_degrees - 90);
      r.min_angle = std::min(r.min_angle, m.angle_degrees);
      r.max_angle = std::max(r.max_angle, m.angle_degrees);
      quad_min = std::min(quad_min, m.scaled_jacobian);
    }
    r.per_quad_scaled_jacobian[q] = quad_min;
    r.min_scaled_jacobian = std::min(r.min_scaled_jacobian, quad_min);
    if (c.degenerate) ++r.degenerate_quads;
    else if (quad_min < 0) ++r.inverted_quads;
  }
  if (mesh.Q.rows() > 0) r.mean_angle_deviation = deviation_sum / (4.0 * mesh.Q.rows());
  add_valences(mesh, r);
  return r;
}

double quad_facing_cosine(const std::array<Eigen::Vector3d, 4>& corners, const Eigen::Vector3d& under) {
  const double length = under.norm();
  return length > 0 ? quad_corners(corners).normal.dot(under) / length : 0.0;
}

SurfaceFacingResult surface_facing(const SurfaceQuery& surface, const QuadMesh& mesh) {
  check_indices(mesh.Q, mesh.V.rows(), "quad mesh");
  std::vector<Eigen::Vector3d> normal(mesh.V.rows());
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, mesh.V.rows()), [&](const auto& range) {
    for (Eigen::Index v = range.begin(); v != range.end(); ++v)
      normal[v] = surface.face_normal(surface.closest_point(mesh.V.row(v).transpose()).face);
  });
  SurfaceFacingResult r;
  r.per_quad_cosine.resize(mesh.Q.rows());
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q) {
    Eigen::Vector3d under = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) under += normal[mesh.Q(q, k)];
    r.per_quad_cosine[q] = quad_facing_cosine(corner_positions(mesh, q), under);
    r.turned_over_quads += r.per_quad_cosine[q] < 0;
  }
  return r;
}

ValidityReport validity(const QuadMesh& mesh, int expected_genus) {
  check_indices(mesh.Q, mesh.V.rows(), "quad mesh");
  ValidityReport r;
  r.topology = analyze_topology(mesh.Q, static_cast<int>(mesh.V.rows()));
  r.closed = r.topology.closed();
  r.manifold = r.topology.manifold();
  r.oriented = r.topology.oriented();
  r.components = r.topology.components;
  r.genus = r.topology.genus();
  r.expected_genus = expected_genus;
  const QuadQualityResult q = quad_quality(mesh);
  r.inverted_quads = q.inverted_quads;
  r.degenerate_quads = q.degenerate_quads;
  return r;
}

}  // namespace polypipe
