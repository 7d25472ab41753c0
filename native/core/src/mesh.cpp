#include "polypipe/mesh.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <sstream>
#include <string_view>
#include <tuple>

#include <tbb/parallel_invoke.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include "polypipe/errors.h"
#include "polypipe/topology.h"

namespace polypipe {

namespace {

// A polygon mesh as a file holds it, before any repair.
struct PolygonSoup {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::vector<int>> faces;
};

// ------------------------------------------------------------------ parsing

// The non-blank lines of a text file without '#' comments, with their
// 1-based numbers.
struct Line {
  size_t number;
  std::string_view text;
};

std::vector<Line> content_lines(const std::string& text) {
  std::vector<Line> out;
  size_t number = 0;
  for (size_t start = 0; start <= text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++number;
    std::string_view line(text.data() + start, end - start);
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r\f\v") != std::string_view::npos) out.push_back({number, line});
    start = end + 1;
  }
  return out;
}

// Reads whitespace-separated numbers from one line. std::from_chars reads the
// plain decimal tokens (correctly rounded, as strtod); anything else ("+1",
// hex, out of range) goes to strtod/strtoll, which also read "nan" and "inf",
// so such coordinates reach validation, which names the vertex.
class Fields {
 public:
  explicit Fields(std::string_view line) : text_(line) {}
  bool number(double& out) {
    const std::string_view token = next_view();
    if (token.empty()) return false;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), out);
    if (error == std::errc() && end == token.data() + token.size()) return true;
    const std::string copy(token);
    char* stop = nullptr;
    out = std::strtod(copy.c_str(), &stop);
    return *stop == '\0';
  }
  bool integer(long long& out) {
    const std::string_view token = next_view();
    if (token.empty()) return false;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), out);
    if (error == std::errc() && end == token.data() + token.size()) return true;
    const std::string copy(token);
    char* stop = nullptr;
    errno = 0;
    out = std::strtoll(copy.c_str(), &stop, 10);
    return *stop == '\0' && errno == 0;
  }
  std::string next() { return std::string(next_view()); }

 private:
  std::string_view next_view() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    const size_t start = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  std::string_view text_;
  size_t pos_ = 0;
};

[[noreturn]] void bad_line(const std::string& name, const Line& line, const std::string& what) {
  throw MeshError("mesh file '" + name + "', line " + std::to_string(line.number) + ": " + what);
}

