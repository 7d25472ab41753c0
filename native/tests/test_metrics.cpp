// Known-answer tests of the metrics stage (definitions: docs/metrics.md).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "polypipe/surface.h"

namespace polypipe {
namespace {


// ------------------------------------------------------------- fixtures --

// Flat nx by ny grid of dx by dy rectangles in the z = 0 plane, CCW from +z.
QuadMesh grid(int nx, int ny, double dx, double dy) {
  QuadMesh m;
  m.V.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.V.row(j * (nx + 1) + i) << i * dx, j * dy, 0;
  m.Q.resize(nx * ny, 4);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int v = j * (nx + 1) + i;
      m.Q.row(j * nx + i) << v, v + 1, v + nx + 2, v + nx + 1;
    }
  return m;
}

// Each quad split (0,1,2)+(0,2,3).
RowMatrix3i split(const RowMatrix4i& Q) {
  RowMatrix3i F(2 * Q.rows(), 3);
  for (Eigen::Index q = 0; q < Q.rows(); ++q) {
    F.row(2 * q) << Q(q, 0), Q(q, 1), Q(q, 2);
    F.row(2 * q + 1) << Q(q, 0), Q(q, 2), Q(q, 3);
  }
  return F;
}

// Unit cube, vertex index = x + 2y + 4z, quads CCW seen from outside.
QuadMesh cube() {
  QuadMesh m;
  m.V.resize(8, 3);
  for (int v = 0; v < 8; ++v) m.V.row(v) << (v & 1), (v >> 1) & 1, (v >> 2) & 1;
  m.Q.resize(6, 4);
  m.Q << 0, 2, 3, 1,  //
      4, 5, 7, 6,     //
      0, 1, 5, 4,     //
      2, 6, 7, 3,     //
      0, 4, 6, 2,     //
      1, 3, 7, 5;
  return m;
}

// Torus of radii R > r as an n by m quad grid, CCW seen from outside.
QuadMesh torus(int n, int m, double R, double r) {
  QuadMesh t;
  t.V.resize(n * m, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * EIGEN_PI * i / n, v = 2 * EIGEN_PI * j / m;
      t.V.row(i * m + j) << (R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
          r * std::sin(v);
    }
  t.Q.resize(n * m, 4);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int i1 = (i + 1) % n, j1 = (j + 1) % m;
      t.Q.row(i * m + j) << i * m + j, i1 * m + j, i1 * m + j1, i * m + j1;
    }
  return t;
}

// Latitude-longitude sphere: `rings` bands of `segments` quads, poles fanned.
TriMesh sphere(double radius, int rings = 96, int segments = 192) {
  TriMesh s;
  const int nv = 2 + (rings - 1) * segments;
  s.V.resize(nv, 3);
  s.V.row(0) << 0, 0, radius;
  s.V.row(nv - 1) << 0, 0, -radius;
  for (int k = 1; k < rings; ++k)
    for (int j = 0; j < segments; ++j) {
      const double th = EIGEN_PI * k / rings, ph = 2 * EIGEN_PI * j / segments;
      s.V.row(1 + (k - 1) * segments + j) << radius * std::sin(th) * std::cos(ph),
          radius * std::sin(th) * std::sin(ph), radius * std::cos(th);
    }
  const auto ring = [&](int k, int j) { return 1 + (k - 1) * segments + (j % segments); };
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < segments; ++j) {
    f.emplace_back(0, ring(1, j), ring(1, j + 1));
    f.emplace_back(nv - 1, ring(rings - 1, j + 1), ring(rings - 1, j));
    for (int k = 1; k + 1 < rings; ++k) {
      f.emplace_back(ring(k, j), ring(k + 1, j), ring(k + 1, j + 1));
      f.emplace_back(ring(k, j), ring(k + 1, j + 1), ring(k, j + 1));
    }
  }
  s.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) s.F.row(static_cast<Eigen::Index>(i)) = f[i];
  return s;
}

// Positions of a flat mesh and its xy coordinates as UVs.
RowMatrix2d xy(const RowMatrix3d& V) { return V.leftCols<2>(); }

