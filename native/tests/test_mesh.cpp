#include <cmath>
#include <cstdlib>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/mesh.h"
#include "polypipe/topology.h"
#include "test_data.h"

namespace polypipe {
namespace {

TEST(ReadMesh, OffWithLeadingCommentLines) {
  // CGAL's sphere966.off starts with '#' lines, which OpenMesh's reader rejects.
  const TriMesh m = read_mesh(testing::data_path("meshes/sphere966.off"));
  EXPECT_EQ(m.V.rows(), 926);  // as its header says
  EXPECT_EQ(m.F.rows(), 2 * m.V.rows() - 4);  // closed genus-0 triangle mesh
  EXPECT_EQ(validate_input_mesh(m, "sphere966"), 0);
}

TEST(ReadMesh, MissingFileIsAMeshError) {
  EXPECT_THROW(read_mesh(testing::data_path("meshes/no-such-mesh.off")), MeshError);
}

TEST(ValidateInputMesh, NamesTheProblem) {
  TriMesh m = read_mesh(testing::data_path("meshes/larger_sphere.off"));
  const auto message = [](const TriMesh& mesh) {
    try {
      validate_input_mesh(mesh, "sphere");
    } catch (const MeshError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  TriMesh open = m;
  open.F.conservativeResize(open.F.rows() - 1, 3);
  EXPECT_NE(message(open).find("not closed"), std::string::npos);
  TriMesh nan = m;
  nan.V(0, 0) = std::nan("");
  EXPECT_NE(message(nan).find("NaN"), std::string::npos);
  EXPECT_NE(message(TriMesh{}).find("empty"), std::string::npos);
  TriMesh two = m;  // two copies side by side: two components
  two.V.conservativeResize(2 * m.V.rows(), 3);
  two.V.bottomRows(m.V.rows()) = m.V.rowwise() + Eigen::RowVector3d(5, 0, 0);
  two.F.conservativeResize(2 * m.F.rows(), 3);
  two.F.bottomRows(m.F.rows()) = m.F.array() + static_cast<int>(m.V.rows());
  EXPECT_NE(message(two).find("2 connected components"), std::string::npos);
}

TEST(ReadMesh, OffNumbersReadAsStrtodReadsThem) {
  // Plain decimals go through std::from_chars, the rest (a sign, hex, an
  // exponent out of range) through strtod: the same tokens are accepted with
  // the same values as before.
  const std::string text =
      "OFF\n+4 4 0\n"
      "+1 0x1p-1 .5\n"
      "5. -0 1e0\n"
      "0.1 1e-320 -2.5e+1\n"
      "1e400 0 0\n"
      "3 0 1 2\n+3 0 2 3\n3 0 3 1\n3 1 3 2\n";
  const TriMesh m = parse_off(text, "numbers");
  ASSERT_EQ(m.V.rows(), 4);
  EXPECT_EQ(m.V(0, 0), 1.0);
  EXPECT_EQ(m.V(0, 1), 0.5);
  EXPECT_EQ(m.V(0, 2), 0.5);
  EXPECT_EQ(m.V(1, 0), 5.0);
  EXPECT_TRUE(std::signbit(m.V(1, 1)));
  EXPECT_EQ(m.V(2, 0), std::strtod("0.1", nullptr));
  EXPECT_EQ(m.V(2, 1), std::strtod("1e-320", nullptr));
  EXPECT_EQ(m.V(2, 2), -25.0);
  EXPECT_TRUE(std::isinf(m.V(3, 0)));  // reaches validation, which names the vertex
  EXPECT_THROW(validate_input_mesh(m, "numbers"), MeshError);
  EXPECT_THROW(parse_off("OFF\n3 1 0\n0 0 0\n1 0 0x\n0 1 0\n3 0 1 2\n", "bad"), MeshError);
  EXPECT_THROW(parse_off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999999999999\n", "bad"), MeshError);
}

TEST(Topology, EdgeAnalysisAgreesWithTheFullOneOnRealMeshes) {
  // analyze_edges is analyze_topology without the vertex fans; both sort the
  // half-edges by their smaller end first.
  for (const char* name : {"bunny00", "refined_elephant", "eight"}) {
    const TriMesh m = testing::cgal_mesh(name);
    const int n = static_cast<int>(m.V.rows());
    const TopologyReport full = analyze_topology(m.F, n), edges = analyze_edges(face_lists(m.F), n);
    EXPECT_EQ(edges.num_edges, full.num_edges) << name;
    EXPECT_EQ(full.num_edges, 3 * m.F.rows() / 2) << name;  // closed triangle mesh
    EXPECT_EQ(edges.euler, full.euler) << name;
    EXPECT_EQ(edges.components, 1) << name;
    EXPECT_TRUE(edges.closed() && edges.oriented() && full.manifold()) << name;
    EXPECT_EQ(edges.nonmanifold_vertices, 0) << name;
    // A face turned round shows up as flipped edges, one open edge as a hole.
    TriMesh flipped = m;
    std::swap(flipped.F(7, 1), flipped.F(7, 2));
    EXPECT_EQ(analyze_edges(face_lists(flipped.F), n).inconsistent_edges, 3) << name;
    TriMesh open = m;
    open.F.conservativeResize(open.F.rows() - 1, 3);
    const TopologyReport hole = analyze_edges(face_lists(open.F), n);
    EXPECT_EQ(hole.boundary_edges, 3) << name;
    EXPECT_EQ(hole.boundary_loops, 1) << name;
  }
}

TEST(ValidateInputMesh, ValuesAloneAcceptWhatTheSurfaceChecksRefuse) {
  // validate_mesh_values is what the surface index needs: an open mesh passes
  // it (the full validation refuses it), NaN and bad indices do not.
  TriMesh m = testing::cgal_mesh("bunny00");
  TriMesh open = m;
  open.F.conservativeResize(open.F.rows() - 1, 3);
  EXPECT_NO_THROW(validate_mesh_values(open, "bunny00"));
  EXPECT_THROW(validate_input_mesh(open, "bunny00"), MeshError);
  TriMesh nan = m;
  nan.V(5, 1) = std::nan("");
  EXPECT_THROW(validate_mesh_values(nan, "bunny00"), MeshError);
  TriMesh index = m;
  index.F(3, 2) = static_cast<int>(m.V.rows());
  EXPECT_THROW(validate_mesh_values(index, "bunny00"), MeshError);
}

}  // namespace
}  // namespace polypipe