// OFF as CGAL and Geomview write it: '#' comments, counts on the header line
// or the next, per-element colours after the coordinates or indices.
PolygonSoup parse_off_soup(const std::string& text, const std::string& name) {
  const std::vector<Line> lines = content_lines(text);
  if (lines.empty()) throw MeshError("mesh file '" + name + "' is empty");
  Fields header(lines[0].text);
  const std::string magic = header.next();
  if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0)
    bad_line(name, lines[0], "not an OFF file (it must start with OFF)");
  if (magic.find('4') != std::string::npos || magic.find('n') != std::string::npos)
    bad_line(name, lines[0], "only three-dimensional OFF is supported, not '" + magic + "'");
  size_t next = 1;
  long long nv = 0, nf = 0;
  const std::string rest = header.next();
  if (rest == "BINARY") bad_line(name, lines[0], "binary OFF is not supported; save it as text");
  Fields counts(rest.empty() ? (next < lines.size() ? lines[next++].text : "") : lines[0].text);
  if (!rest.empty()) counts.next();  // the magic again
  if (!counts.integer(nv) || !counts.integer(nf) || nv < 0 || nf < 0 || nv > INT_MAX)
    bad_line(name, lines[std::min(next, lines.size()) - 1],
             "expected the vertex and face counts (two non-negative integers)");
  if (lines.size() - next < static_cast<size_t>(nv) + static_cast<size_t>(nf))
    throw MeshError("mesh file '" + name + "' is cut short: its header announces " +
                    std::to_string(nv) + " vertices and " + std::to_string(nf) +
                    " faces, but it has only " + std::to_string(lines.size() - next) +
                    " lines of data");
  PolygonSoup soup;
  // The vertex lines and the face lines are read side by side (a face's
  // indices are checked against the header's count, not the vertices read);
  // an error in the vertices is the first in the file, so it wins.
  const auto read_vertices = [&, first = next] {
    soup.vertices.reserve(static_cast<size_t>(nv));
    for (long long v = 0; v < nv; ++v) {
      const Line& line = lines[first + static_cast<size_t>(v)];
      Fields f(line.text);
      Eigen::Vector3d p;
      if (!f.number(p.x()) || !f.number(p.y()) || !f.number(p.z()))
        bad_line(name, line, "vertex " + std::to_string(v) + " needs three numbers");
      soup.vertices.push_back(p);
    }
  };
  const auto read_faces = [&, first = next + static_cast<size_t>(nv)] {
    soup.faces.reserve(static_cast<size_t>(nf));
    for (long long k = 0; k < nf; ++k) {
      const Line& line = lines[first + static_cast<size_t>(k)];
      Fields f(line.text);
      long long n = 0;
      if (!f.integer(n) || n < 0) bad_line(name, line, "face " + std::to_string(k) + " needs a corner count");
      std::vector<int> face;
      face.reserve(std::min(static_cast<size_t>(n), line.text.size()));  // a corner takes two characters at least
      for (long long c = 0; c < n; ++c) {
        long long id = 0;
        if (!f.integer(id))
          bad_line(name, line, "face " + std::to_string(k) + " announces " + std::to_string(n) +
                                   " corners but lists " + std::to_string(c));
        if (id < 0 || id >= nv)
          bad_line(name, line, "face " + std::to_string(k) + " uses vertex " + std::to_string(id) +
                                   ", but there are only " + std::to_string(nv) + " vertices");
        face.push_back(static_cast<int>(id));
      }
      soup.faces.push_back(std::move(face));
    }
  };
  std::exception_ptr vertex_error, face_error;
  tbb::parallel_invoke(
      [&] {
        try {
          read_vertices();
        } catch (...) {
          vertex_error = std::current_exception();
        }
      },
      [&] {
        try {
          read_faces();
        } catch (...) {
          face_error = std::current_exception();
        }
      });
  if (vertex_error) std::rethrow_exception(vertex_error);
  if (face_error) std::rethrow_exception(face_error);
  return soup;
}

// Wavefront OBJ: 'v' and 'f' lines (corners as i, i/t, i/t/n or i//n;
// negative indices count back from the last vertex); everything else is
// ignored.
PolygonSoup parse_obj_soup(const std::string& text, const std::string& name) {
  PolygonSoup soup;
  for (const Line& line : content_lines(text)) {
    Fields f(line.text);
    const std::string key = f.next();
    if (key == "v") {
      Eigen::Vector3d p;
      if (!f.number(p.x()) || !f.number(p.y()) || !f.number(p.z()))
        bad_line(name, line, "a vertex needs three numbers");
      soup.vertices.push_back(p);
    } else if (key == "f") {
      std::vector<int> face;
      const long long n = static_cast<long long>(soup.vertices.size());
      for (std::string corner = f.next(); !corner.empty(); corner = f.next()) {
        Fields index(corner.substr(0, corner.find('/')));
        long long id = 0;
        if (!index.integer(id)) bad_line(name, line, "face corner '" + corner + "' is not an index");
        if (id < 0) id += n + 1;
        if (id < 1 || id > n)
          bad_line(name, line, "face corner " + corner + " names no vertex (there are " +
                                   std::to_string(n) + " so far)");
        face.push_back(static_cast<int>(id - 1));
      }
      soup.faces.push_back(std::move(face));
    }
  }
  return soup;
}