RowMatrix3d rigid(const RowMatrix3d& V, double scale) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  RowMatrix3d out = (scale * V * R.transpose()).rowwise() + Eigen::RowVector3d(0.3, -1, 2);
  return out;
}

// ---------------------------------------------------- parameterization --

TEST(ParameterizationStretch, IsometryIsOne) {
  const QuadMesh g = grid(5, 4, 0.3, 0.2);
  const StretchResult r = parameterization_stretch(rigid(g.V, 1.0), xy(g.V), split(g.Q));
  EXPECT_NEAR(r.l2, 1.0, 1e-12);
  EXPECT_NEAR(r.l2_normalized, 1.0, 1e-12);
  EXPECT_NEAR(r.linf, 1.0, 1e-12);
  EXPECT_EQ(r.flipped, 0);
  EXPECT_EQ(r.degenerate, 0);
  EXPECT_TRUE(r.locally_injective());
  EXPECT_NEAR(r.area_3d, 1.5 * 0.8, 1e-12);
  EXPECT_NEAR(r.area_2d, 1.5 * 0.8, 1e-12);
  ASSERT_EQ(r.per_face.size(), 40u);
  for (double s : r.per_face) EXPECT_NEAR(s, 1.0, 1e-12);
}

TEST(ParameterizationStretch, UniformScaleIsOneOnlyWhenNormalized) {
  const QuadMesh g = grid(5, 4, 0.3, 0.2);
  const StretchResult r = parameterization_stretch(rigid(g.V, 3.0), xy(g.V), split(g.Q));
  EXPECT_NEAR(r.l2, 3.0, 1e-12);  // singular values (3, 3)
  EXPECT_NEAR(r.l2_normalized, 1.0, 1e-12);
  EXPECT_NEAR(r.linf_normalized, 1.0, 1e-12);
}

// Singular values (2, 0.5): L2 = sqrt((4 + 0.25) / 2). The map keeps area
// (G g = 1), so A2 = A3 and L2n = L2 too.
TEST(ParameterizationStretch, SingularValuesTwoAndHalf) {
  RowMatrix2d UV(3, 2);
  UV << 0.1, 0.2, 1.3, 0.5, 0.4, 1.1;
  RowMatrix3d V(3, 3);
  for (int i = 0; i < 3; ++i) V.row(i) << 2 * UV(i, 0), 0.5 * UV(i, 1), 0;
  RowMatrix3i F(1, 3);
  F << 0, 1, 2;
  const StretchResult r = parameterization_stretch(rigid(V, 1.0), UV, F);
  EXPECT_NEAR(r.l2, std::sqrt(2.125), 1e-12);
  EXPECT_NEAR(r.l2, 1.4577, 1e-4);
  EXPECT_NEAR(r.l2_normalized, std::sqrt(2.125), 1e-12);
  EXPECT_NEAR(r.linf, 2.0, 1e-12);
  EXPECT_NEAR(r.area_3d, r.area_2d, 1e-12);
}

// A mirrored domain triangle is still an isometry: it is counted as flipped
// but enters the sums with |A2|.
TEST(ParameterizationStretch, FlippedTriangleIsCounted) {
  const QuadMesh g = grid(1, 1, 1.0, 1.0);
  RowMatrix3i F = split(g.Q);
  RowMatrix2d UV = xy(g.V);
  // Separate the second triangle's UVs and mirror them in x.
  RowMatrix2d soup(6, 2);
  RowMatrix3d V3(6, 3);
  for (int t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      soup.row(3 * t + k) = UV.row(F(t, k));
      V3.row(3 * t + k) = g.V.row(F(t, k));
      F(t, k) = 3 * t + k;
    }
  soup.bottomRows<3>().col(0) *= -1;
  const StretchResult r = parameterization_stretch(V3, soup, F);
  EXPECT_EQ(r.flipped, 1);
  EXPECT_FALSE(r.locally_injective());
  EXPECT_NEAR(r.l2_normalized, 1.0, 1e-12);
  EXPECT_NEAR(r.area_2d, 1.0, 1e-12);
}

