#include <random>

#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/hinge.h"
#include "polypipe/polypipe.h"
#include "polypipe/topology.h"
#include "test_data.h"

namespace polypipe {
namespace {

using V3 = Eigen::Vector3d;

// A star of bones from the origin, each of length 0.5 (inside CGAL's
// larger_sphere, radius 1).
std::vector<Bone> star(const std::vector<V3>& directions) {
  std::vector<Bone> bones;
  for (size_t i = 0; i < directions.size(); ++i)
    bones.push_back(testing::bone("arm" + std::to_string(10 + i), V3::Zero(),
                                  0.5 * directions[i].normalized()));
  return bones;
}

// Random unit directions at least `min_angle` apart, from a fixed seed.
std::vector<V3> random_directions(int count, unsigned seed, double min_angle) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<V3> dirs;
  while (static_cast<int>(dirs.size()) < count) {
    const V3 d = V3(g(rng), g(rng), g(rng)).normalized();
    bool ok = true;
    for (const V3& e : dirs) ok = ok && std::acos(std::clamp(d.dot(e), -1.0, 1.0)) > min_angle;
    if (ok) dirs.push_back(d);
  }
  return dirs;
}

int centre_node(const Skeleton& s) {
  for (int v = 0; v < static_cast<int>(s.nodes.size()); ++v)
    if (s.nodes[v].valence() >= 3) return v;
  return -1;
}

void expect_valid_hinge(const std::vector<V3>& directions) {
  const Skeleton s = build_skeleton(star(directions));
  const int node = centre_node(s);
  ASSERT_GE(node, 0);
  const HingeOptions options;
  const HingeLayout h = build_hinge_layout(s, node, principal_hinge_frame(s, node), options);
  // Every arc meets exactly one face, and every face at most one arc.
  std::vector<int> faces_of_slot(directions.size(), 0);
  for (int slot : h.face_slot)
    if (slot >= 0) ++faces_of_slot[slot];
  for (size_t slot = 0; slot < directions.size(); ++slot) {
    EXPECT_EQ(faces_of_slot[slot], 1) << "slot " << slot;
    EXPECT_EQ(h.face_slot[h.slot_face[slot]], static_cast<int>(slot));
  }
  std::vector<std::vector<int>> faces;
  for (const auto& q : h.faces) faces.emplace_back(q.begin(), q.end());
  const TopologyReport t = analyze_topology(faces, static_cast<int>(h.vertices.size()));
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.manifold());
  EXPECT_TRUE(t.oriented());
  EXPECT_EQ(t.genus(), 0);
  EXPECT_EQ(static_cast<int>(h.faces.size()), 6 + 4 * h.subdivisions);
}

TEST(Hinge, RandomStarsOfManyValences) {
  for (int valence : {3, 4, 5, 6, 8, 12})
    for (unsigned seed = 1; seed <= 5; ++seed) {
      SCOPED_TRACE("valence " + std::to_string(valence) + " seed " + std::to_string(seed));
      expect_valid_hinge(random_directions(valence, seed, 0.2));
    }
}

TEST(Hinge, AwkwardDirections) {
  // Fingers: five arcs within a narrow cone on one side.
  std::vector<V3> fingers = {V3(-1, 0, 0), V3(1, 0, 0)};
  for (int k = 0; k < 5; ++k) fingers.emplace_back(0.3 * (k - 2), 1.0, 0.05 * k);
  expect_valid_hinge(fingers);
  // Arcs through box edges and corners, and one close to the axis.
  expect_valid_hinge({V3(0, 0, 1), V3(0, 0, -1), V3(1, 1, 0), V3(-1, -1, 0.0), V3(1, 1, 1),
                      V3(0.1, 0.05, 0.99)});
  // Two arcs 3 degrees apart.
  expect_valid_hinge({V3(1, 0, 0), V3(-1, 0, 0), V3(0, 1, 0), V3(std::sin(0.05), std::cos(0.05), 0)});
  // Valence 12: the icosahedron's vertex directions.
  const double g = (1 + std::sqrt(5.0)) / 2;
  std::vector<V3> ico;
  for (double a : {-1.0, 1.0})
    for (double b : {-g, g}) {
      ico.emplace_back(0, a, b);
      ico.emplace_back(a, b, 0);
      ico.emplace_back(b, 0, a);
    }
  expect_valid_hinge(ico);
}