// PLY, STL and the rest through OpenMesh, whose reader drops faces that
// would make an edge non-manifold (those then show up as holes).
PolygonSoup read_with_openmesh(const std::string& path) {
  OpenMesh::PolyMesh_ArrayKernelT<> om;
  OpenMesh::IO::Options opt;
  if (!OpenMesh::IO::read_mesh(om, path, opt))
    throw MeshError("cannot read mesh file '" + path + "' (OFF, OBJ, PLY and STL are supported)");
  PolygonSoup soup;
  for (auto v : om.vertices()) {
    const auto p = om.point(v);
    soup.vertices.emplace_back(p[0], p[1], p[2]);
  }
  for (auto f : om.faces()) {
    std::vector<int> ids;
    for (auto v : om.fv_range(f)) ids.push_back(v.idx());
    soup.faces.push_back(std::move(ids));
  }
  return soup;
}

// ------------------------------------------------------------------ repairs

// Exact duplicates among the vertices of open edges, mapped to the first of
// each set; other vertices map to themselves. Only open-edge vertices are
// joined: a closed surface that merely touches itself at a point keeps it.
std::vector<int> coincident_open_vertices(const std::vector<Eigen::Vector3d>& V,
                                          const std::vector<std::vector<int>>& faces) {
  std::vector<int> map(V.size());
  for (size_t v = 0; v < V.size(); ++v) map[v] = static_cast<int>(v);
  std::vector<int> open = open_edge_vertices(faces, static_cast<int>(V.size()));
  // NaN has no order: such vertices are refused by validation anyway.
  open.erase(std::remove_if(open.begin(), open.end(), [&](int v) { return !V[v].allFinite(); }),
             open.end());
  const auto key = [&](int v) { return std::make_tuple(V[v].x(), V[v].y(), V[v].z(), v); };
  std::sort(open.begin(), open.end(), [&](int a, int b) { return key(a) < key(b); });
  for (size_t i = 1; i < open.size(); ++i)
    if (V[open[i]] == V[open[i - 1]]) map[open[i]] = map[open[i - 1]];
  return map;
}

// The faces with `map` applied to their corners.
std::vector<std::vector<int>> remapped(std::vector<std::vector<int>> faces, const std::vector<int>& map) {
  for (auto& face : faces)
    for (int& v : face) v = map[v];
  return faces;
}

// Duplicates to join: those of coincident_open_vertices whose joining
// leaves a manifold vertex (two holes that touch at a point stay apart).
std::vector<int> welds(const std::vector<Eigen::Vector3d>& V,
                       const std::vector<std::vector<int>>& faces) {
  std::vector<int> map = coincident_open_vertices(V, faces);
  // Nothing to join (a closed mesh has no open edges): no fans to check.
  bool any = false;
  for (size_t v = 0; v < map.size() && !any; ++v) any = map[v] != static_cast<int>(v);
  if (!any) return map;
  std::vector<char> pinched(V.size(), 0);
  for (int v : nonmanifold_vertex_list(remapped(faces, map), static_cast<int>(V.size())))
    pinched[v] = 1;
  for (size_t v = 0; v < map.size(); ++v)
    if (pinched[map[v]]) map[v] = static_cast<int>(v);
  return map;
}

// Reverses faces so that neighbours agree; leaves them as they are where no
// such choice exists. Returns how many were reversed.
int orient_consistently(std::vector<std::vector<int>>& faces) {
  const std::vector<char> flip = faces_to_flip_for_orientation(faces);
  int flipped = 0;
  for (size_t f = 0; f < flip.size(); ++f)
    if (flip[f]) std::reverse(faces[f].begin(), faces[f].end()), ++flipped;
  return flipped;
}