TEST(ParameterizationStretch, DegenerateTriangleIsCountedAndLeftOut) {
  const QuadMesh g = grid(2, 1, 1.0, 1.0);
  RowMatrix2d UV = xy(g.V);
  UV.row(4) = UV.row(1);  // collapses triangles (0,1,4) and (1,5,4) in the domain
  const RowMatrix3i F = split(g.Q);
  const StretchResult r = parameterization_stretch(g.V, UV, F);
  EXPECT_EQ(r.degenerate, 2);
  int infinite = 0;
  for (double s : r.per_face) infinite += std::isinf(s);
  EXPECT_EQ(infinite, r.degenerate);
  EXPECT_TRUE(std::isfinite(r.l2_normalized));
}

// Cauchy-Schwarz: L2n >= 1 for any map.
TEST(ParameterizationStretch, NormalizedIsAtLeastOne) {
  const QuadMesh g = grid(6, 6, 1.0, 1.0);
  RowMatrix3d V = g.V;
  for (Eigen::Index v = 0; v < V.rows(); ++v) V(v, 2) = 0.3 * std::sin(V(v, 0)) * std::cos(V(v, 1));
  const StretchResult r = parameterization_stretch(V, xy(g.V), split(g.Q));
  EXPECT_GT(r.l2_normalized, 1.0);
  EXPECT_EQ(r.flipped, 0);
}

// Two unit-square patches mapped isometrically up to their own scales 1 and
// 2 (3D areas 1 and 4): each patch alone is perfect, so within_patches = 1
// and all of L2n comes from the areas, sqrt(E[A^2] / E[A]^2) =
// sqrt(8.5 / 6.25).
TEST(ParameterizationStretch, SplitsPatchAreasFromWithinPatches) {
  const QuadMesh g = grid(2, 2, 0.5, 0.5);
  const RowMatrix3i one = split(g.Q);
  RowMatrix3i F(2 * one.rows(), 3);
  F << one, (one.array() + static_cast<int>(g.V.rows())).matrix();
  RowMatrix2d UV(2 * g.V.rows(), 2);
  UV << xy(g.V), xy(g.V);
  RowMatrix3d V3(2 * g.V.rows(), 3);
  V3 << rigid(g.V, 1.0), rigid(g.V, 2.0);
  Eigen::VectorXi patch(F.rows());
  patch << Eigen::VectorXi::Zero(one.rows()), Eigen::VectorXi::Ones(one.rows());
  const StretchResult r = parameterization_stretch(V3, UV, F, patch);
  EXPECT_NEAR(r.within_patches, 1.0, 1e-12);
  EXPECT_NEAR(r.patch_areas, std::sqrt(8.5 / 6.25), 1e-12);
  EXPECT_NEAR(r.l2_normalized, r.within_patches * r.patch_areas, 1e-12);
  EXPECT_EQ(parameterization_stretch(V3, UV, F).within_patches, 0.0);  // no patch ids
}

// One patch of singular values (2, 0.5) everywhere: no area spread, and
// within_patches is the patch's own L2n.
TEST(ParameterizationStretch, SplitOfOnePatchIsItsOwnStretch) {
  const QuadMesh g = grid(3, 3, 1.0 / 3, 1.0 / 3);
  RowMatrix3d V = g.V;
  V.col(0) *= 2;
  V.col(1) *= 0.5;
  const StretchResult r =
      parameterization_stretch(rigid(V, 1.0), xy(g.V), split(g.Q), Eigen::VectorXi::Zero(18));
  EXPECT_NEAR(r.patch_areas, 1.0, 1e-12);
  EXPECT_NEAR(r.within_patches, std::sqrt(2.125), 1e-12);
  EXPECT_THROW(parameterization_stretch(rigid(V, 1.0), xy(g.V), split(g.Q), Eigen::VectorXi::Zero(3)),
               MeshError);
}

