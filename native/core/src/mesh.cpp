#include "polypipe/mesh.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include "polypipe/errors.h"
#include "polypipe/topology.h"

namespace polypipe {

namespace {
using OMPolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;


// OFF files may start with comment lines (CGAL writes them), which
// OpenMesh's reader rejects. This reader skips '#' comments and ignores
// per-element colours; polygons are kept as index lists.
bool read_off_with_comments(const std::string& path, OMPolyMesh& om) {
  std::ifstream in(path);
  if (!in) return false;
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  }
  if (lines.empty()) return false;
  std::istringstream header(lines[0]);
  std::string magic;
  header >> magic;
  if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0) return false;
  size_t next = 1;
  long nv = -1, nf = -1;
  if (!(header >> nv >> nf)) {
    if (lines.size() < 2) return false;
    std::istringstream counts(lines[next++]);
    if (!(counts >> nv >> nf)) return false;
  }
  if (nv < 0 || nf < 0 || lines.size() < next + static_cast<size_t>(nv + nf)) return false;
  for (long v = 0; v < nv; ++v) {
    std::istringstream row(lines[next++]);
    double x, y, z;
    if (!(row >> x >> y >> z)) return false;
    om.add_vertex(OMPolyMesh::Point(x, y, z));
  }
  for (long f = 0; f < nf; ++f) {
    std::istringstream row(lines[next++]);
    long n;
    if (!(row >> n) || n < 3) return false;
    std::vector<OMPolyMesh::VertexHandle> ids;
    for (long k = 0; k < n; ++k) {
      long id;
      if (!(row >> id) || id < 0 || id >= nv) return false;
      ids.emplace_back(static_cast<int>(id));
    }
    om.add_face(ids);  // a non-manifold face is skipped by OpenMesh and reported by validation
  }
  return true;
}
}  // namespace

TriMesh read_mesh(const std::string& path) {
  OMPolyMesh om;
  OpenMesh::IO::Options opt;
  const bool is_off = path.size() >= 4 && path.compare(path.size() - 4, 4, ".off") == 0;
  if (!OpenMesh::IO::read_mesh(om, path, opt)) {
    om.clear();
    if (!is_off || !read_off_with_comments(path, om))
      throw MeshError("cannot read mesh file '" + path + "' (OFF, OBJ and PLY are supported)");
  }
  TriMesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(om.n_vertices()), 3);
  for (auto v : om.vertices()) {
    const auto p = om.point(v);
    mesh.V.row(v.idx()) << p[0], p[1], p[2];
  }
  std::vector<Eigen::Vector3i> tris;
  for (auto f : om.faces()) {
    std::vector<int> ids;
    for (auto v : om.fv_range(f)) ids.push_back(v.idx());
    for (size_t k = 1; k + 1 < ids.size(); ++k) tris.emplace_back(ids[0], ids[k], ids[k + 1]);
  }
  mesh.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f) mesh.F.row(static_cast<Eigen::Index>(f)) = tris[f];
  if (mesh.F.rows() == 0) throw MeshError("mesh file '" + path + "' holds no faces");
  return mesh;
}

void write_obj(const std::string& path, const QuadMesh& mesh) {
  std::ofstream out(path);
  if (!out) throw Error("cannot write '" + path + "'");
  out.precision(9);
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
    out << "v " << mesh.V(v, 0) << ' ' << mesh.V(v, 1) << ' ' << mesh.V(v, 2) << '\n';
  for (Eigen::Index f = 0; f < mesh.Q.rows(); ++f)
    out << "f " << mesh.Q(f, 0) + 1 << ' ' << mesh.Q(f, 1) + 1 << ' ' << mesh.Q(f, 2) + 1 << ' '
        << mesh.Q(f, 3) + 1 << '\n';
  if (!out) throw Error("cannot write '" + path + "'");
}

std::optional<Eigen::Vector3d> barycentric_coordinates(const Eigen::Vector3d& a,
                                                       const Eigen::Vector3d& b,
                                                       const Eigen::Vector3d& c,
                                                       const Eigen::Vector3d& p) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double nn = n.squaredNorm();
  if (nn <= 0) return std::nullopt;
  const double wa = (c - b).cross(p - b).dot(n) / nn;
  const double wb = (a - c).cross(p - c).dot(n) / nn;
  return Eigen::Vector3d(wa, wb, 1.0 - wa - wb);
}

double bounding_box_diagonal(const RowMatrix3d& V) {
  if (V.rows() == 0) return 0.0;
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
}

int validate_input_mesh(const TriMesh& mesh, const std::string& model) {
  const std::string who = "mesh '" + model + "'";
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) throw MeshError(who + " is empty");
  if (!mesh.V.allFinite()) throw MeshError(who + " has NaN or infinite vertex coordinates");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows())
    throw MeshError(who + " has face indices out of range");
  const double diag = bounding_box_diagonal(mesh.V);
  int zero_area = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                          c = mesh.V.row(mesh.F(f, 2));
    if ((b - a).cross(c - a).norm() <= 1e-14 * diag * diag) ++zero_area;
  }
  const TopologyReport t = analyze_topology(mesh.F, static_cast<int>(mesh.V.rows()));
  if (t.degenerate_faces > 0 || zero_area > 0)
    throw MeshError(who + " has " + std::to_string(std::max(t.degenerate_faces, zero_area)) +
                    " degenerate (zero-area) faces");
  if (t.nonmanifold_edges > 0)
    throw MeshError(who + " has " + std::to_string(t.nonmanifold_edges) + " non-manifold edges");
  if (t.nonmanifold_vertices > 0)
    throw MeshError(who + " has " + std::to_string(t.nonmanifold_vertices) +
                    " non-manifold vertices");
  if (t.boundary_edges > 0)
    throw MeshError(who + " is not closed: " + std::to_string(t.boundary_edges) +
                    " boundary edges (fill its holes first)");
  if (t.components != 1)
    throw MeshError(who + " has " + std::to_string(t.components) +
                    " connected components; one closed surface is needed");
  if (!t.oriented())
    throw MeshError(who + " is not consistently oriented (" +
                    std::to_string(t.inconsistent_edges) + " flipped edges)");
  if (t.num_vertices != mesh.V.rows())
    throw MeshError(who + " has " + std::to_string(mesh.V.rows() - t.num_vertices) +
                    " unreferenced vertices");
  return t.genus();
}

}  // namespace polypipe
