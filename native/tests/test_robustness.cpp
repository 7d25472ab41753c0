// Bad input (docs/robustness.md): every defect is either repaired on import
// or refused with a MeshError/SkeletonError that names what is wrong. Real
// CGAL data-set files where one has the defect, synthetic ones otherwise.
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/mesh.h"
#include "polypipe/pipeline.h"
#include "polypipe/topology.h"
#include "test_data.h"

namespace polypipe {
namespace {

using testing::bone;
using V3 = Eigen::Vector3d;

std::string mesh_text(const std::string& name) {
  std::ifstream in(testing::data_path("meshes/" + name + ".off"));
  EXPECT_TRUE(in) << name << ".off is missing: run scripts/extract_test_data.sh";
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// The message of the MeshError that validation raises ("accepted" if none).
std::string refusal(const TriMesh& mesh, const std::string& model) {
  try {
    validate_input_mesh(mesh, model);
  } catch (const MeshError& e) {
    return e.what();
  }
  return "accepted";
}

// Edges used by exactly one triangle, counted independently of topology.cpp.
int count_open_edges(const RowMatrix3i& F) {
  std::map<std::pair<int, int>, int> uses;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  int open = 0;
  for (const auto& [edge, n] : uses) open += n == 1;
  return open;
}

#define EXPECT_MENTIONS(message, text) \
  EXPECT_NE((message).find(text), std::string::npos) << "missing \"" << (text) << "\" in: " << (message)

// ---------------------------------------------------------------- open meshes

TEST(RobustMesh, OpenMeshesNameTheirHoles) {
  for (const char* name : {"lion", "elephant-with-holes", "mesh_with_border"}) {
    SCOPED_TRACE(name);
    const TriMesh m = testing::cgal_mesh(name);
    const std::string why = refusal(m, name);
    EXPECT_MENTIONS(why, std::string("mesh '") + name + "'");
    EXPECT_MENTIONS(why, "not closed: " + std::to_string(count_open_edges(m.F)) + " boundary edges");
    EXPECT_MENTIONS(why, "hole(s), e.g. the edge between vertices");
  }
}

TEST(RobustMesh, HoleCountIsTheNumberOfBoundaryLoops) {
  // CGAL's mesh_with_border.off has its border as one loop; removing one
  // triangle far from it opens a second hole.
  TriMesh m = testing::cgal_mesh("larger_sphere");
  EXPECT_EQ(analyze_topology(m.F, static_cast<int>(m.V.rows())).boundary_loops, 0);
  const Eigen::Index last = m.F.rows() - 1;
  m.F.row(0) = m.F.row(last);
  m.F.conservativeResize(last, 3);
  EXPECT_EQ(analyze_topology(m.F, static_cast<int>(m.V.rows())).boundary_loops, 1);
  const TriMesh border = testing::cgal_mesh("mesh_with_border");
  const TopologyReport t = analyze_topology(border.F, static_cast<int>(border.V.rows()));
  EXPECT_GE(t.boundary_loops, 1);
  EXPECT_LE(t.boundary_loops, t.boundary_edges / 3);
}

TEST(RobustMesh, SeveralComponentsAreCountedWithTheirSizes) {
  const TriMesh m = testing::cgal_mesh("blobby_3cc");
  const TopologyReport t = analyze_topology(m.F, static_cast<int>(m.V.rows()));
  ASSERT_EQ(t.components, 3);
  EXPECT_EQ(t.component_faces[0] + t.component_faces[1] + t.component_faces[2], m.F.rows());
  const std::string why = refusal(m, "blobby_3cc");
  EXPECT_MENTIONS(why, "3 connected components (" + std::to_string(t.component_faces[0]) + ", ");
}

// ------------------------------------------------------------- non-manifold

// Two copies of a closed mesh; the second's vertex `join` is identified with
// the first's vertex `at` after moving the copy there.
TriMesh touching_copies(const TriMesh& m, int at, int join, const V3& offset) {
  TriMesh out;
  const Eigen::Index n = m.V.rows();
  out.V.resize(2 * n, 3);
  out.V.topRows(n) = m.V;
  const Eigen::RowVector3d shift = m.V.row(at) - m.V.row(join) + offset.transpose();
  out.V.bottomRows(n) = m.V.rowwise() + shift;
  out.F.resize(2 * m.F.rows(), 3);
  out.F.topRows(m.F.rows()) = m.F;
  out.F.bottomRows(m.F.rows()) = m.F.array() + static_cast<int>(n);
  for (Eigen::Index f = m.F.rows(); f < out.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (out.F(f, k) == join + n) out.F(f, k) = at;
  return out;
}

TEST(RobustMesh, NonManifoldVertexIsNamed) {
  // Two spheres touching at one vertex (a "bowtie" vertex).
  const TriMesh sphere = testing::cgal_mesh("larger_sphere");
  Eigen::Index right, left;
  sphere.V.col(0).maxCoeff(&right);
  sphere.V.col(0).minCoeff(&left);
  const TriMesh m = touching_copies(sphere, static_cast<int>(right), static_cast<int>(left), V3::Zero());
  const TopologyReport t = analyze_topology(m.F, static_cast<int>(m.V.rows()));
  EXPECT_EQ(t.nonmanifold_vertices, 1);
  EXPECT_EQ(t.first_nonmanifold_vertex, right);
  EXPECT_EQ(t.nonmanifold_edges, 0);
  EXPECT_MENTIONS(refusal(m, "bowtie"), "1 non-manifold vertices where separate sheets touch, e.g. vertex " +
                                            std::to_string(right));
}

TEST(RobustMesh, NonManifoldEdgeIsNamedWithItsFaceCount) {
  // Two tetrahedra sharing edge (0, 1): four faces meet there.
  const TriMesh tet = testing::cgal_mesh("tetrahedron");
  TriMesh m = touching_copies(tet, 0, 0, V3(0, 0, 0));
  const int n = static_cast<int>(tet.V.rows());
  m.V.bottomRows(n) = tet.V;  // the copy mirrored through the plane of the shared edge
  const V3 a = tet.V.row(0), b = tet.V.row(1), axis = (b - a).normalized();
  for (int v = 0; v < n; ++v) {
    const V3 p = tet.V.row(v), r = p - a - (p - a).dot(axis) * axis;
    m.V.row(n + v) = p - 2 * r;  // rotated half a turn about the edge
  }
  for (Eigen::Index f = tet.F.rows(); f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.F(f, k) == n + 1) m.F(f, k) = 1;
  const TopologyReport t = analyze_topology(m.F, static_cast<int>(m.V.rows()));
  ASSERT_EQ(t.nonmanifold_edges, 1);
  EXPECT_EQ(t.first_nonmanifold_edge, (std::array<int, 2>{0, 1}));
  EXPECT_EQ(t.first_nonmanifold_edge_faces, 4);
  EXPECT_TRUE(t.closed());
  EXPECT_MENTIONS(refusal(m, "two_tets"),
                  "1 non-manifold edges, e.g. the edge between vertices 0 and 1");
  EXPECT_MENTIONS(refusal(m, "two_tets"), "shared by 4 faces");
}

// -------------------------------------------------------------- duplicates

// The same mesh as a triangle soup (every face with its own three vertices,
// as STL stores it), as OFF text.
std::string soup_off(const TriMesh& m) {
  std::ostringstream out;
  out.precision(17);
  out << "OFF\n" << 3 * m.F.rows() << ' ' << m.F.rows() << " 0\n";
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      out << m.V(m.F(f, k), 0) << ' ' << m.V(m.F(f, k), 1) << ' ' << m.V(m.F(f, k), 2) << '\n';
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    out << "3 " << 3 * f << ' ' << 3 * f + 1 << ' ' << 3 * f + 2 << '\n';
  return out.str();
}

TEST(RobustMesh, TriangleSoupIsWeldedOnImport) {
  const TriMesh sphere = testing::cgal_mesh("larger_sphere");
  MeshRepairs repairs;
  const TriMesh welded = parse_off(soup_off(sphere), "soup", &repairs);
  EXPECT_EQ(welded.V.rows(), sphere.V.rows());
  EXPECT_EQ(welded.F.rows(), sphere.F.rows());
  EXPECT_EQ(repairs.welded_vertices, 3 * sphere.F.rows() - sphere.V.rows());
  EXPECT_EQ(validate_input_mesh(welded, "soup"), 0);
}

TEST(RobustMesh, UnweldedDuplicatesAreNamedAsTheCauseOfHoles) {
  // Data handed over directly (as from Blender) is not repaired: the error
  // says the open edges come from duplicate vertices.
  const TriMesh sphere = testing::cgal_mesh("larger_sphere");
  TriMesh soup;
  soup.V.resize(3 * sphere.F.rows(), 3);
  soup.F.resize(sphere.F.rows(), 3);
  for (Eigen::Index f = 0; f < sphere.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      soup.V.row(3 * f + k) = sphere.V.row(sphere.F(f, k));
      soup.F(f, k) = static_cast<int>(3 * f + k);
    }
  const std::string why = refusal(soup, "soup");
  EXPECT_MENTIONS(why, "not closed");
  EXPECT_MENTIONS(why, std::to_string(3 * sphere.F.rows() - sphere.V.rows()) +
                           " vertices there duplicate others (merge them");
}

TEST(RobustMesh, RealFilesWithDuplicateVertices) {
  // CGAL's quads_to_stitch.off: two quad strips with 5 duplicated vertices
  // along the seam. cow.off has two distinct vertices at one position inside
  // its closed surface: those are not open-edge vertices and stay apart.
  MeshRepairs stitch;
  const TriMesh s = read_mesh(testing::data_path("meshes/quads_to_stitch.off"), &stitch);
  EXPECT_EQ(stitch.welded_vertices, 5);
  EXPECT_EQ(stitch.triangulated_polygons, 8);
  EXPECT_EQ(s.V.rows(), 15);
  MeshRepairs cow;
  const TriMesh c = read_mesh(testing::data_path("meshes/cow.off"), &cow);
  EXPECT_EQ(cow.welded_vertices, 0);
  EXPECT_EQ(c.V.rows(), 2904);
  EXPECT_EQ(validate_input_mesh(c, "cow"), 0);
}

// ------------------------------------------------------ degenerate faces

TEST(RobustMesh, ZeroAreaFacesAreRefusedByIndex) {
  // CGAL's degtri_sliding.off has four zero-area triangles.
  const TriMesh m = testing::cgal_mesh("degtri_sliding");
  const std::string why = refusal(m, "degtri_sliding");
  EXPECT_MENTIONS(why, "4 degenerate (zero-area) faces, e.g. face ");
  EXPECT_MENTIONS(why, "Degenerate Dissolve");
}

TEST(RobustMesh, FacesRepeatingAVertexAreDroppedOnImport) {
  // A closed tetrahedron plus a face that collapses to an edge and one with
  // a zero-length edge (a quad with a repeated corner, i.e. a triangle).
  std::string text = mesh_text("tetrahedron");
  const TriMesh tet = parse_off(text, "tetrahedron");
  std::ostringstream off;
  off.precision(17);
  off << "OFF\n4 6 0\n";
  for (int v = 0; v < 4; ++v) off << tet.V(v, 0) << ' ' << tet.V(v, 1) << ' ' << tet.V(v, 2) << '\n';
  off << "4 " << tet.F(0, 0) << ' ' << tet.F(0, 1) << ' ' << tet.F(0, 1) << ' ' << tet.F(0, 2) << '\n';
  for (int f = 1; f < 4; ++f) off << "3 " << tet.F(f, 0) << ' ' << tet.F(f, 1) << ' ' << tet.F(f, 2) << '\n';
  off << "3 0 0 1\n2 2 3\n";
  MeshRepairs repairs;
  const TriMesh m = parse_off(off.str(), "tet_with_slivers", &repairs);
  EXPECT_EQ(repairs.dropped_faces, 2);
  EXPECT_EQ(repairs.triangulated_polygons, 0);
  EXPECT_EQ(m.F.rows(), 4);
  EXPECT_EQ(validate_input_mesh(m, "tet_with_slivers"), 0);
  // Handed over directly, such a face is refused by index.
  TriMesh raw = tet;
  raw.F.conservativeResize(5, 3);
  raw.F.row(4) << 0, 0, 1;
  EXPECT_MENTIONS(refusal(raw, "tet"), "1 degenerate faces that repeat a vertex, e.g. face 4 (vertices 0, 0, 1)");
}

// ---------------------------------------------------------------- n-gons

TEST(RobustMesh, PolygonsAreTriangulatedOnImport) {
  // CGAL's double-torus-example.off: a closed genus-2 mesh of quads and
  // pentagons to heptagons; cube_poly.off: quads and triangles.
  MeshRepairs torus;
  const TriMesh t = read_mesh(testing::data_path("meshes/double-torus-example.off"), &torus);
  EXPECT_EQ(torus.triangulated_polygons, 220);
  EXPECT_EQ(validate_input_mesh(t, "double-torus-example"), 2);
  MeshRepairs cube;
  const TriMesh c = read_mesh(testing::data_path("meshes/cube_poly.off"), &cube);
  EXPECT_EQ(cube.triangulated_polygons, 5);
  EXPECT_EQ(c.F.rows(), 12);
  EXPECT_EQ(validate_input_mesh(c, "cube_poly"), 0);
}

TEST(RobustMesh, InconsistentOrientationIsRepairedOnImport) {
  // CGAL's cube-shuffled.off has faces wound both ways (OpenMesh's reader
  // used to drop five of its twelve faces instead).
  MeshRepairs repairs;
  const TriMesh m = read_mesh(testing::data_path("meshes/cube-shuffled.off"), &repairs);
  EXPECT_EQ(m.F.rows(), 12);
  EXPECT_GT(repairs.flipped_faces, 0);
  EXPECT_LE(repairs.flipped_faces, 6);  // the fewer of the two choices
  EXPECT_EQ(validate_input_mesh(m, "cube-shuffled"), 0);
  // Handed over directly, mixed winding is refused with an example edge.
  TriMesh mixed = testing::cgal_mesh("cube");
  mixed.F.row(3) = mixed.F.row(3).reverse().eval();
  EXPECT_MENTIONS(refusal(mixed, "cube"), "not consistently oriented (3 flipped edges, e.g. the edge between");
}

TEST(RobustMesh, InwardFacingSurfaceIsTurnedOnImportAndRefusedOtherwise) {
  TriMesh inward = testing::cgal_mesh("larger_sphere");
  inward.F.col(1).swap(inward.F.col(2));
  EXPECT_MENTIONS(refusal(inward, "sphere"), "its faces point inwards");
  std::ostringstream off;
  off.precision(17);
  off << "OFF\n" << inward.V.rows() << ' ' << inward.F.rows() << " 0\n";
  for (Eigen::Index v = 0; v < inward.V.rows(); ++v)
    off << inward.V(v, 0) << ' ' << inward.V(v, 1) << ' ' << inward.V(v, 2) << '\n';
  for (Eigen::Index f = 0; f < inward.F.rows(); ++f)
    off << "3 " << inward.F(f, 0) << ' ' << inward.F(f, 1) << ' ' << inward.F(f, 2) << '\n';
  MeshRepairs repairs;
  const TriMesh outward = parse_off(off.str(), "sphere", &repairs);
  EXPECT_TRUE(repairs.turned_outwards);
  EXPECT_EQ(validate_input_mesh(outward, "sphere"), 0);
}

// ------------------------------------------- NaN, huge, empty, truncated

TEST(RobustMesh, NonFiniteCoordinatesNameTheVertex) {
  const std::string text = mesh_text("tetrahedron");
  const TriMesh tet = parse_off(text, "tetrahedron");
  for (const char* bad : {"nan", "inf", "-inf"}) {
    SCOPED_TRACE(bad);
    std::ostringstream off;
    off << "OFF\n4 4 0\n";
    for (int v = 0; v < 4; ++v)
      off << tet.V(v, 0) << ' ' << (v == 2 ? std::string(bad) : std::to_string(tet.V(v, 1))) << ' '
          << tet.V(v, 2) << '\n';
    for (int f = 0; f < 4; ++f) off << "3 " << tet.F(f, 0) << ' ' << tet.F(f, 1) << ' ' << tet.F(f, 2) << '\n';
    const TriMesh m = parse_off(off.str(), "tet");
    EXPECT_MENTIONS(refusal(m, "tet"), "NaN or infinite vertex coordinates: vertex 2 is");
  }
  TriMesh huge = tet;
  huge.V(3, 0) = 1e200;
  EXPECT_MENTIONS(refusal(huge, "tet"), "vertex 3 at");
}

TEST(RobustMesh, EmptyAndTruncatedFilesAreNamed) {
  const auto read_error = [](const std::string& text) {
    try {
      parse_off(text, "input.off");
    } catch (const MeshError& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  EXPECT_MENTIONS(read_error(""), "'input.off' is empty");
  EXPECT_MENTIONS(read_error("OFF\n0 0 0\n"), "holds no faces");
  EXPECT_MENTIONS(read_error("OFF\n3 1 0\n0 0 0\n1 0 0\n1 0 0\n3 0 1 1\n"),
                  "no faces with three distinct corners");
  const std::string text = mesh_text("tetrahedron");
  EXPECT_MENTIONS(read_error(text.substr(0, text.size() / 2)), "is cut short");
  EXPECT_MENTIONS(read_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
                  "line 6: face 0 uses vertex 7, but there are only 3 vertices");
  EXPECT_MENTIONS(read_error("OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n"),
                  "line 4: vertex 1 needs three numbers");
  // Vertex and face lines are read side by side: the first error in the file
  // is still the one reported.
  EXPECT_MENTIONS(read_error("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 7\n"),
                  "line 4: vertex 1 needs three numbers");
  EXPECT_MENTIONS(read_error("OFF BINARY\n"), "binary OFF");
  EXPECT_MENTIONS(refusal(TriMesh{}, "nothing"), "mesh 'nothing' is empty");
}

TEST(RobustMesh, EveryDataSetFileReadsOrIsRefusedByName) {
  // The whole CGAL data set: no file crashes the reader, and each is either
  // usable or refused with its name.
  int usable = 0, refused = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testing::data_path("meshes"))) {
    if (entry.path().extension() != ".off") continue;
    const std::string name = entry.path().stem().string();
    try {
      validate_input_mesh(read_mesh(entry.path().string()), name);
      ++usable;
    } catch (const MeshError& e) {
      EXPECT_MENTIONS(std::string(e.what()), name);
      ++refused;
    }
  }
  EXPECT_GT(usable, 40);
  EXPECT_GT(refused, 20);
}

// ------------------------------------------------------------- skeletons

TEST(RobustSkeleton, CrossingBonesAreNamed) {
  // An "X" of two bones that meet away from any joint, held together by a
  // third bone so the skeleton is connected.
  const std::vector<Bone> bones = {bone("bar", V3(0, 0, 0), V3(2, 0, 0)),
                                   bone("cross", V3(1, -1, 0), V3(1, 1, 0)),
                                   bone("link", V3(2, 0, 0), V3(1, 1, 0))};
  try {
    build_skeleton(bones);
    FAIL() << "crossing bones accepted";
  } catch (const SkeletonError& e) {
    EXPECT_MENTIONS(std::string(e.what()), "bones 'bar' and 'cross' cross");
    EXPECT_EQ(e.bone(), "bar");
  }
  // Moved apart by more than the tolerance they are fine.
  std::vector<Bone> apart = bones;
  apart[1].head.z() = apart[1].tail.z() = 0.01;
  apart[2].tail.z() = 0.01;
  EXPECT_NO_THROW(build_skeleton(apart));
}

TEST(RobustSkeleton, CrossingBoneInARealModelIsNamedWithTheModel) {
  // man: a bone from the left shoulder through the middle of spine.1.
  ModelInput m = testing::fixture_model("man", "man.json");
  const auto find = [&](const std::string& name) {
    for (const Bone& b : m.bones)
      if (b.name == name) return b;
    ADD_FAILURE() << name;
    return Bone{};
  };
  const V3 mid = 0.5 * (find("spine.1").head + find("spine.1").tail);
  const V3 shoulder = find("shoulder.L").tail;
  m.bones.push_back(bone("sash", shoulder, 2 * mid - shoulder));
  try {
    build_polypipe(m);
    FAIL() << "crossing bones accepted";
  } catch (const SkeletonError& e) {
    EXPECT_MENTIONS(std::string(e.what()), "model 'man'");
    EXPECT_MENTIONS(std::string(e.what()), "'sash' and 'spine.1' cross");
  }
}

TEST(RobustSkeleton, AxisMarkAtAJointThatDoesNotBranchIsNamed) {
  // A chain of two bones: their joint has valence 2 and no axes.
  std::vector<Bone> chain = {bone("upper", V3(0, 0, 0), V3(0, 0, 1)),
                             bone("lower", V3(0, 0, 1), V3(0, 0, 2))};
  chain[1].axis_head = true;
  chain[0].axis_tail = true;
  try {
    build_skeleton(chain);
    FAIL() << "axis marks at a valence-2 joint accepted";
  } catch (const SkeletonError& e) {
    EXPECT_MENTIONS(std::string(e.what()), "as an axis, but that joint is not a branching joint (2 bone(s)");
    EXPECT_TRUE(e.bone() == "upper" || e.bone() == "lower") << e.bone();
  }
  // A mark on the far (leaf) end of a bone whose other end branches.
  std::vector<Bone> t = {bone("spine", V3(0, -1, 0), V3(0, 0, 0)), bone("arm.L", V3(0, 0, 0), V3(1, 0, 0)),
                         bone("arm.R", V3(0, 0, 0), V3(-1, 0, 0))};
  t[1].axis_tail = true;
  try {
    build_skeleton(t);
    FAIL();
  } catch (const SkeletonError& e) {
    EXPECT_MENTIONS(std::string(e.what()), "bone 'arm.L' marks its tail as an axis");
  }
}

// A star of `directions.size()` bones from the centre of CGAL's
// larger_sphere (radius 1), each half a radius long.
ModelInput sphere_star(const std::vector<V3>& directions) {
  ModelInput m;
  m.name = "larger_sphere";
  m.mesh = testing::cgal_mesh("larger_sphere");
  for (size_t i = 0; i < directions.size(); ++i)
    m.bones.push_back(bone("ray" + std::to_string(10 + i), V3::Zero(), 0.5 * directions[i].normalized()));
  return m;
}

TEST(RobustSkeleton, ValenceTwelveNodeQuadrangulates) {
  // Twelve bones from one joint towards the icosahedron's vertices: one hinge
  // of valence 12, through the whole pipeline.
  const double g = (1 + std::sqrt(5.0)) / 2;
  std::vector<V3> dirs;
  for (double s : {-1.0, 1.0})
    for (double t : {-1.0, 1.0}) {
      dirs.emplace_back(0, s, t * g);
      dirs.emplace_back(s, t * g, 0);
      dirs.emplace_back(t * g, 0, s);
    }
  const ModelInput m = sphere_star(dirs);
  QuadrangulateOptions options;
  options.resample.target_quads = 600;
  options.compute_metrics = false;
  const QuadrangulationResult r = quadrangulate(m, options);
  int hubs = 0;
  for (const auto& node : r.polypipe.skeleton.nodes) hubs += node.valence() == 12;
  EXPECT_EQ(hubs, 1);
  const QuadMesh& q = r.quads.mesh;
  const TopologyReport t = analyze_topology(q.Q, static_cast<int>(q.V.rows()));
  EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
  EXPECT_EQ(t.genus(), 0);
  for (Eigen::Index v = 0; v < q.V.rows(); ++v) EXPECT_NEAR(q.V.row(v).norm(), 1.0, 0.01);
}

}  // namespace
}  // namespace polypipe
