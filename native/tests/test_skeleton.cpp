#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/skeleton.h"
#include "polypipe/skeleton_json.h"
#include "test_data.h"

namespace polypipe {
namespace {

using testing::bone;
using V3 = Eigen::Vector3d;

// A "T": spine up, two arms; the arms are the most collinear pair.
std::vector<Bone> t_shape() {
  return {bone("spine", V3(0, -1, 0), V3(0, 0, 0)), bone("arm.L", V3(0, 0, 0), V3(1, 0.1, 0)),
          bone("arm.R", V3(0, 0, 0), V3(-1, 0.1, 0))};
}

TEST(Skeleton, MergesCoincidentJointsIntoNodes) {
  const Skeleton s = build_skeleton(t_shape());
  // 4 joints: centre + 3 tips; no split (no arc between two hinges).
  EXPECT_EQ(s.nodes.size(), 4u);
  EXPECT_EQ(s.arcs.size(), 3u);
  EXPECT_EQ(s.rings, 0);
}

TEST(Skeleton, JointsWithinToleranceMergeOthersDoNot) {
  std::vector<Bone> bones = t_shape();
  bones[1].head = V3(0.0004, 0, 0);
  SkeletonOptions o;
  o.merge_distance = 1e-3;
  EXPECT_EQ(build_skeleton(bones, o).nodes.size(), 4u);
  bones[1].head = V3(0.01, 0, 0);
  EXPECT_THROW(build_skeleton(bones, o), SkeletonError);  // arm.L is now disconnected
}

TEST(Skeleton, DefaultAxisIsMostCollinearPair) {
  const Skeleton s = build_skeleton(t_shape());
  const SkeletonNode& centre = s.nodes[s.arcs[0].nodes[0]];  // arm.L's head
  ASSERT_EQ(centre.valence(), 3);
  std::set<std::string> axis = {s.bones[s.arcs[centre.axis[0]].bone].name,
                                s.bones[s.arcs[centre.axis[1]].bone].name};
  EXPECT_EQ(axis, (std::set<std::string>{"arm.L", "arm.R"}));
  EXPECT_FALSE(centre.axis_from_artist);
}

TEST(Skeleton, ArtistAxisWins) {
  std::vector<Bone> bones = t_shape();
  bones[0].axis_tail = true;  // spine's tail is the centre
  bones[1].axis_head = true;
  const Skeleton s = build_skeleton(bones);
  const SkeletonNode& centre = s.nodes[s.arcs[0].nodes[0]];  // arm.L's head
  ASSERT_EQ(centre.valence(), 3);
  EXPECT_TRUE(centre.axis_from_artist);
  std::set<std::string> axis = {s.bones[s.arcs[centre.axis[0]].bone].name,
                                s.bones[s.arcs[centre.axis[1]].bone].name};
  EXPECT_EQ(axis, (std::set<std::string>{"arm.L", "spine"}));
}

TEST(Skeleton, OneOrThreeAxisMarksAreAnError) {
  std::vector<Bone> bones = t_shape();
  bones[1].axis_head = true;
  try {
    build_skeleton(bones);
    FAIL();
  } catch (const SkeletonError& e) {
    EXPECT_NE(std::string(e.what()).find("marked as axis"), std::string::npos);
  }
  bones[0].axis_tail = bones[2].axis_head = true;
  EXPECT_THROW(build_skeleton(bones), SkeletonError);
}

TEST(Skeleton, ZeroLengthBoneIsNamed) {
  std::vector<Bone> bones = t_shape();
  bones.push_back(bone("stub", V3(1, 0.1, 0), V3(1, 0.1, 0)));
  try {
    build_skeleton(bones);
    FAIL();
  } catch (const SkeletonError& e) {
    EXPECT_EQ(e.bone(), "stub");
    EXPECT_NE(std::string(e.what()).find("'stub'"), std::string::npos);
  }
}

TEST(Skeleton, DisconnectedArmatureIsNamed) {
  std::vector<Bone> bones = t_shape();
  bones.push_back(bone("floating", V3(5, 5, 5), V3(6, 5, 5)));
  try {
    build_skeleton(bones);
    FAIL();
  } catch (const SkeletonError& e) {
    EXPECT_EQ(e.bone(), "floating");
  }
}

TEST(Skeleton, DuplicateNamesAndNaNAreErrors) {
  std::vector<Bone> bones = t_shape();
  bones[2].name = "arm.L";
  EXPECT_THROW(build_skeleton(bones), SkeletonError);
  bones = t_shape();
  bones[1].tail.x() = std::nan("");
  EXPECT_THROW(build_skeleton(bones), SkeletonError);
  EXPECT_THROW(build_skeleton({}), SkeletonError);
}

TEST(Skeleton, ArcBetweenTwoHingesIsSplitIntoAPipe) {
  // Two valence-3 nodes joined by one bone "bridge".
  const std::vector<Bone> bones = {
      bone("bridge", V3(0, 0, 0), V3(3, 0, 0)), bone("a1", V3(0, 0, 0), V3(-1, 1, 0)),
      bone("a2", V3(0, 0, 0), V3(-1, -1, 0)),   bone("b1", V3(3, 0, 0), V3(4, 1, 0)),
      bone("b2", V3(3, 0, 0), V3(4, -1, 0))};
  const Skeleton s = build_skeleton(bones);
  EXPECT_EQ(s.nodes.size(), 8u);  // 6 joints + 2 inserted
  EXPECT_EQ(s.arcs.size(), 7u);
  int bridge_parts = 0;
  for (const SkeletonArc& a : s.arcs) {
    if (s.bones[a.bone].name != "bridge") continue;
    ++bridge_parts;
    const double len = (s.nodes[a.nodes[1]].position - s.nodes[a.nodes[0]].position).norm();
    EXPECT_NEAR(len, 1.0, 1e-12);
  }
  EXPECT_EQ(bridge_parts, 3);
  // Every neighbour of a hinge node has valence below 3 and is next to one hinge only.
  for (int v = 0; v < static_cast<int>(s.nodes.size()); ++v) {
    if (s.nodes[v].valence() < 3) continue;
    for (int a : s.nodes[v].arcs) EXPECT_LT(s.nodes[s.arcs[a].other(v)].valence(), 3);
  }
}

TEST(Skeleton, RingsAreCounted) {
  // A square ring of four bones plus a tail: one ring.
  const std::vector<Bone> bones = {
      bone("r1", V3(0, 0, 0), V3(1, 0, 0)), bone("r2", V3(1, 0, 0), V3(1, 1, 0)),
      bone("r3", V3(1, 1, 0), V3(0, 1, 0)), bone("r4", V3(0, 1, 0), V3(0, 0, 0)),
      bone("tail", V3(0, 0, 0), V3(-1, -1, 0))};
  EXPECT_EQ(build_skeleton(bones).rings, 1);
}

TEST(Skeleton, MatchingCopiesAxesAndRejectsOtherConnectivity) {
  std::vector<Bone> ref_bones = t_shape();
  ref_bones[0].axis_tail = ref_bones[1].axis_head = true;
  const Skeleton ref = build_skeleton(ref_bones);
  std::vector<Bone> other_bones = t_shape();
  for (Bone& b : other_bones) b.tail *= 1.5;  // another shape
  Skeleton other = build_skeleton(other_bones);
  match_skeleton(other, ref, "other");
  for (size_t v = 0; v < ref.nodes.size(); ++v) EXPECT_EQ(other.nodes[v].axis, ref.nodes[v].axis);

  other_bones = t_shape();
  other_bones[2].name = "leg";
  Skeleton renamed = build_skeleton(other_bones);
  try {
    match_skeleton(renamed, ref, "renamed");
    FAIL();
  } catch (const CompatibilityError& e) {
    EXPECT_NE(std::string(e.what()).find("'renamed'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("arm.R"), std::string::npos);
  }
  // Same names, but arm.R hangs from arm.L's tip.
  other_bones = t_shape();
  other_bones[2].head = other_bones[1].tail;
  Skeleton rewired = build_skeleton(other_bones);
  EXPECT_THROW(match_skeleton(rewired, ref, "rewired"), CompatibilityError);
}

TEST(SkeletonJson, RoundTrip) {
  SkeletonFile f{"t", t_shape()};
  f.bones[1].parent = "spine";
  f.bones[1].axis_head = true;
  const SkeletonFile g = parse_skeleton_json(skeleton_to_json(f));
  ASSERT_EQ(g.bones.size(), 3u);
  EXPECT_EQ(g.model, "t");
  EXPECT_EQ(g.bones[1].parent, "spine");
  EXPECT_TRUE(g.bones[1].axis_head);
  EXPECT_FALSE(g.bones[1].axis_tail);
  EXPECT_TRUE(g.bones[2].tail.isApprox(f.bones[2].tail));
}

TEST(SkeletonJson, ErrorsNameTheField) {
  const auto message = [](const std::string& text) {
    try {
      parse_skeleton_json(text);
    } catch (const SkeletonError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message(R"({"format":"x","version":1,"bones":[]})").find("format"), std::string::npos);
  EXPECT_NE(message(R"({"format":"polypipe-skeleton","version":1,"bones":[{"name":"a","head":[0,0],"tail":[1,1,1]}]})")
                .find("'a' 'head'"),
            std::string::npos);
}

}  // namespace
}  // namespace polypipe
