#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/mesh.h"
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

}  // namespace
}  // namespace polypipe