// The corner from which a fan over `face` has the largest smallest triangle:
// a convex polygon with collinear corners then gets no zero-area triangle.
// Polygons of many corners fan from their first (quadratic cost).
size_t fan_apex(const std::vector<int>& face, const std::vector<Eigen::Vector3d>& V) {
  constexpr size_t kMaxSearched = 64;
  const size_t n = face.size();
  if (n == 3 || n > kMaxSearched) return 0;
  size_t best = 0;
  double best_area = -1.0;
  for (size_t a = 0; a < n; ++a) {
    double smallest = INFINITY;
    for (size_t k = 1; k + 1 < n; ++k) {
      const Eigen::Vector3d& p = V[face[a]];
      const Eigen::Vector3d& q = V[face[(a + k) % n]];
      const Eigen::Vector3d& r = V[face[(a + k + 1) % n]];
      smallest = std::min(smallest, (q - p).cross(r - p).norm());
    }
    if (smallest > best_area) best_area = smallest, best = a;
  }
  return best;
}

// Drops corners equal to the one before (cyclically); a zero-length edge
// adds nothing to the surface.
std::vector<int> without_repeated_corners(const std::vector<int>& face) {
  std::vector<int> out;
  out.reserve(face.size());
  for (size_t k = 0; k < face.size(); ++k)
    if (face[k] != face[(k + face.size() - 1) % face.size()]) out.push_back(face[k]);
  return out;
}

// The volume enclosed by a closed mesh; negative when its faces point inwards.
double enclosed_volume(const TriMesh& mesh) {
  double sum = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    sum += mesh.V.row(mesh.F(f, 0)).dot(mesh.V.row(mesh.F(f, 1)).cross(mesh.V.row(mesh.F(f, 2))));
  return sum / 6.0;
}

// A closed, connected, consistently oriented mesh whose faces point inwards.
bool faces_inwards(const TriMesh& mesh) {
  const TopologyReport t = analyze_edges(face_lists(mesh.F), static_cast<int>(mesh.V.rows()));
  return t.closed() && t.oriented() && t.components == 1 && enclosed_volume(mesh) < 0;
}