TEST(Hinge, SameDirectionIsAClearError) {
  const std::vector<Bone> bones = star({V3(1, 0, 0), V3(-1, 0, 0), V3(0, 1, 0), V3(0, 1, 1e-13)});
  // The last two bones end at the same point: merged joints make a ring, so
  // give them different lengths along the same direction instead.
  std::vector<Bone> b = bones;
  b[3].tail = 0.3 * V3(0, 1, 0);
  const Skeleton s = build_skeleton(b);
  const int node = centre_node(s);
  try {
    build_hinge_layout(s, node, principal_hinge_frame(s, node), HingeOptions());
    FAIL() << "expected an error";
  } catch (const SkeletonError& e) {
    EXPECT_NE(std::string(e.what()).find("same direction"), std::string::npos) << e.what();
  }
}

TEST(Hinge, PrincipalFrameAlignsSideFaceWithArms) {
  // Axis along z; two arms along +-x rotated by 30 degrees about z.
  const double a = M_PI / 6;
  const std::vector<Bone> bones = star(
      {V3(0, 0, 1), V3(0, 0, -1), V3(std::cos(a), std::sin(a), 0), V3(-std::cos(a), -std::sin(a), 0)});
  const Skeleton s = build_skeleton(bones);
  const int node = centre_node(s);
  const HingeFrame f = principal_hinge_frame(s, node);
  EXPECT_NEAR(std::abs(f.x.dot(V3(std::cos(a), std::sin(a), 0))), 1.0, 1e-9);
  const HingeLayout h = build_hinge_layout(s, node, f, HingeOptions());
  EXPECT_EQ(h.subdivisions, 0);  // each arm meets the centre of its own side face
}

// Two arms leaving 30 degrees below their side faces' centres (the camel's
// legs leave 33 degrees below them). With corner_turn_share 1 every box
// corner bisects the directions its two side faces are met from: the arm's
// where one meets the face, else the face's normal. At 0 the corners stay at
// 45 degrees, 15 and 45 degrees from those directions.
TEST(Hinge, CornersTurnedToBisectTheirFacesArms) {
  const double a = M_PI / 6;
  const std::vector<V3> arms = {V3(std::cos(a), -std::sin(a), 0), V3(-std::cos(a), -std::sin(a), 0)};
  const Skeleton s = build_skeleton(star({V3(0, 0, 1), V3(0, 0, -1), arms[0], arms[1]}));
  const int node = centre_node(s);
  const HingeFrame f = principal_hinge_frame(s, node);
  // Where side face `normal` is met from.
  const auto met_from = [&](const V3& normal) -> V3 {
    for (const V3& arm : arms)
      if (arm.dot(normal) > std::cos(M_PI / 4)) return arm;
    return normal;
  };
  for (const double share : {0.0, 1.0}) {
    HingeOptions o;
    o.corner_turn_share = share;
    const HingeLayout h = build_hinge_layout(s, node, f, o);
    const std::vector<ProjectionRay> rays = hinge_projection_rays(s, node, f, h, o);
    int corners = 0;
    for (size_t k = 0; k < h.vertices.size(); ++k) {
      const int c = h.vertices[k].corner;
      if (c < 0) continue;
      ++corners;
      const V3 d = rays[k].direction;
      const double to_x = std::acos(d.dot(met_from(c & 1 ? f.x : V3(-f.x))));
      const double to_y = std::acos(d.dot(met_from(c & 2 ? f.y : V3(-f.y))));
      if (share == 1.0)
        EXPECT_NEAR(to_x, to_y, 1e-9) << "corner " << c;
      else
        EXPECT_GT(std::abs(to_x - to_y), 0.5) << "corner " << c;  // 15 against 45 degrees
    }
    EXPECT_EQ(corners, 8);
  }
}

TEST(Hinge, StarOnSphereGivesClosedPolyPipe) {
  for (int valence : {3, 5, 8}) {
    ModelInput m;
    m.name = "larger_sphere";
    m.mesh = testing::cgal_mesh("larger_sphere");
    m.bones = star(random_directions(valence, 7, 0.3));
    const PolyPipeResult r = build_polypipe(m);
    const TopologyReport t = analyze_topology(r.polypipe.Q, static_cast<int>(r.polypipe.V.rows()));
    EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
    EXPECT_EQ(t.genus(), 0);
    for (Eigen::Index v = 0; v < r.polypipe.V.rows(); ++v)
      EXPECT_NEAR(r.polypipe.V.row(v).norm(), 1.0, 0.01);  // on the sphere
  }
}

}  // namespace
}  // namespace polypipe