TEST(ParameterizationStretch, RejectsMismatchedInput) {
  const QuadMesh g = grid(1, 1, 1.0, 1.0);
  EXPECT_THROW(parameterization_stretch(g.V, RowMatrix2d(2, 2), split(g.Q)), MeshError);
  RowMatrix3i F(1, 3);
  F << 0, 1, 9;
  EXPECT_THROW(parameterization_stretch(g.V, xy(g.V), F), MeshError);
}

// ------------------------------------------------------------ quad stretch --

TEST(QuadMeshStretch, SquaresAreOne) {
  const StretchResult r = quad_mesh_stretch(grid(4, 3, 0.25, 0.25));
  EXPECT_NEAR(r.l2, 0.25, 1e-12);  // each unit square shrinks to side 0.25
  EXPECT_NEAR(r.l2_normalized, 1.0, 1e-12);
  EXPECT_EQ(r.per_face.size(), 12u);
  EXPECT_NEAR(r.area_2d, 12.0, 1e-12);  // one unit square per quad
}

// Unit square -> w x h rectangle is affine with singular values (w, h):
// L2 = sqrt((w^2 + h^2) / 2), A3/A2 = w h, so L2n = sqrt((r^2 + 1) / (2 r)),
// r = w / h; for 2:1, sqrt(5/4) = 1.1180.
TEST(QuadMeshStretch, TwoToOneRectangles) {
  const StretchResult r = quad_mesh_stretch(grid(3, 5, 2.0, 1.0));
  EXPECT_NEAR(r.l2, std::sqrt(2.5), 1e-12);
  EXPECT_NEAR(r.l2_normalized, std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(r.linf, 2.0, 1e-12);
  // Equal quads: all of it is their shape, none their sizes.
  EXPECT_NEAR(r.within_patches, std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(r.patch_areas, 1.0, 1e-12);
}

// Squares of sides 1 and 2 side by side: shape perfect, sizes not.
TEST(QuadMeshStretch, SquaresOfTwoSizesSplitIntoPatchAreas) {
  QuadMesh q;
  q.V.resize(8, 3);
  q.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 3, 0, 0, 5, 0, 0, 5, 2, 0, 3, 2, 0;
  q.Q.resize(2, 4);
  q.Q << 0, 1, 2, 3, 4, 5, 6, 7;
  const StretchResult r = quad_mesh_stretch(q);
  EXPECT_NEAR(r.within_patches, 1.0, 1e-12);
  EXPECT_NEAR(r.patch_areas, std::sqrt(8.5 / 6.25), 1e-12);
  EXPECT_NEAR(r.l2_normalized, std::sqrt(8.5 / 6.25), 1e-12);
}

// Averaging both splits makes the value independent of which corner comes
// first: rotating the unit square maps the pair of splits onto itself.
TEST(QuadMeshStretch, BothSplitsMakeItIndependentOfTheFirstCorner) {
  QuadMesh q;
  q.V.resize(4, 3);
  q.V << 0, 0, 0, 1.3, 0.1, 0.2, 1.0, 0.9, -0.3, -0.2, 1.1, 0.1;
  q.Q.resize(1, 4);
  q.Q << 0, 1, 2, 3;
  const double first = quad_mesh_stretch(q).l2_normalized;
  q.Q << 1, 2, 3, 0;
  EXPECT_NEAR(quad_mesh_stretch(q).l2_normalized, first, 1e-12);
  EXPECT_GT(first, 1.0);
}

// -------------------------------------------------------- surface distance --

TEST(SurfaceDistance, SphereToItselfIsZero) {
  const TriMesh s = sphere(1.0);
  const SurfaceDistanceResult r = surface_distance(s, s);  // default, dense
  EXPECT_LT(r.hausdorff, 1e-9);
  EXPECT_LT(r.rms, 1e-9);
  EXPECT_EQ(r.samples_a, 200000 + static_cast<int>(s.V.rows()));
  EXPECT_EQ(r.samples_b, r.samples_a);
}

// Radii 1 and 1.1: every point is 0.1 from the other sphere, up to the
// polygonal sagitta (~1e-4 here) and sampling.
TEST(SurfaceDistance, ConcentricSpheres) {
  const TriMesh inner = sphere(1.0), outer = sphere(1.1);
  SurfaceDistanceOptions o;
  o.samples = 50000;  // the default is denser; this keeps the suite quick
  const SurfaceDistanceResult r = surface_distance(inner, outer, o);
  EXPECT_NEAR(r.hausdorff, 0.1, 1e-3);
  EXPECT_NEAR(r.hausdorff_a_to_b, 0.1, 1e-3);
  EXPECT_NEAR(r.hausdorff_b_to_a, 0.1, 1e-3);
  EXPECT_NEAR(r.rms, 0.1, 1e-3);
  EXPECT_NEAR(r.diagonal, bounding_box_diagonal(inner.V), 1e-12);
  EXPECT_NEAR(r.hausdorff_relative, r.hausdorff / r.diagonal, 1e-15);
  EXPECT_NEAR(r.rms_relative, r.rms / r.diagonal, 1e-15);
}

TEST(SurfaceDistance, IsReproducibleAndDensityControlsCount) {
  const TriMesh inner = sphere(1.0, 24, 48), outer = sphere(1.1, 24, 48);
  SurfaceDistanceOptions o;
  o.samples = 5000;
  o.seed = 7;
  const SurfaceDistanceResult r1 = surface_distance(inner, outer, o);
  const SurfaceDistanceResult r2 = surface_distance(inner, outer, o);
  EXPECT_EQ(r1.hausdorff, r2.hausdorff);
  EXPECT_EQ(r1.rms, r2.rms);
  o.samples_per_unit_area = 100;
  const SurfaceDistanceResult r3 = surface_distance(inner, outer, o);
  const double area = 4 * EIGEN_PI;  // within 1% for this tessellation
  EXPECT_NEAR(r3.samples_a - inner.V.rows(), 100 * area, 0.01 * 100 * area);
  EXPECT_GT(r3.samples_b, r3.samples_a);  // the outer sphere has more area
}

TEST(SurfaceDistance, QuadMeshAgainstItsTriangulation) {
  const QuadMesh t = torus(24, 12, 2.0, 0.5);
  TriMesh tri{t.V, split(t.Q)};
  SurfaceDistanceOptions o;
  o.samples = 20000;
  // Torus quads are planar (isosceles trapezoids), so any split is the same surface.
  EXPECT_LT(surface_distance(tri, t, o).hausdorff, 1e-9);
  EXPECT_THROW(surface_distance(TriMesh{}, t, o), MeshError);
}

// An index of `a` built earlier (the pipeline's) gives the very same figures.
TEST(SurfaceDistance, PrebuiltIndexGivesTheSameResult) {
  const QuadMesh reference = torus(24, 12, 2.0, 0.5);
  const TriMesh a{reference.V, split(reference.Q)};
  const QuadMesh b = torus(20, 10, 2.0, 0.55);
  SurfaceDistanceOptions o;
  o.samples = 20000;
  const SurfaceDistanceResult fresh = surface_distance(a, b, o);
  const SurfaceDistanceResult shared = surface_distance(a, SurfaceQuery(a), b, o);
  EXPECT_GT(fresh.hausdorff, 0.04);
  EXPECT_EQ(shared.hausdorff, fresh.hausdorff);
  EXPECT_EQ(shared.rms, fresh.rms);
  EXPECT_EQ(shared.samples_a, fresh.samples_a);
  EXPECT_EQ(shared.samples_b, fresh.samples_b);
}

// A third-party scan: offset by d along area-weighted vertex normals. Each
// point moves at most d, so both one-sided distances are <= d, and nearly d
// where the surface is smooth.
TEST(SurfaceDistance, RealMeshOffsetAlongNormals) {
  const char* env = std::getenv("POLYPIPE_DATA_DIR");
  const std::string dir = env ? env : POLYPIPE_DATA_DIR;
  std::string path;
  for (const char* name : {"camel.off", "bunny00.off", "elephant.off"}) {
    const std::string p = dir + "/meshes/" + name;
    if (std::ifstream(p)) {
      path = p;
      break;
    }
  }
  if (path.empty()) GTEST_SKIP() << "no test mesh in " << dir << "/meshes";
  const TriMesh mesh = read_mesh(path);
  RowMatrix3d N = RowMatrix3d::Zero(mesh.V.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::RowVector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                             c = mesh.V.row(mesh.F(f, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) N.row(mesh.F(f, k)) += n;
  }
  N.rowwise().normalize();
  const double d = 1e-3 * bounding_box_diagonal(mesh.V);
  const TriMesh moved{mesh.V + d * N, mesh.F};

  const SurfaceDistanceResult self = surface_distance(mesh, mesh);
  EXPECT_LT(self.hausdorff_relative, 1e-9) << path;
  const SurfaceDistanceResult r = surface_distance(mesh, moved);
  EXPECT_LE(r.hausdorff, d * (1 + 1e-6)) << path;
  EXPECT_GT(r.hausdorff, 0.95 * d) << path;
  EXPECT_GT(r.rms, 0.8 * d) << path;
  EXPECT_LE(r.rms, d * (1 + 1e-6)) << path;
  EXPECT_NEAR(r.hausdorff_relative, 1e-3, 1e-4) << path;
}

// ------------------------------------------------------------ quad quality --

TEST(QuadQuality, Cube) {
  const QuadQualityResult r = quad_quality(cube());
  EXPECT_NEAR(r.mean_angle_deviation, 0.0, 1e-12);
  EXPECT_NEAR(r.min_angle, 90.0, 1e-12);
  EXPECT_NEAR(r.max_angle, 90.0, 1e-12);
  EXPECT_NEAR(r.min_scaled_jacobian, 1.0, 1e-12);
  EXPECT_EQ(r.inverted_quads, 0);
  EXPECT_EQ(r.degenerate_quads, 0);
  EXPECT_EQ(r.irregular_vertices, 8);
  EXPECT_EQ(r.boundary_vertices, 0);
  ASSERT_EQ(r.valence_histogram.size(), 4u);
  EXPECT_EQ(r.valence_histogram[3], 8);
}

TEST(QuadQuality, ReflexCornerIsInverted) {
  QuadMesh q;
  q.V.resize(4, 3);
  q.V << 0, 0, 0, 1, 0, 0, 0.3, 0.3, 0, 0, 1, 0;  // arrowhead, reflex at corner 2
  q.Q.resize(1, 4);
  q.Q << 0, 1, 2, 3;
  const QuadQualityResult r = quad_quality(q);
  EXPECT_EQ(r.inverted_quads, 1);
  // e1 = (-0.3, 0.7), e2 = (0.7, -0.3): (0.09 - 0.49) / 0.58.
  EXPECT_NEAR(r.min_scaled_jacobian, -0.4 / 0.58, 1e-12);
  // The reflex corner reports its interior angle, beyond 180.
  EXPECT_NEAR(r.max_angle, 360.0 - std::atan2(0.4, -0.42) * 180 / EIGEN_PI, 1e-9);
  EXPECT_GT(r.max_angle, 180.0);
}

// Pulling the centre of a 2 x 2 grid to (1.9, 1.9) makes the top-right quad
// non-convex and leaves the other three convex.
TEST(QuadQuality, OneInvertedQuadInAGrid) {
  QuadMesh g = grid(2, 2, 1.0, 1.0);
  g.V.row(4) << 1.9, 1.9, 0;
  const QuadQualityResult r = quad_quality(g);
  EXPECT_EQ(r.inverted_quads, 1);
  EXPECT_LT(r.per_quad_scaled_jacobian[3], 0.0);
  for (int q = 0; q < 3; ++q) EXPECT_GT(r.per_quad_scaled_jacobian[q], 0.0);
  EXPECT_EQ(r.boundary_vertices, 8);
  EXPECT_EQ(r.irregular_vertices, 0);  // the one interior vertex has valence 4
  EXPECT_FALSE(validity(g, 0).valid());
}

TEST(QuadQuality, DegenerateQuadIsCountedNotInverted) {
  QuadMesh q;
  q.V.resize(4, 3);
  q.V << 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0;  // zero-length edge 1-2
  q.Q.resize(1, 4);
  q.Q << 0, 1, 2, 3;
  const QuadQualityResult r = quad_quality(q);
  EXPECT_EQ(r.degenerate_quads, 1);
  EXPECT_EQ(r.inverted_quads, 0);
  EXPECT_EQ(r.min_scaled_jacobian, 0.0);
}

TEST(QuadQuality, TorusIsRegular) {
  const QuadQualityResult r = quad_quality(torus(32, 16, 2.0, 0.5));
  EXPECT_EQ(r.irregular_vertices, 0);
  EXPECT_EQ(r.inverted_quads, 0);
  EXPECT_EQ(r.valence_histogram[4], 32 * 16);
  EXPECT_GT(r.min_scaled_jacobian, 0.9);  // near-rectangular trapezoids
}

// ---------------------------------------------------------- surface facing --

// A strip of three unit-high quads on the plane z = 0 whose middle column of
// vertices is swapped (x = 0, 2, 1, 3): the middle quad lies on the plane
// turned over, a perfect rectangle about its own normal, so quad_quality
// sees nothing; against the plane's normal it faces down.
TEST(SurfaceFacing, FoldedStripShowsItsBack) {
  QuadMesh strip = grid(3, 1, 1.0, 1.0);
  for (int j = 0; j < 2; ++j) {
    strip.V(j * 4 + 1, 0) = 2;
    strip.V(j * 4 + 2, 0) = 1;
  }
  TriMesh plane;
  plane.V.resize(4, 3);
  plane.V << -1, -1, 0, 4, -1, 0, 4, 2, 0, -1, 2, 0;
  plane.F.resize(2, 3);
  plane.F << 0, 1, 2, 0, 2, 3;
  const SurfaceFacingResult r = surface_facing(SurfaceQuery(plane), strip);
  EXPECT_EQ(r.turned_over_quads, 1);
  ASSERT_EQ(r.per_quad_cosine.size(), 3u);
  EXPECT_NEAR(r.per_quad_cosine[0], 1.0, 1e-12);
  EXPECT_NEAR(r.per_quad_cosine[1], -1.0, 1e-12);
  EXPECT_NEAR(r.per_quad_cosine[2], 1.0, 1e-12);
  EXPECT_EQ(quad_quality(strip).inverted_quads, 0);
}

// A torus against its own triangulation faces out everywhere; the same
// quads in reverse order face in everywhere.
TEST(SurfaceFacing, TorusAgainstItsTriangulation) {
  QuadMesh t = torus(32, 16, 2.0, 0.5);
  const SurfaceQuery surface(TriMesh{t.V, split(t.Q)});
  const SurfaceFacingResult out = surface_facing(surface, t);
  EXPECT_EQ(out.turned_over_quads, 0);
  EXPECT_GT(*std::min_element(out.per_quad_cosine.begin(), out.per_quad_cosine.end()), 0.95);
  t.Q = t.Q.rowwise().reverse().eval();
  EXPECT_EQ(surface_facing(surface, t).turned_over_quads, 32 * 16);
}

// -------------------------------------------------------------- validity --

TEST(Validity, CubeIsClosedGenusZero) {
  const ValidityReport v = validity(cube(), 0);
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_TRUE(v.oriented);
  EXPECT_EQ(v.components, 1);
  EXPECT_EQ(v.genus, 0);
  EXPECT_EQ(v.inverted_quads, 0);
  EXPECT_TRUE(v.valid());
  EXPECT_FALSE(validity(cube(), 1).valid());  // wrong genus
}

TEST(Validity, TorusIsGenusOne) {
  const ValidityReport v = validity(torus(16, 8, 2.0, 0.5), 1);
  EXPECT_EQ(v.genus, 1);
  EXPECT_TRUE(v.valid());
}

TEST(Validity, OpenGridIsNotValid) {
  const ValidityReport v = validity(grid(3, 3, 1.0, 1.0), 0);
  EXPECT_FALSE(v.closed);
  EXPECT_EQ(v.genus, -1);
  EXPECT_FALSE(v.valid());
}

}  // namespace
}  // namespace polypipe