TriMesh repair(PolygonSoup soup, MeshRepairs* report) {
  MeshRepairs r;
  const std::vector<int> weld = welds(soup.vertices, soup.faces);
  for (size_t v = 0; v < weld.size(); ++v) r.welded_vertices += weld[v] != static_cast<int>(v);
  std::vector<std::vector<int>> polygons;
  for (const auto& face : remapped(std::move(soup.faces), weld)) {
    std::vector<int> corners = without_repeated_corners(face);
    if (corners.size() < 3) ++r.dropped_faces;
    else polygons.push_back(std::move(corners));
  }
  r.flipped_faces = orient_consistently(polygons);
  std::vector<Eigen::Vector3i> tris;
  std::vector<char> used(soup.vertices.size(), 0);
  for (const auto& face : polygons) {
    const size_t n = face.size(), a = fan_apex(face, soup.vertices);
    if (n > 3) ++r.triangulated_polygons;
    for (int v : face) used[v] = 1;
    for (size_t k = 1; k + 1 < n; ++k)
      tris.emplace_back(face[a], face[(a + k) % n], face[(a + k + 1) % n]);
  }
  std::vector<int> index(soup.vertices.size(), -1);
  TriMesh mesh;
  int kept = 0;
  for (size_t v = 0; v < used.size(); ++v)
    if (used[v]) index[v] = kept++;
  r.dropped_vertices = static_cast<int>(used.size()) - kept - r.welded_vertices;
  mesh.V.resize(kept, 3);
  for (size_t v = 0; v < used.size(); ++v)
    if (used[v]) mesh.V.row(index[v]) = soup.vertices[v];
  mesh.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(f), k) = index[tris[f][k]];
  if (faces_inwards(mesh)) {
    mesh.F.col(1).swap(mesh.F.col(2));
    r.turned_outwards = true;
  }
  if (report) *report = r;
  return mesh;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                    [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

TriMesh repaired_nonempty(PolygonSoup soup, const std::string& name, MeshRepairs* repairs) {
  if (soup.faces.empty()) throw MeshError("mesh file '" + name + "' holds no faces");
  TriMesh mesh = repair(std::move(soup), repairs);
  if (mesh.F.rows() == 0)
    throw MeshError("mesh file '" + name + "' holds no faces with three distinct corners");
  return mesh;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MeshError("cannot read mesh file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace

TriMesh parse_off(const std::string& text, const std::string& name, MeshRepairs* repairs) {
  return repaired_nonempty(parse_off_soup(text, name), name, repairs);
}

TriMesh read_mesh(const std::string& path, MeshRepairs* repairs) {
  if (ends_with(path, ".off")) return parse_off(file_text(path), path, repairs);
  if (ends_with(path, ".obj"))
    return repaired_nonempty(parse_obj_soup(file_text(path), path), path, repairs);
  return repaired_nonempty(read_with_openmesh(path), path, repairs);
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

namespace {

std::string point_text(const RowMatrix3d& V, int v) {
  std::ostringstream out;
  out.precision(6);
  out << "(" << V(v, 0) << ", " << V(v, 1) << ", " << V(v, 2) << ")";
  return out.str();
}

std::string face_text(const TriMesh& mesh, Eigen::Index f) {
  return "face " + std::to_string(f) + " (vertices " + std::to_string(mesh.F(f, 0)) + ", " +
         std::to_string(mesh.F(f, 1)) + ", " + std::to_string(mesh.F(f, 2)) + ")";
}

std::string edge_text(const RowMatrix3d& V, const std::array<int, 2>& e) {
  return "the edge between vertices " + std::to_string(e[0]) + " and " + std::to_string(e[1]) +
         " at " + point_text(V, e[0]);
}

// Faces whose corners are distinct but (nearly) collinear.
std::vector<Eigen::Index> zero_area_faces(const TriMesh& mesh) {
  const double diag = bounding_box_diagonal(mesh.V);
  std::vector<Eigen::Index> out;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                          c = mesh.V.row(mesh.F(f, 2));
    const bool distinct = mesh.F(f, 0) != mesh.F(f, 1) && mesh.F(f, 1) != mesh.F(f, 2) &&
                          mesh.F(f, 0) != mesh.F(f, 2);
    if (distinct && (b - a).cross(c - a).norm() <= 1e-14 * diag * diag) out.push_back(f);
  }
  return out;
}

// Each defect of the surface, in words naming one example.
std::vector<std::string> surface_problems(const TriMesh& mesh, const TopologyReport& t) {
  std::vector<std::string> problems;
  const int nv = static_cast<int>(mesh.V.rows());
  if (t.degenerate_faces > 0)
    problems.push_back(std::to_string(t.degenerate_faces) +
                       " degenerate faces that repeat a vertex, e.g. " +
                       face_text(mesh, t.first_degenerate_face));
  const std::vector<Eigen::Index> flat = zero_area_faces(mesh);
  if (!flat.empty())
    problems.push_back(std::to_string(flat.size()) + " degenerate (zero-area) faces, e.g. " +
                       face_text(mesh, flat[0]) + " near " + point_text(mesh.V, mesh.F(flat[0], 0)) +
                       " (dissolve them: Blender's Mesh > Clean Up > Degenerate Dissolve)");
  if (t.nonmanifold_edges > 0)
    problems.push_back(std::to_string(t.nonmanifold_edges) + " non-manifold edges, e.g. " +
                       edge_text(mesh.V, t.first_nonmanifold_edge) + " shared by " +
                       std::to_string(t.first_nonmanifold_edge_faces) + " faces");
  if (t.nonmanifold_vertices > 0)
    problems.push_back(std::to_string(t.nonmanifold_vertices) +
                       " non-manifold vertices where separate sheets touch, e.g. vertex " +
                       std::to_string(t.first_nonmanifold_vertex) + " at " +
                       point_text(mesh.V, t.first_nonmanifold_vertex));
  if (t.boundary_edges > 0) {
    std::string hole = "it is not closed: " + std::to_string(t.boundary_edges) +
                       " boundary edges around " + std::to_string(t.boundary_loops) +
                       " hole(s), e.g. " + edge_text(mesh.V, t.first_boundary_edge);
    std::vector<std::vector<int>> faces(mesh.F.rows());
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) faces[f] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    std::vector<Eigen::Vector3d> V(nv);
    for (int v = 0; v < nv; ++v) V[v] = mesh.V.row(v);
    const std::vector<int> weld = coincident_open_vertices(V, faces);
    int duplicates = 0;
    for (int v = 0; v < nv; ++v) duplicates += weld[v] != v;
    hole += duplicates > 0 ? "; " + std::to_string(duplicates) +
                                 " vertices there duplicate others (merge them: Mesh > Merge > By "
                                 "Distance)"
                           : " (fill the holes first)";
    problems.push_back(hole);
  }
  if (t.components > 1) {
    std::string sizes;
    for (size_t c = 0; c < t.component_faces.size() && c < 4; ++c)
      sizes += (c ? ", " : "") + std::to_string(t.component_faces[c]);
    if (t.component_faces.size() > 4) sizes += ", ...";
    problems.push_back(std::to_string(t.components) + " connected components (" + sizes +
                       " faces); join them or keep only one");
  }
  if (t.inconsistent_edges > 0)
    problems.push_back("it is not consistently oriented (" + std::to_string(t.inconsistent_edges) +
                       " flipped edges, e.g. " + edge_text(mesh.V, t.first_inconsistent_edge) +
                       "; recalculate normals)");
  if (t.num_vertices != nv)
    problems.push_back(std::to_string(nv - t.num_vertices) +
                       " unreferenced vertices that no face uses (delete loose geometry)");
  return problems;
}

}  // namespace

// Squared and cubed lengths of such coordinates stay finite in doubles.
constexpr double kMaxCoordinate = 1e100;

void validate_mesh_values(const TriMesh& mesh, const std::string& model) {
  const std::string who = "mesh '" + model + "'";
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) throw MeshError(who + " is empty");
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    if (!mesh.V.row(v).allFinite())
      throw MeshError(who + " has NaN or infinite vertex coordinates: vertex " + std::to_string(v) +
                      " is " + point_text(mesh.V, static_cast<int>(v)) + " (" +
                      std::to_string((!mesh.V.array().isFinite()).rowwise().any().count()) +
                      " such vertices)");
    if (mesh.V.row(v).cwiseAbs().maxCoeff() > kMaxCoordinate)
      throw MeshError(who + ": vertex " + std::to_string(v) + " at " +
                      point_text(mesh.V, static_cast<int>(v)) +
                      " is too far out (coordinates must stay within 1e100); scale the model");
  }
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) < 0 || mesh.F(f, k) >= mesh.V.rows())
        throw MeshError(who + " has face indices out of range: " + face_text(mesh, f) +
                        " but there are " + std::to_string(mesh.V.rows()) + " vertices");
}

int validate_mesh_topology(const TriMesh& mesh, const std::string& model) {
  const std::string who = "mesh '" + model + "'";
  const TopologyReport t = analyze_topology(mesh.F, static_cast<int>(mesh.V.rows()));
  std::vector<std::string> problems = surface_problems(mesh, t);
  if (problems.empty() && enclosed_volume(mesh) < 0)
    problems.push_back("its faces point inwards (flip the normals: Mesh > Normals > Recalculate "
                       "Outside)");
  if (!problems.empty()) {
    std::string msg = who + " cannot be used (PolyPipe needs one closed, oriented 2-manifold): ";
    for (size_t k = 0; k < problems.size(); ++k) msg += (k ? "; " : "") + problems[k];
    throw MeshError(msg);
  }
  return t.genus();
}

int validate_input_mesh(const TriMesh& mesh, const std::string& model) {
  validate_mesh_values(mesh, model);
  return validate_mesh_topology(mesh, model);
}

}  // namespace polypipe
