#include "relax.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include "grouped_by_key.h"
#include "polypipe/errors.h"
#include "quad_layout.h"

namespace polypipe::detail {

namespace {

using Vec2 = Eigen::Vector2d;
using Triangle2 = std::array<Vec2, 3>;

constexpr double kPi = 3.14159265358979323846;
// Rounding slack: a point this far outside a square is still in it (and is
// clamped onto it), an overlap this thin is no overlap.
constexpr double kSquareTolerance = 1e-12;
// Vertices a sweep looks ahead to fetch the data of their moves.
constexpr size_t kPrefetchAhead = 4;
// Smallest signed uv area a kept triangle may have: far below any real
// triangle, far above rounding noise of the rigid maps.
constexpr double kMinArea = 1e-15;

// ------------------------------------------------------- plane geometry --

Vec2 rotate_quarter(const Vec2& z, int turns) {
  switch (((turns % 4) + 4) % 4) {
    case 0: return z;
    case 1: return {-z.y(), z.x()};
    case 2: return -z;
    default: return {z.y(), -z.x()};
  }
}

double signed_area(const Triangle2& t) {
  return 0.5 * ((t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[2] - t[0]).x() * (t[1] - t[0]).y());
}

bool in_square(const Vec2& p) {
  return p.x() >= -kSquareTolerance && p.x() <= 1 + kSquareTolerance && p.y() >= -kSquareTolerance &&
         p.y() <= 1 + kSquareTolerance;
}

Vec2 clamp_to_square(const Vec2& p) { return p.cwiseMax(0.0).cwiseMin(1.0); }

// Whether the triangle and the unit square share more than boundary points
// (separating axes: the square's two, the triangle's three edge normals).
bool meets_square(const Triangle2& t) {
  for (int axis = 0; axis < 2; ++axis) {
    const double lo = std::min({t[0][axis], t[1][axis], t[2][axis]});
    const double hi = std::max({t[0][axis], t[1][axis], t[2][axis]});
    if (hi <= kSquareTolerance || lo >= 1 - kSquareTolerance) return false;
  }
  const double orientation = signed_area(t);
  if (orientation == 0) return true;  // flat: let the area check reject it
  const double sign = orientation > 0 ? 1.0 : -1.0;
  for (int e = 0; e < 3; ++e) {
    const Vec2 edge = t[(e + 1) % 3] - t[e];
    const Vec2 inward = sign * Vec2(-edge.y(), edge.x());
    double deepest = -1e300;
    for (int k = 0; k < 4; ++k) deepest = std::max(deepest, inward.dot(square_corner(k) - t[e]));
    if (deepest <= kSquareTolerance * edge.norm()) return false;
  }
  return true;
}

// d modulo m, in (-m/2, m/2]: the shorter way round a corner.
int wrap_offset(int d, int m) {
  int r = ((d % m) + m) % m;
  if (2 * r > m) r -= m;
  return r;
}

// Coordinates about corner k of a square: corner at 0, side k along +x,
// side k-1 (reversed) along +y, so the square lies in the first quadrant.
Vec2 to_corner_frame(int k, const Vec2& z) { return rotate_quarter(z - square_corner(k), -k); }
Vec2 from_corner_frame(int k, const Vec2& zeta) { return square_corner(k) + rotate_quarter(zeta, k); }

// A few distinct ints without allocation; `overflow` once it had to drop one.
struct SmallSet {
  std::array<int, 8> items{};
  int size = 0;
  bool overflow = false;
  bool contains(int x) const { return std::find(items.begin(), items.begin() + size, x) != items.begin() + size; }
  void insert(int x) {
    if (contains(x)) return;
    if (size == static_cast<int>(items.size())) overflow = true;
    else items[size++] = x;
  }
  const int* begin() const { return items.data(); }
  const int* end() const { return items.data() + size; }
};

// L2(T)^2 A3(T) of one triangle (Sander et al. 2001), uv corners p, b, c
// and 3D corners x, with its gradient and Hessian in p. With D twice the uv
// area, Ss D = alpha0 + t e and St D = beta0 - s e (e = x_c - x_b), so
//   E = A3 (|Ss D|^2 + |St D|^2) / (2 D^2),
// quadratic over linear squared: it grows without bound as the triangle
// flattens, which keeps a descent from collapsing it.
struct StretchTerm {
  double energy = 0;
  Vec2 gradient = Vec2::Zero();
  Eigen::Matrix2d hessian = Eigen::Matrix2d::Zero();
};

// The quantities of E that its value and its derivatives share.
struct StretchParts {
  Eigen::Vector3d e, alpha, beta;
  double Q = 0, D = 0;
};

// Always inlined: GCC otherwise keeps it out of line, a call returning eight
// doubles for each of the sweeps' millions of triangle evaluations.
[[gnu::always_inline]] inline StretchParts stretch_parts(const Triangle2& uv,
                                                         const std::array<Eigen::Vector3d, 3>& x) {
  const Vec2 &p = uv[0], &b = uv[1], &c = uv[2];
  StretchParts s;
  s.e = x[2] - x[1];
  s.alpha = x[0] * (b.y() - c.y()) + x[1] * c.y() - x[2] * b.y() + p.y() * s.e;
  s.beta = x[0] * (c.x() - b.x()) - x[1] * c.x() + x[2] * b.x() - p.x() * s.e;
  s.Q = s.alpha.squaredNorm() + s.beta.squaredNorm();
  s.D = (b - p).x() * (c - p).y() - (c - p).x() * (b - p).y();
  return s;
}

// E alone: all a line search compares.
double stretch_energy(const Triangle2& uv, const std::array<Eigen::Vector3d, 3>& x, double area3) {
  const StretchParts s = stretch_parts(uv, x);
  const double k = area3 / 2;
  return k * s.Q / (s.D * s.D);
}

StretchTerm stretch_term(const Triangle2& uv, const std::array<Eigen::Vector3d, 3>& x, double area3) {
  const StretchParts s = stretch_parts(uv, x);
  const Eigen::Vector3d& e = s.e;
  const double Q = s.Q, D = s.D;
  const Vec2 dQ(-2 * e.dot(s.beta), 2 * e.dot(s.alpha));
  const Vec2 dD(-(uv[2] - uv[1]).y(), (uv[2] - uv[1]).x());
  StretchTerm term;
  const double k = area3 / 2;
  term.energy = k * Q / (D * D);
  term.gradient = k * (dQ / (D * D) - 2 * Q * dD / (D * D * D));
  term.hessian = k * (2 * e.squaredNorm() * Eigen::Matrix2d::Identity() / (D * D) -
                      2 * (dQ * dD.transpose() + dD * dQ.transpose()) / (D * D * D) +
                      6 * Q * dD * dD.transpose() / (D * D * D * D));
  return term;
}

// f(i) for i in [0, n), in parallel: for loops whose iterations write only
// their own entries, so the result does not depend on the threads.
template <class Index, class F>
void for_each_index(Index n, const F& f) {
  tbb::parallel_for(tbb::blocked_range<Index>(0, n), [&](const tbb::blocked_range<Index>& r) {
    for (Index i = r.begin(); i < r.end(); ++i) f(i);
  });
}

// ---------------------------------------------------------- quad layout --

struct SideLink {
  int quad = -1;  // the quad on the other side of the edge
  int side = -1;  // which of its sides the edge is
};

// Corner k of a quad: one of the wedges around a poly-pipe vertex.
struct Sector {
  int quad = -1;
  int corner = -1;
};

struct Layout {
  std::vector<std::array<int, 4>> corners;     // #Q  poly-pipe vertex at each corner
  std::vector<std::array<SideLink, 4>> across;  // #Q  neighbour across each side
  // #P.V  wedges counter-clockwise around each poly-pipe vertex; empty where
  // they do not close up into one fan visiting each quad once (then no
  // polar chart is made there).
  std::vector<std::vector<Sector>> sectors;
  std::vector<int> valence;        // #P.V  quad corners at each poly-pipe vertex
  std::vector<int> layout_vertex;  // #V  poly-pipe vertex at each mesh vertex, or -1
  // #P.V  where sectors close up: the unit direction at angle i * 360/m
  // degrees of each wedge's first side in the polar chart (m wedges).
  std::vector<std::vector<Eigen::Vector2d>> wedge_starts;
};

std::vector<std::array<SideLink, 4>> link_sides(const SurfacePartition& partition) {
  const int num_quads = static_cast<int>(partition.quad_edges.rows());
  std::vector<std::vector<SideLink>> users(partition.edges.rows());
  for (int q = 0; q < num_quads; ++q)
    for (int k = 0; k < 4; ++k) users.at(partition.quad_edges(q, k)).push_back({q, k});
  std::vector<std::array<SideLink, 4>> across(num_quads);
  for (size_t e = 0; e < users.size(); ++e) {
    if (users[e].size() != 2)
      throw Error("relaxation: poly-pipe edge " + std::to_string(e) + " borders " +
                  std::to_string(users[e].size()) + " quad sides instead of two");
    const SideLink a = users[e][0], b = users[e][1];
    across[a.quad][a.side] = b;
    across[b.quad][b.side] = a;
  }
  return across;
}

// Every poly-pipe edge borders exactly two quad sides.
bool is_closed_layout(const SurfacePartition& partition) {
  std::vector<int> sides(partition.edges.rows(), 0);
  for (Eigen::Index q = 0; q < partition.quad_edges.rows(); ++q)
    for (int k = 0; k < 4; ++k) ++sides.at(partition.quad_edges(q, k));
  return std::all_of(sides.begin(), sides.end(), [](int n) { return n == 2; });
}

// The next wedge counter-clockwise around a corner is across the side that
// ends there (side k-1), where the neighbour's side starts at the corner.
std::vector<Sector> walk_sectors(const Layout& layout, int c, Sector start) {
  std::vector<Sector> fan;
  Sector s = start;
  do {
    if (fan.size() > static_cast<size_t>(layout.valence[c])) return {};
    for (const Sector& seen : fan)
      if (seen.quad == s.quad) return {};
    fan.push_back(s);
    const SideLink next = layout.across[s.quad][(s.corner + 3) % 4];
    s = {next.quad, next.side};
    if (layout.corners[s.quad][s.corner] != c) return {};
  } while (s.quad != start.quad || s.corner != start.corner);
  return static_cast<int>(fan.size()) == layout.valence[c] ? fan : std::vector<Sector>{};
}

Layout build_layout(const SurfacePartition& partition) {
  Layout layout;
  const int num_quads = static_cast<int>(partition.quad_edges.rows());
  const int num_layout_vertices = static_cast<int>(partition.corner_vertex.size());
  layout.corners.resize(num_quads);
  for (int q = 0; q < num_quads; ++q) layout.corners[q] = quad_corners(partition, q);
  layout.across = link_sides(partition);
  layout.valence.assign(num_layout_vertices, 0);
  std::vector<Sector> first(num_layout_vertices);
  for (int q = 0; q < num_quads; ++q)
    for (int k = 0; k < 4; ++k) {
      const int c = layout.corners[q][k];
      if (layout.valence[c]++ == 0) first[c] = {q, k};
    }
  layout.sectors.resize(num_layout_vertices);
  for (int c = 0; c < num_layout_vertices; ++c)
    if (layout.valence[c] > 0) layout.sectors[c] = walk_sectors(layout, c, first[c]);
  layout.layout_vertex.assign(partition.mesh.V.rows(), -1);
  for (int c = 0; c < num_layout_vertices; ++c) layout.layout_vertex.at(partition.corner_vertex[c]) = c;
  layout.wedge_starts.resize(num_layout_vertices);
  for (int c = 0; c < num_layout_vertices; ++c) {
    const double m = static_cast<double>(layout.sectors[c].size());
    for (size_t i = 0; i < layout.sectors[c].size(); ++i)
      layout.wedge_starts[c].emplace_back(std::cos(i * 2 * kPi / m), std::sin(i * 2 * kPi / m));
  }
  return layout;
}

int corner_index(const Layout& layout, int q, int c) {
  for (int k = 0; k < 4; ++k)
    if (layout.corners[q][k] == c) return k;
  return -1;
}

int sector_of(const Layout& layout, int c, int q) {
  const auto& fan = layout.sectors[c];
  for (size_t i = 0; i < fan.size(); ++i)
    if (fan[i].quad == q) return static_cast<int>(i);
  return -1;
}

// The one side of q across which r lies, or -1 (none, or several: then the
// transition would be ambiguous).
int side_towards(const Layout& layout, int q, int r) {
  int side = -1;
  for (int k = 0; k < 4; ++k)
    if (layout.across[q][k].quad == r) {
      if (side >= 0) return -1;
      side = k;
    }
  return side;
}

// Chart of q -> chart of the quad across side k: side k (corner k to k+1)
// meets the neighbour's side j run the other way, so q lands outside it.
Vec2 across_map(const Layout& layout, int q, int k, const Vec2& z) {
  const int j = layout.across[q][k].side;
  return square_corner(j + 1) + rotate_quarter(z - square_corner(k), j + 2 - k);
}

// Quads a and b both touch a corner of q whose valence is not 4: there the
// rigid side transitions do not compose consistently.
bool share_irregular_corner(const Layout& layout, int q, int a, int b) {
  for (int c : layout.corners[q])
    if (layout.valence[c] != 4 && corner_index(layout, a, c) >= 0 && corner_index(layout, b, c) >= 0)
      return true;
  return false;
}

// --------------------------------------------------------------- charts --

struct Placement {
  int home = -1;  // quad whose square holds the vertex; -1 for layout corners
  Vec2 uv = Vec2::Zero();
};

// Which squares a set of vertices lives in.
struct VertexSet {
  SmallSet homes;    // quads of the non-corner vertices
  SmallSet corners;  // poly-pipe vertices among them
  bool unplaced = false;
};

// A flat chart for a few vertices: kStar is q's square with its side
// neighbours laid out rigidly around it; kCorner the polar chart about a
// poly-pipe vertex, its m wedges opened or closed to fill 360 degrees.
struct Chart {
  enum class Kind { kNone, kStar, kCorner } kind = Kind::kNone;
  int quad = -1;
  int corner = -1;
};

// The irregular corners a set of vertices fits round (wrapping_corner),
// when there are several: the one they crowd depends on their positions.
struct FittingCorners {
  std::array<int, 4> corners{};
  int size = 0;
};

// A vertex seen from a poly-pipe corner: its wedge and its coordinates in
// that wedge's corner frame (sector -1: the corner itself).
struct CornerPoint {
  int sector = -1;
  Vec2 zeta = Vec2::Zero();
};

// A triangle of a vertex's 1-ring as the ring's moves see it. Fixed by the
// mesh, so made once per vertex.
struct RingFace {
  int t = -1;
  std::array<int, 3> at{};   // its corners as entries of the ring (0: the vertex), the vertex first
  std::array<int, 3> row{};  // the same entries in the order of row t of F
  double weight = 0;         // 3D area times energy weight
};

// A run of consecutive entries of an array.
template <class T>
struct Span {
  const T* first = nullptr;
  const T* last = nullptr;
  const T* begin() const { return first; }
  const T* end() const { return last; }
  size_t size() const { return static_cast<size_t>(last - first); }
  bool empty() const { return first == last; }
  const T& operator[](size_t i) const { return first[i]; }
};

using FaceIds = Span<int>;         // the triangles at one vertex (Relaxer::faces_at), in index order
using RingFaces = Span<RingFace>;  // the ring faces of one vertex, in vertex_faces_ order

// A triangle seen from a poly-pipe corner: its corners' wedges and corner
// frame coordinates, and the sum of their polar images (the direction of
// their centroid).
struct CornerView {
  std::array<CornerPoint, 3> points;
  Vec2 centroid = Vec2::Zero();
};

// Polar images (corner_point, then polar) already computed while one vertex
// is relaxed: its neighbours stay put meanwhile, and the vertex's own are
// forgotten whenever it is placed anew, so every image read here is the one
// polar() would compute now. Full: later images are just not kept.
class PolarMemo {
 public:
  struct Image {
    CornerPoint point;
    Vec2 polar = Vec2::Zero();
  };
  // `moving`: the vertex being relaxed, the only one whose images change.
  void clear(int moving) {
    size_ = 0;
    moving_ = moving;
  }
  int moving() const { return moving_; }
  void forget(int w) {
    int kept = 0;
    for (int i = 0; i < size_; ++i)
      if (entries_[i].w != w) entries_[kept++] = entries_[i];
    size_ = kept;
  }
  const Image* find(int c, int w) const {
    for (int i = 0; i < size_; ++i)
      if (entries_[i].w == w && entries_[i].c == c) return &entries_[i].image;
    return nullptr;
  }
  void add(int c, int w, const Image& image) {
    if (size_ < static_cast<int>(entries_.size())) entries_[size_++] = {w, c, image};
  }
  // f(c, image) for each image of w.
  template <class F>
  void for_each_of(int w, const F& f) const {
    for (int i = 0; i < size_; ++i)
      if (entries_[i].w == w) f(entries_[i].c, entries_[i].image);
  }

 private:
  struct Entry {
    int w = -1, c = -1;
    Image image;
  };
  std::array<Entry, 48> entries_;
  int size_ = 0;
  int moving_ = -1;
};

// A vertex's polar images about the corners its visits needed, at its
// current placement, for its neighbours' visits to read: written only while
// the vertex itself is relaxed (never while a neighbour is: they have other
// colours) and emptied whenever it moves. Full: later images are not kept.
class KnownImages {
 public:
  void clear() { size_ = 0; }
  const PolarMemo::Image* find(int c) const {
    for (int i = 0; i < size_; ++i)
      if (corners_[i] == c) return &images_[i];
    return nullptr;
  }
  void add(int c, const PolarMemo::Image& image) {
    if (find(c) || size_ == static_cast<int>(corners_.size())) return;
    corners_[size_] = c;
    images_[size_++] = image;
  }

 private:
  std::array<int, 3> corners_{};
  std::array<PolarMemo::Image, 3> images_{};
  int size_ = 0;
};

// One vertex's 1-ring while it is relaxed: the vertex and its neighbours
// and their positions in the ring's local chart.
struct Ring {
  std::vector<int> ids;        // the vertex, then neighbours_ order
  Chart chart;
  std::vector<Vec2> uv;        // per entry of ids, in chart
  std::vector<Eigen::Vector3d> x;  // per entry of ids, its 3D point
  const double* weights = nullptr;  // per entry of ids, its mean-value weight
  RingFaces faces;
  std::vector<double> energy;  // per face: its energy at the last evaluation
  PolarMemo memo;
};

class Relaxer {
 public:
  // The set-up that needs only the partition (the mesh's adjacency, 3D
  // areas, mean-value and energy weights, the per-triangle stores), so it
  // can run while the per-patch maps are made; place() then starts from them.
  Relaxer(const SurfacePartition& partition, const RelaxOptions& options);
  void place(const Parameterization& per_patch);

  // One Gauss-Seidel sweep over the free vertices; the largest move.
  double sweep(const RelaxOptions& options, RelaxStats& stats);
  Parameterization charts() const;

 private:
  void place_from_charts(const Parameterization& per_patch);
  void compute_mean_value_weights();
  void compute_energy_weights(int blend_rings);
  std::vector<std::vector<int>> colour_vertices() const;

  std::array<int, 3> triangle(int t) const;
  template <class Ids>
  VertexSet gather(const Ids& ids) const;

  bool star_fits(int q, const VertexSet& set) const;
  bool corner_fits(int c, const VertexSet& set, int q) const;
  int common_corner(const VertexSet& set, int q) const;
  template <class Ids>
  int wrapping_corner(const Ids& ids, const VertexSet& set, int q, FittingCorners* by_position = nullptr) const;
  template <class Ids>
  int most_crowded(const Ids& ids, const FittingCorners& fitting) const;
  template <class Ids>
  Chart choose_chart(const Ids& ids, const VertexSet& set, int preferred, FittingCorners* by_position = nullptr) const;

  std::optional<Vec2> star_position(int q, int w) const;
  std::optional<CornerPoint> corner_point(int c, int w) const;
  Vec2 polar(int c, const CornerPoint& point) const;
  std::optional<PolarMemo::Image> polar_image(int c, int w, PolarMemo* memo) const;
  std::optional<Placement> unpolar(int c, const Vec2& w) const;
  std::optional<Vec2> chart_position(const Chart& chart, int w, PolarMemo* memo = nullptr) const;
  std::optional<Placement> placement_at(const Chart& chart, const Vec2& p) const;

  std::optional<Triangle2> unfold(const std::array<int, 3>& tri, int q) const;
  std::optional<Triangle2> corner_unfold(const std::array<int, 3>& tri, int c, int q) const;
  std::optional<CornerView> corner_view(const std::array<int, 3>& tri, int c, PolarMemo* memo = nullptr) const;
  Triangle2 lay_out_in_wedge(int c, int iq, const std::array<CornerPoint, 3>& points, int offset) const;
  Triangle2 unfold_about(int c, int iq, const CornerView& view) const;
  int wedge_of(int c, const Vec2& z) const;
  bool included(const std::array<int, 3>& tri, int q, const Triangle2& uv) const;
  std::optional<Triangle2> representative_uv(const std::array<int, 3>& tri, const Chart& chart,
                                             PolarMemo* memo = nullptr) const;
  Chart triangle_chart(const std::array<int, 3>& tri, FittingCorners* by_position = nullptr) const;
  Chart face_chart(int t, const std::array<int, 3>& tri);
  template <class Ids>
  int shared_square(const Ids& ids) const;
  double triangle_energy(Ring& ring, const RingFace& face);
  double ring_energy(Ring& ring, bool reuse);

  struct RingSpan;
  bool build_ring(const RingSpan& span, Ring& ring) const;
  static Triangle2 local_triangle(const Ring& ring, const RingFace& face);
  void make_rings(const std::vector<std::vector<int>>& colours);
  static Vec2 stretch_step(const Ring& ring);
  Vec2 mean_value_step(const Ring& ring) const;
  double try_step(Ring& ring, const Vec2& step, double energy_before, const RelaxOptions& options,
                  RelaxStats& stats);
  double relax_vertex(const RingSpan& span, Ring& ring, const RelaxOptions& options, RelaxStats& stats);
  void publish_images(const Ring& ring);
  std::vector<int> nearby_quads(int q) const;
  FaceIds faces_at(size_t v) const {
    const int* values = vertex_faces_.values.data();
    return {values + vertex_faces_.start[v], values + vertex_faces_.start[v + 1]};
  }

  const SurfacePartition& partition_;
  Layout layout_;
  std::vector<Placement> place_;                                // #V
  std::vector<std::vector<std::pair<int, double>>> neighbours_;  // #V  (vertex, mean-value weight)
  // The triangles at each vertex, in index order (a triangle holding a vertex
  // twice is listed twice): grouped by a counting sort, not a vector per vertex.
  Grouped<int> vertex_faces_;
  std::vector<double> area_3d_;                                 // #F
  std::vector<double> energy_weight_;                           // #F
  // #F  triangle_energy at the current placements, NaN where not known yet:
  // a triangle's energy depends on its own corners only, so it stays valid
  // until one of them moves (and then the move's evaluation is stored).
  std::vector<double> face_energy_;
  std::vector<char> active_;  // #V  visited in the next sweep
  const bool keep_known_;  // RelaxOptions::keep_known
  std::vector<KnownImages> known_images_;  // #V
  // #F  triangle_chart of a triangle, with its corners' homes it was chosen
  // for: it depends on those alone (layout corners have none and stay put)
  // unless wrapping_corner scored corners by the vertices' positions (then
  // the corners it scored are kept, which depend on the homes alone).
  // Written like face_energy_, by one ring at a time.
  struct KnownChart {
    std::array<int, 3> homes{-2, -2, -2};  // -2: none chosen yet
    Chart chart;
    FittingCorners by_position;  // empty: chart is the choice
  };
  std::vector<KnownChart> known_charts_;
  // Each free vertex's ring as the sweeps read it, laid out colour by colour
  // in sweep order (a sweep then streams through memory rather than
  // hopping across the mesh, which is what its time went into):
  // ring_ids_ the vertex and its neighbours (neighbours_ order),
  // ring_weights_ their mean-value weights (0 for the vertex itself),
  // ring_faces_ its triangles (vertex_faces_ order).
  struct RingSpan {
    size_t ids = 0, faces = 0;     // first entries in ring_ids_ and ring_faces_
    int num_ids = 0, num_faces = 0;
  };
  // The free vertices' rings by colour (no two vertices of one colour are
  // neighbours), in sweep order: the sweep reads them in turn, not by
  // vertex id across the mesh. The vertex is the first of its ring's ids.
  std::vector<std::vector<RingSpan>> rings_by_colour_;
  std::vector<int> ring_ids_;
  std::vector<double> ring_weights_;
  std::vector<RingFace> ring_faces_;
  tbb::enumerable_thread_specific<Ring> rings_;  // scratch of relax_vertex
};

Relaxer::Relaxer(const SurfacePartition& partition, const RelaxOptions& options)
    : partition_(partition), layout_(build_layout(partition)), keep_known_(options.keep_known) {
  const auto& F = partition_.mesh.F;
  const auto num_vertices = static_cast<size_t>(partition_.mesh.V.rows());
  vertex_faces_ = grouped_by_key<int>(num_vertices, [&](auto&& emit) {
    for (Eigen::Index t = 0; t < F.rows(); ++t)
      for (int c = 0; c < 3; ++c) emit(F(t, c), static_cast<int>(t));
  });
  area_3d_.resize(F.rows());
  for_each_index(F.rows(), [&](Eigen::Index t) {
    area_3d_[t] = 0.5 * (partition_.mesh.V.row(F(t, 1)) - partition_.mesh.V.row(F(t, 0)))
                            .cross(partition_.mesh.V.row(F(t, 2)) - partition_.mesh.V.row(F(t, 0)))
                            .norm();
  });
  compute_mean_value_weights();
  compute_energy_weights(options.area_blend_rings);
  face_energy_.assign(F.rows(), std::numeric_limits<double>::quiet_NaN());
  known_images_.resize(num_vertices);
  known_charts_.resize(F.rows());
}

// The free vertices' colours and rings depend on which are placed.
void Relaxer::place(const Parameterization& per_patch) {
  if (per_patch.charts.size() != layout_.corners.size())
    throw Error("relaxation: " + std::to_string(per_patch.charts.size()) + " charts for " +
                std::to_string(layout_.corners.size()) + " quads");
  place_from_charts(per_patch);
  make_rings(colour_vertices());
}

// Triangle t's stretch counts with weight (mean patch area / area of its
// patch)^2 - the 3D metric scaled so every patch has the same area, as its
// square does - with log weights averaged over a few rings so the scale does
// not jump at the boundaries. Without blending (0 rings) every weight is 1.
void Relaxer::compute_energy_weights(int blend_rings) {
  const auto& F = partition_.mesh.F;
  energy_weight_.assign(F.rows(), 1.0);
  if (blend_rings <= 0) return;
  std::vector<double> patch_area(layout_.corners.size(), 0.0);
  for (Eigen::Index t = 0; t < F.rows(); ++t) patch_area.at(partition_.face_patch[t]) += area_3d_[t];
  double mean_area = 0;
  for (double a : patch_area) mean_area += a / patch_area.size();
  // Per vertex: mean log scale of its triangles, then Jacobi-smoothed.
  const auto num_vertices = static_cast<size_t>(partition_.mesh.V.rows());
  std::vector<double> log_scale(num_vertices, 0.0), next(num_vertices);
  for_each_index(num_vertices, [&](size_t v) {
    const FaceIds faces = faces_at(v);
    for (int t : faces) log_scale[v] += std::log(mean_area / patch_area[partition_.face_patch[t]]);
    if (!faces.empty()) log_scale[v] /= faces.size();
  });
  for (int round = 0; round < blend_rings; ++round) {
    for_each_index(num_vertices, [&](size_t v) {
      double sum = log_scale[v];
      for (const auto& [w, weight] : neighbours_[v]) sum += log_scale[w];
      next[v] = sum / (1 + neighbours_[v].size());
    });
    log_scale.swap(next);
  }
  for_each_index(F.rows(), [&](Eigen::Index t) {
    energy_weight_[t] = std::exp(2 * (log_scale[F(t, 0)] + log_scale[F(t, 1)] + log_scale[F(t, 2)]) / 3);
  });
}

// Every vertex starts where phase 1 put it: in the first square that holds it.
void Relaxer::place_from_charts(const Parameterization& per_patch) {
  place_.assign(partition_.mesh.V.rows(), Placement{});
  for (size_t q = 0; q < per_patch.charts.size(); ++q) {
    const PatchChart& chart = per_patch.charts[q];
    for (Eigen::Index r = 0; r < chart.F.rows(); ++r)
      for (int c = 0; c < 3; ++c) {
        const int v = chart.F(r, c);
        const Vec2 uv(chart.UV(r, 2 * c), chart.UV(r, 2 * c + 1));
        if (layout_.layout_vertex[v] >= 0 || place_[v].home >= 0 || !in_square(uv)) continue;
        place_[v] = {static_cast<int>(q), clamp_to_square(uv)};
      }
  }
}

// Floater's mean-value weights from the 3D angles: positive, so the target
// of every move is a convex combination of the neighbours.
// Each vertex's from its triangles in index order (vertex_faces_), in
// parallel over the vertices.
void Relaxer::compute_mean_value_weights() {
  const auto& V = partition_.mesh.V;
  const auto& F = partition_.mesh.F;
  neighbours_.assign(V.rows(), {});
  for_each_index(V.rows(), [&](Eigen::Index i) {
    auto& n = neighbours_[i];
    const auto add = [&n](int j, double w) {
      for (auto& [m, weight] : n)
        if (m == j) {
          weight += w;
          return;
        }
      n.emplace_back(j, w);
    };
    const FaceIds faces = faces_at(i);
    for (size_t f = 0; f < faces.size(); ++f) {
      const int t = faces[f];
      if (f > 0 && faces[f - 1] == t) continue;  // a triangle listed twice (i twice in it): done
      for (int c = 0; c < 3; ++c) {
        if (F(t, c) != i) continue;
        const int j = F(t, (c + 1) % 3), k = F(t, (c + 2) % 3);
        const Eigen::Vector3d xi = V.row(i), xj = V.row(j), xk = V.row(k);
        const double half_tangent = half_angle_tangent(xi, xj, xk);
        add(j, half_tangent / std::max((xj - xi).norm(), 1e-300));
        add(k, half_tangent / std::max((xk - xi).norm(), 1e-300));
      }
    }
  });
}

std::array<int, 3> Relaxer::triangle(int t) const {
  return {partition_.mesh.F(t, 0), partition_.mesh.F(t, 1), partition_.mesh.F(t, 2)};
}

template <class Ids>
VertexSet Relaxer::gather(const Ids& ids) const {
  VertexSet set;
  for (int w : ids) {
    if (layout_.layout_vertex[w] >= 0) set.corners.insert(layout_.layout_vertex[w]);
    else if (place_[w].home < 0) set.unplaced = true;
    else set.homes.insert(place_[w].home);
  }
  return set;
}

// q's square with its side neighbours around it is one consistent flat
// chart unless two of those neighbours meet at an irregular corner of q.
bool Relaxer::star_fits(int q, const VertexSet& set) const {
  for (int h : set.homes)
    if (h != q && side_towards(layout_, q, h) < 0) return false;
  for (int a : set.homes)
    for (int b : set.homes)
      if (a < b && a != q && b != q && share_irregular_corner(layout_, q, a, b)) return false;
  for (int c : set.corners) {
    bool found = corner_index(layout_, q, c) >= 0;
    for (int k = 0; k < 4 && !found; ++k) found = corner_index(layout_, layout_.across[q][k].quad, c) >= 0;
    if (!found) return false;
  }
  return true;
}

// All homes (and q, if >= 0) are wedges of corner c, and every other
// poly-pipe vertex in the set is a corner of one of those wedges.
bool Relaxer::corner_fits(int c, const VertexSet& set, int q) const {
  if (layout_.sectors[c].empty()) return false;
  if (q >= 0 && sector_of(layout_, c, q) < 0) return false;
  for (int h : set.homes)
    if (sector_of(layout_, c, h) < 0) return false;
  for (int other : set.corners) {
    if (other == c) continue;
    bool found = false;
    for (const Sector& s : layout_.sectors[c]) found = found || corner_index(layout_, s.quad, other) >= 0;
    if (!found) return false;
  }
  return true;
}

int Relaxer::common_corner(const VertexSet& set, int q) const {
  const int base = q >= 0 ? q : (set.homes.size > 0 ? set.homes.items[0] : -1);
  if (base < 0) return -1;
  for (int c : layout_.corners[base])
    if (corner_fits(c, set, q)) return c;
  return -1;
}

// The corner of valence other than 4 that all the vertices' squares (and q,
// if >= 0; at least two squares) are wedges of, the one they crowd, or -1.
// Two wedges of such a corner can hold between them a triangle lying in a
// third (its vertices on that wedge's sides): only the corner's chart shows
// it whole, the rigid star would tear it. Where several fit, the choice is
// by position, and they go into *by_position if that is given.
template <class Ids>
int Relaxer::wrapping_corner(const Ids& ids, const VertexSet& set, int q, FittingCorners* by_position) const {
  SmallSet squares = set.homes;
  if (q >= 0) squares.insert(q);
  if (squares.size < 2) return -1;
  FittingCorners fitting;
  for (int c : layout_.corners[squares.items[0]])
    if (layout_.valence[c] != 4 && corner_fits(c, set, q)) fitting.corners[fitting.size++] = c;
  if (fitting.size == 1) return fitting.corners[0];  // nothing to choose: skip the scores' square roots
  if (by_position && fitting.size > 1) *by_position = fitting;
  return most_crowded(ids, fitting);
}

// Of the fitting corners, the one the vertices crowd: one of them is that
// corner (a set holding the corner is round it), else their distances to it
// in their squares sum least; -1 if none fits.
template <class Ids>
int Relaxer::most_crowded(const Ids& ids, const FittingCorners& fitting) const {
  int best = -1;
  double best_score = std::numeric_limits<double>::infinity();
  for (int i = 0; i < fitting.size; ++i) {
    const int c = fitting.corners[i];
    const bool holds = std::any_of(ids.begin(), ids.end(), [&](int w) { return layout_.layout_vertex[w] == c; });
    double score = holds ? -1.0 : 0.0;
    if (score == 0)
      for (int w : ids)
        if (layout_.layout_vertex[w] < 0)
          score += (place_[w].uv - square_corner(corner_index(layout_, place_[w].home, c))).norm();
    if (score < best_score) {
      best_score = score;
      best = c;
    }
  }
  return best;
}

// The polar chart where the set wraps round an irregular corner, else the
// plain (rigid) star of the preferred square or of another square nearby,
// else the chart of a valence-4 corner they all touch.
template <class Ids>
Chart Relaxer::choose_chart(const Ids& ids, const VertexSet& set, int preferred, FittingCorners* by_position) const {
  if (set.unplaced || set.homes.overflow || set.corners.overflow || preferred < 0) return {};
  const int wrapped = wrapping_corner(ids, set, -1, by_position);
  if (wrapped >= 0) return {Chart::Kind::kCorner, -1, wrapped};
  SmallSet bases;
  bases.insert(preferred);
  for (int h : set.homes) bases.insert(h);
  for (int k = 0; k < 4; ++k) bases.insert(layout_.across[preferred][k].quad);
  for (int q : bases)
    if (star_fits(q, set)) return {Chart::Kind::kStar, q, -1};
  const int c = common_corner(set, -1);
  if (c >= 0) return {Chart::Kind::kCorner, -1, c};
  return {};
}

std::optional<Vec2> Relaxer::star_position(int q, int w) const {
  const int c = layout_.layout_vertex[w];
  if (c >= 0) {
    const int k = corner_index(layout_, q, c);
    if (k >= 0) return square_corner(k);
    for (int side = 0; side < 4; ++side) {
      const SideLink& n = layout_.across[q][side];
      const int kn = corner_index(layout_, n.quad, c);
      if (kn >= 0) return across_map(layout_, n.quad, n.side, square_corner(kn));
    }
    return std::nullopt;
  }
  const Placement& p = place_[w];
  if (p.home == q) return p.uv;
  const int side = side_towards(layout_, q, p.home);
  if (side < 0) return std::nullopt;
  return across_map(layout_, p.home, layout_.across[q][side].side, p.uv);
}

std::optional<CornerPoint> Relaxer::corner_point(int c, int w) const {
  const auto& fan = layout_.sectors[c];
  const int other = layout_.layout_vertex[w];
  if (other == c) return CornerPoint{};
  if (other >= 0) {
    for (size_t i = 0; i < fan.size(); ++i) {
      const int k = corner_index(layout_, fan[i].quad, other);
      if (k >= 0) return CornerPoint{static_cast<int>(i), to_corner_frame(fan[i].corner, square_corner(k))};
    }
    return std::nullopt;
  }
  const int i = sector_of(layout_, c, place_[w].home);
  if (i < 0) return std::nullopt;
  return CornerPoint{i, to_corner_frame(fan[i].corner, place_[w].uv)};
}

// Wedge i (90 degrees in its square) becomes [i, i+1) * 360/m degrees.
Vec2 Relaxer::polar(int c, const CornerPoint& point) const {
  if (point.sector < 0) return Vec2::Zero();
  const double m = static_cast<double>(layout_.sectors[c].size());
  const double radius = std::pow(point.zeta.norm(), 4.0 / m);
  const double angle = (point.sector * 2 * kPi + 4 * std::atan2(point.zeta.y(), point.zeta.x())) / m;
  return radius * Vec2(std::cos(angle), std::sin(angle));
}

std::optional<Placement> Relaxer::unpolar(int c, const Vec2& w) const {
  const auto& fan = layout_.sectors[c];
  const int m = static_cast<int>(fan.size());
  double angle = std::atan2(w.y(), w.x());
  if (angle < 0) angle += 2 * kPi;
  const int i = std::clamp(static_cast<int>(std::floor(angle * m / (2 * kPi))), 0, m - 1);
  const double local = (angle - i * 2 * kPi / m) * m / 4;
  const double radius = std::pow(w.norm(), m / 4.0);
  const Vec2 z = from_corner_frame(fan[i].corner, radius * Vec2(std::cos(local), std::sin(local)));
  if (!in_square(z)) return std::nullopt;
  return Placement{fan[i].quad, clamp_to_square(z)};
}

// corner_point and polar of w about c, from the memo when it has them.
std::optional<PolarMemo::Image> Relaxer::polar_image(int c, int w, PolarMemo* memo) const {
  if (memo) {  // a neighbour's kept images first: a few entries, the memo's are many
    if (keep_known_ && w != memo->moving())
      if (const PolarMemo::Image* known = known_images_[w].find(c)) return *known;
    if (const PolarMemo::Image* known = memo->find(c, w)) return *known;
  }
  const auto point = corner_point(c, w);
  if (!point) return std::nullopt;
  const PolarMemo::Image image{*point, polar(c, *point)};
  if (memo) memo->add(c, w, image);
  return image;
}

std::optional<Vec2> Relaxer::chart_position(const Chart& chart, int w, PolarMemo* memo) const {
  if (chart.kind == Chart::Kind::kStar) return star_position(chart.quad, w);
  const auto image = polar_image(chart.corner, w, memo);
  if (!image) return std::nullopt;
  return image->polar;
}

// Where a chart point lives: the square it falls in (re-homing the vertex
// when that is not its old square), or nothing outside the chart's squares.
std::optional<Placement> Relaxer::placement_at(const Chart& chart, const Vec2& p) const {
  if (chart.kind == Chart::Kind::kCorner) return unpolar(chart.corner, p);
  const int q = chart.quad;
  if (in_square(p)) return Placement{q, clamp_to_square(p)};
  for (int k = 0; k < 4; ++k) {
    const Vec2 z = across_map(layout_, q, k, p);
    if (in_square(z)) return Placement{layout_.across[q][k].quad, clamp_to_square(z)};
  }
  return std::nullopt;
}

// A triangle in q's chart. Near an irregular corner each triangle is laid
// out around the wedge holding its polar centroid, so it stays whole; only
// far from q, opposite it, do neighbouring triangles disagree (where the m
// wedges cannot all fit in 360 degrees of q's chart).
std::optional<Triangle2> Relaxer::unfold(const std::array<int, 3>& tri, int q) const {
  const VertexSet set = gather(tri);
  if (set.unplaced || set.homes.overflow || set.corners.overflow) return std::nullopt;
  const int wrapped = wrapping_corner(tri, set, q);
  if (wrapped >= 0) return corner_unfold(tri, wrapped, q);
  if (star_fits(q, set)) {
    Triangle2 uv;
    for (int c = 0; c < 3; ++c) {
      const auto p = star_position(q, tri[c]);
      if (!p) return std::nullopt;
      uv[c] = *p;
    }
    return uv;
  }
  const int c = common_corner(set, q);
  if (c < 0) return std::nullopt;
  return corner_unfold(tri, c, q);
}

std::optional<Triangle2> Relaxer::corner_unfold(const std::array<int, 3>& tri, int c, int q) const {
  const auto view = corner_view(tri, c);
  if (!view) return std::nullopt;
  return unfold_about(c, sector_of(layout_, c, q), *view);
}

std::optional<CornerView> Relaxer::corner_view(const std::array<int, 3>& tri, int c, PolarMemo* memo) const {
  CornerView view;
  Vec2 centroid = Vec2::Zero();
  for (int k = 0; k < 3; ++k) {
    const auto image = polar_image(c, tri[k], memo);
    if (!image) return std::nullopt;
    view.points[k] = image->point;
    centroid += image->polar;
  }
  view.centroid = centroid;
  return view;
}

// The triangle laid out in wedge iq's square, each corner rotated by the
// wedges between its own and the reference wedge, `offset` wedges from iq.
Triangle2 Relaxer::lay_out_in_wedge(int c, int iq, const std::array<CornerPoint, 3>& points, int offset) const {
  const auto& fan = layout_.sectors[c];
  const int m = static_cast<int>(fan.size());
  const int reference = ((iq + offset) % m + m) % m;
  Triangle2 uv;
  for (int k = 0; k < 3; ++k) {
    const int turns = points[k].sector < 0 ? 0 : offset + wrap_offset(points[k].sector - reference, m);
    uv[k] = from_corner_frame(fan[iq].corner, rotate_quarter(points[k].zeta, turns));
  }
  return uv;
}

// The triangle laid out in wedge iq's square about the wedge holding its
// polar centroid.
Triangle2 Relaxer::unfold_about(int c, int iq, const CornerView& view) const {
  const double sector_angle = 2 * kPi / static_cast<double>(layout_.sectors[c].size());
  double psi = std::atan2(view.centroid.y(), view.centroid.x()) - (iq + 0.5) * sector_angle;
  psi = std::remainder(psi, 2 * kPi);
  return lay_out_in_wedge(c, iq, view.points, static_cast<int>(std::lround(psi / sector_angle)));
}

// The wedge of corner c whose polar sector holds direction z (0 for z = 0),
// by the sides' directions rather than atan2 where each wedge is under 180
// degrees (m >= 3).
int Relaxer::wedge_of(int c, const Vec2& z) const {
  const auto& starts = layout_.wedge_starts[c];
  const int m = static_cast<int>(starts.size());
  if (m < 3) {
    double angle = std::atan2(z.y(), z.x());
    if (angle < 0) angle += 2 * kPi;
    return std::clamp(static_cast<int>(std::floor(angle * m / (2 * kPi))), 0, std::max(m - 1, 0));
  }
  const auto left_of = [&z](const Vec2& side) { return side.x() * z.y() - side.y() * z.x(); };
  for (int i = 0; i < m; ++i)
    if (left_of(starts[i]) >= 0 && left_of(starts[(i + 1) % m]) < 0) return i;
  return 0;
}

bool Relaxer::included(const std::array<int, 3>& tri, int q, const Triangle2& uv) const {
  for (int w : tri)
    if (layout_.layout_vertex[w] < 0 && place_[w].home == q) return true;
  return meets_square(uv);
}

// The triangle's uv in the one chart that represents it: where its squares
// fit in one rigid chart, that chart (every output chart shows a rigid copy);
// round an irregular corner, the wedge holding its polar centroid (where the
// output's home chart shows it).
std::optional<Triangle2> Relaxer::representative_uv(const std::array<int, 3>& tri, const Chart& chart,
                                                    PolarMemo* memo) const {
  if (chart.kind == Chart::Kind::kNone) return std::nullopt;
  if (chart.kind == Chart::Kind::kStar || layout_.valence[chart.corner] == 4) {
    Triangle2 uv;
    for (int c = 0; c < 3; ++c) {
      const auto p = chart_position(chart, tri[c], memo);
      if (!p) return std::nullopt;
      uv[c] = *p;
    }
    return uv;
  }
  const auto view = corner_view(tri, chart.corner, memo);
  if (!view) return std::nullopt;
  // wedge i is quad fan[i]; the centroid lies in it, so it is its own reference
  return lay_out_in_wedge(chart.corner, wedge_of(chart.corner, view->centroid), view->points, 0);
}

Chart Relaxer::triangle_chart(const std::array<int, 3>& tri, FittingCorners* by_position) const {
  const VertexSet set = gather(tri);
  if (set.homes.size == 0) return {};
  return choose_chart(tri, set, set.homes.items[0], by_position);
}

// triangle_chart of triangle t (corners tri), from known_charts_ when its
// corners' homes are the ones it was chosen for: the chart itself, or the
// corners it is chosen from by the positions. (The homes are compared one by
// one: as arrays GCC compared them with a call to memcmp.)
Chart Relaxer::face_chart(int t, const std::array<int, 3>& tri) {
  if (!keep_known_) return triangle_chart(tri);
  const std::array<int, 3> homes{place_[tri[0]].home, place_[tri[1]].home, place_[tri[2]].home};
  KnownChart& known = known_charts_[t];
  if (known.homes[0] == homes[0] && known.homes[1] == homes[1] && known.homes[2] == homes[2]) {
    if (known.by_position.size == 0) return known.chart;
    return {Chart::Kind::kCorner, -1, most_crowded(tri, known.by_position)};
  }
  FittingCorners by_position;
  const Chart chart = triangle_chart(tri, &by_position);
  known = {homes, chart, by_position};
  return chart;
}

// L2(T)^2 A3(T) of triangle t where it is represented (what the output's
// stretch sums); infinite when it is flat or flipped there. Every output
// chart shows a rigid copy of that representative (round an irregular
// corner too: each is laid out about the wedge of its centroid), so this
// one test keeps the triangle unflipped everywhere.
// Of a triangle of the ring: its corners and 3D points are taken from the
// ring, in the triangle's own order (row of F), not from the mesh.
double Relaxer::triangle_energy(Ring& ring, const RingFace& face) {
  const std::array<int, 3> tri{ring.ids[face.row[0]], ring.ids[face.row[1]], ring.ids[face.row[2]]};
  const std::array<Eigen::Vector3d, 3> x{ring.x[face.row[0]], ring.x[face.row[1]], ring.x[face.row[2]]};
  const int q = shared_square(tri);
  const auto uv = q >= 0 ? Triangle2{place_[tri[0]].uv, place_[tri[1]].uv, place_[tri[2]].uv}
                         : representative_uv(tri, face_chart(face.t, tri), &ring.memo);
  if (!uv || !(signed_area(*uv) > kMinArea)) return std::numeric_limits<double>::infinity();
  return stretch_energy(*uv, x, face.weight);
}

// The square every vertex of ids is homed in, or -1 (several, or a layout
// corner among them, which has no home): in that square's own chart the
// positions are the placements, and every chart choice above picks it.
template <class Ids>
int Relaxer::shared_square(const Ids& ids) const {
  const int q = place_[ids[0]].home;
  for (int w : ids)
    if (place_[w].home != q) return -1;
  return q;
}

// The stretch of the ring's triangles (each into ring.energy), infinite if
// one is flipped in the local chart (which keeps the vertex inside the
// kernel of its ring there) or where it is represented. With `reuse`, known
// energies are taken from face_energy_ and new ones stored there (the
// placements are the current ones); trial positions are evaluated afresh.
double Relaxer::ring_energy(Ring& ring, bool reuse) {
  double sum = 0;
  for (size_t i = 0; i < ring.faces.size(); ++i) {
    const RingFace& face = ring.faces[i];
    if (!(signed_area(local_triangle(ring, face)) > kMinArea)) return std::numeric_limits<double>::infinity();
    double& known = face_energy_[face.t];
    ring.energy[i] = reuse && !std::isnan(known) ? known : triangle_energy(ring, face);
    if (reuse) known = ring.energy[i];
    sum += ring.energy[i];
  }
  return sum;
}

// A triangle of the ring in the local chart, the vertex first.
Triangle2 Relaxer::local_triangle(const Ring& ring, const RingFace& face) {
  return {ring.uv[face.at[0]], ring.uv[face.at[1]], ring.uv[face.at[2]]};
}

// A Newton step on the 1-ring's stretch in the local chart (a gradient
// step where the Hessian is not positive definite), no longer than half
// the ring's mean edge so one step cannot leap across the ring.
Vec2 Relaxer::stretch_step(const Ring& ring) {
  Vec2 gradient = Vec2::Zero();
  Eigen::Matrix2d hessian = Eigen::Matrix2d::Zero();
  for (const RingFace& face : ring.faces) {
    const std::array<Eigen::Vector3d, 3> x{ring.x[face.at[0]], ring.x[face.at[1]], ring.x[face.at[2]]};
    const StretchTerm term = stretch_term(local_triangle(ring, face), x, face.weight);
    gradient += term.gradient;
    hessian += term.hessian;
  }
  Vec2 step = -gradient;
  if (hessian.determinant() > 0 && hessian.trace() > 0) step = -hessian.inverse() * gradient;
  else if (hessian.norm() > 0) step = -gradient / hessian.norm();
  double reach = 0;
  for (size_t i = 1; i < ring.ids.size(); ++i) reach += (ring.uv[i] - ring.uv[0]).norm();
  reach *= 0.5 / std::max<size_t>(1, ring.ids.size() - 1);
  if (step.norm() > reach) step *= reach / step.norm();
  return step.allFinite() ? step : Vec2::Zero();
}

// Towards the mean-value average of the neighbours (a convex combination).
Vec2 Relaxer::mean_value_step(const Ring& ring) const {
  const double* weights = ring.weights;
  Vec2 sum = Vec2::Zero();
  double total = 0.0;
  for (size_t i = 1; i < ring.ids.size(); ++i) {
    sum += weights[i] * ring.uv[i];
    total += weights[i];
  }
  return total > 0 ? Vec2(sum / total - ring.uv[0]) : Vec2::Zero();
}

// Tries start + step, halving it, until the vertex lands in a square,
// nothing flips and the 1-ring's stretch goes down. Returns the distance
// moved (0: v is back where it was).
double Relaxer::try_step(Ring& ring, const Vec2& step, double energy_before, const RelaxOptions& options,
                         RelaxStats& stats) {
  if (!(step.norm() > options.tolerance)) return 0.0;  // converged here
  const int v = ring.ids[0];
  const Placement old = place_[v];
  const Vec2 start = ring.uv[0];
  double scale = 1.0;
  for (int attempt = 0; attempt <= options.max_halvings; ++attempt, scale *= 0.5) {
    const auto placement = placement_at(ring.chart, start + scale * step);
    if (!placement) continue;
    place_[v] = *placement;
    ring.memo.forget(v);
    ring.uv[0] = start + scale * step;
    if (ring_energy(ring, false) < energy_before) {
      for (size_t i = 0; i < ring.faces.size(); ++i) face_energy_[ring.faces[i].t] = ring.energy[i];
      ++stats.moves;
      if (placement->home != old.home) ++stats.rehomed;
      return scale * step.norm();
    }
  }
  place_[v] = old;
  ring.memo.forget(v);
  ring.uv[0] = start;
  return 0.0;
}

// One local step for span's vertex v: lower the stretch of its 1-ring
// (Sander et al. 2001, as Praun et al. 2001 do across patches), falling back
// on the mean-value average; both only ever lower it, so the sweeps cannot
// undo bijectivity or raise the total stretch.
double Relaxer::relax_vertex(const RingSpan& span, Ring& ring, const RelaxOptions& options, RelaxStats& stats) {
  if (!build_ring(span, ring)) return 0.0;
  const int v = ring.ids[0];
  const double energy = ring_energy(ring, true);
  publish_images(ring);  // those of the placement v has now
  if (!std::isfinite(energy)) return 0.0;
  double moved = try_step(ring, stretch_step(ring), energy, options, stats);
  if (moved == 0.0) moved = try_step(ring, mean_value_step(ring), energy, options, stats);
  if (moved == 0.0) ++stats.rejected;
  else {
    known_images_[v].clear();
    publish_images(ring);  // those of the new placement
  }
  return moved;
}

// The ring's own vertex's images in the memo (all at its current placement)
// into known_images_.
void Relaxer::publish_images(const Ring& ring) {
  KnownImages& known = known_images_[ring.ids[0]];
  ring.memo.for_each_of(ring.ids[0], [&known](int c, const PolarMemo::Image& image) { known.add(c, image); });
}

// The ring of span's vertex in its local chart; false where no chart holds it all.
bool Relaxer::build_ring(const RingSpan& span, Ring& ring) const {
  const int v = ring_ids_[span.ids];
  ring.ids.assign(ring_ids_.begin() + span.ids, ring_ids_.begin() + span.ids + span.num_ids);
  ring.memo.clear(v);  // the neighbours may have moved since the memo was filled
  const int q = shared_square(ring.ids);
  ring.chart = q >= 0 ? Chart{Chart::Kind::kStar, q, -1}
                       : choose_chart(ring.ids, gather(ring.ids), place_[v].home);
  if (ring.chart.kind == Chart::Kind::kNone) return false;
  ring.uv.resize(ring.ids.size());
  for (size_t i = 0; i < ring.ids.size(); ++i) {
    const auto p = q >= 0 ? std::optional<Vec2>(place_[ring.ids[i]].uv)
                          : chart_position(ring.chart, ring.ids[i], &ring.memo);
    if (!p) return false;
    ring.uv[i] = *p;
  }
  ring.x.resize(ring.ids.size());
  for (size_t i = 0; i < ring.ids.size(); ++i) ring.x[i] = partition_.mesh.V.row(ring.ids[i]).transpose();
  ring.weights = ring_weights_.data() + span.ids;
  ring.faces = {ring_faces_.data() + span.faces, ring_faces_.data() + span.faces + span.num_faces};
  ring.energy.resize(ring.faces.size());
  return true;
}

// Spans colour by colour in sweep order, then each vertex's entries (in
// parallel: every vertex writes only its own).
void Relaxer::make_rings(const std::vector<std::vector<int>>& colours) {
  const auto& F = partition_.mesh.F;
  std::vector<int> order;  // the vertex of each span, in sweep order
  std::vector<RingSpan> spans;
  size_t num_ids = 0, num_faces = 0;
  for (const std::vector<int>& colour : colours)
    for (int v : colour) {
      order.push_back(v);
      spans.push_back({num_ids, num_faces, static_cast<int>(1 + neighbours_[v].size()),
                       static_cast<int>(faces_at(v).size())});
      num_ids += spans.back().num_ids;
      num_faces += spans.back().num_faces;
    }
  ring_ids_.resize(num_ids);
  ring_weights_.resize(num_ids);
  ring_faces_.resize(num_faces);
  for_each_index(order.size(), [&](size_t i) {
    const int v = order[i];
    const RingSpan& span = spans[i];
    const auto& n = neighbours_[v];
    ring_ids_[span.ids] = v;
    ring_weights_[span.ids] = 0.0;
    for (size_t i = 0; i < n.size(); ++i) {
      ring_ids_[span.ids + 1 + i] = n[i].first;
      ring_weights_[span.ids + 1 + i] = n[i].second;
    }
    RingFace* face = ring_faces_.data() + span.faces;
    for (int t : faces_at(v)) {
      face->t = t;
      face->weight = area_3d_[t] * energy_weight_[t];
      int first = 0;  // v's corner in row t
      while (F(t, first) != v) ++first;
      for (int k = 1; k < 3; ++k) {  // neighbour i is entry i + 1 of the ring
        const int w = F(t, (first + k) % 3);
        const auto entry = std::find_if(n.begin(), n.end(), [w](const auto& e) { return e.first == w; });
        face->at[k] = 1 + static_cast<int>(entry - n.begin());
      }
      for (int k = 0; k < 3; ++k) face->row[(first + k) % 3] = face->at[k];
      ++face;
    }
  });
  auto next = spans.begin();
  for (const std::vector<int>& colour : colours) {
    rings_by_colour_.emplace_back(next, next + static_cast<std::ptrdiff_t>(colour.size()));
    next += static_cast<std::ptrdiff_t>(colour.size());
  }
}

// Only vertices that moved, or whose neighbour moved, by more than
// options.wake_distance in the last sweep are visited: most of the surface
// settles within a few sweeps while creases and corners keep moving.
//
// The colours go one after the other, the vertices of one colour in
// parallel: a vertex's move reads only its 1-ring and writes only its own
// placement and its triangles' energies, so no two vertices of a colour
// touch each other's data, and the result is the same for any number of
// threads.
double Relaxer::sweep(const RelaxOptions& options, RelaxStats& stats) {
  if (active_.empty()) active_.assign(place_.size(), 1);
  std::vector<double> moved(place_.size(), 0.0);
  tbb::enumerable_thread_specific<RelaxStats> counts;
  for (const std::vector<RingSpan>& colour : rings_by_colour_)
    tbb::parallel_for(tbb::blocked_range<size_t>(0, colour.size()), [&](const tbb::blocked_range<size_t>& r) {
      Ring& ring = rings_.local();
      RelaxStats& local = counts.local();
      for (size_t i = r.begin(); i < r.end(); ++i) {
        // What the move of a vertex a few ahead reads that lies scattered
        // over the mesh (its neighbours' placements and points, its
        // triangles' energies), asked for now so it is in cache by then:
        // the sweeps otherwise wait on memory most of their time. (Here in
        // the loop: GCC drops a function made only of prefetches.)
        if (i + kPrefetchAhead < r.end()) {
          const RingSpan& span = colour[i + kPrefetchAhead];
          for (int k = 0; k < span.num_ids; ++k) {
            const int w = ring_ids_[span.ids + k];
            __builtin_prefetch(&place_[w]);
            __builtin_prefetch(&partition_.mesh.V(w, 0));
            __builtin_prefetch(&layout_.layout_vertex[w]);
          }
          for (int k = 0; k < span.num_faces; ++k)
            __builtin_prefetch(&face_energy_[ring_faces_[span.faces + k].t]);
        }
        const int v = ring_ids_[colour[i].ids];
        if (active_[v]) moved[v] = relax_vertex(colour[i], ring, options, local);
      }
    });
  for (const RelaxStats& local : counts) {
    stats.moves += local.moves;
    stats.rejected += local.rejected;
    stats.rehomed += local.rehomed;
  }
  // Each vertex wakes if it or a neighbour moved (neighbours are mutual), in
  // parallel: each writes only its own flag.
  std::vector<char> next(place_.size(), 0);
  const auto woken = [&](size_t v) { return moved[v] > options.wake_distance; };
  for_each_index(place_.size(), [&](size_t v) {
    next[v] = woken(v) || std::any_of(neighbours_[v].begin(), neighbours_[v].end(),
                                      [&](const auto& n) { return woken(static_cast<size_t>(n.first)); });
  });
  active_.swap(next);
  return moved.empty() ? 0.0 : *std::max_element(moved.begin(), moved.end());
}

// Greedy colouring of the free vertices (not layout corners, placed) in
// index order, each the smallest colour none of its neighbours has.
std::vector<std::vector<int>> Relaxer::colour_vertices() const {
  std::vector<std::vector<int>> colours;
  std::vector<int> colour(place_.size(), -1);
  std::vector<char> taken;
  for (size_t v = 0; v < place_.size(); ++v) {
    if (layout_.layout_vertex[v] >= 0 || place_[v].home < 0) continue;
    taken.assign(colours.size() + 1, 0);
    for (const auto& [w, weight] : neighbours_[v])
      if (colour[w] >= 0) taken[colour[w]] = 1;
    const int c = static_cast<int>(std::find(taken.begin(), taken.end(), 0) - taken.begin());
    if (c == static_cast<int>(colours.size())) colours.emplace_back();
    colour[v] = c;
    colours[c].push_back(static_cast<int>(v));
  }
  return colours;
}

// q, its side neighbours and every quad round its corners: the only squares
// whose vertices' triangles can reach q's square.
std::vector<int> Relaxer::nearby_quads(int q) const {
  std::vector<int> quads{q};
  for (const SideLink& n : layout_.across[q]) quads.push_back(n.quad);
  for (int c : layout_.corners[q])
    for (const Sector& s : layout_.sectors[c]) quads.push_back(s.quad);
  std::sort(quads.begin(), quads.end());
  quads.erase(std::unique(quads.begin(), quads.end()), quads.end());
  return quads;
}

Parameterization Relaxer::charts() const {
  const int num_quads = static_cast<int>(layout_.corners.size());
  const int num_triangles = static_cast<int>(partition_.mesh.F.rows());
  std::vector<std::vector<int>> nearby(num_quads);
  for (int q = 0; q < num_quads; ++q) nearby[q] = nearby_quads(q);

  // Per triangle, the charts that show it, found in parallel, then gathered
  // in triangle order so the result does not depend on scheduling: the one
  // square of a triangle inside it (inside, -1 for the others), or the list
  // of charts and images (shown).
  std::vector<int> inside(num_triangles, -1);
  std::vector<std::vector<std::pair<int, Triangle2>>> shown(num_triangles);
  // A triangle inside one square shows in that chart only: every other
  // chart lays the square out beside its own, turned by fewer than four
  // quarter turns, unless a corner of it has eight or more wedges.
  std::vector<char> alone_inside(num_quads, 1);
  for (int q = 0; q < num_quads; ++q)
    for (int c : layout_.corners[q]) alone_inside[q] &= layout_.valence[c] < 8;
  tbb::parallel_for(tbb::blocked_range<int>(0, num_triangles), [&](const tbb::blocked_range<int>& range) {
    for (int t = range.begin(); t < range.end(); ++t) {
      const std::array<int, 3> tri = triangle(t);
      const int home = shared_square(tri);
      if (home >= 0 && alone_inside[home]) {
        inside[t] = home;
        continue;
      }
      std::vector<int> candidates;
      for (int w : tri) {
        const int c = layout_.layout_vertex[w];
        if (c >= 0)
          for (const Sector& s : layout_.sectors[c]) candidates.push_back(s.quad);
        else if (place_[w].home >= 0)
          candidates.insert(candidates.end(), nearby[place_[w].home].begin(), nearby[place_[w].home].end());
      }
      std::sort(candidates.begin(), candidates.end());
      candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
      for (int q : candidates) {
        const auto uv = unfold(tri, q);
        if (uv && included(tri, q, *uv)) shown[t].emplace_back(q, *uv);
      }
    }
  });

  std::vector<int> rows(num_quads, 0);
  for (int t = 0; t < num_triangles; ++t) {
    if (inside[t] >= 0) ++rows[inside[t]];
    for (const auto& entry : shown[t]) ++rows[entry.first];
  }
  Parameterization result;
  result.charts.resize(num_quads);
  for (int q = 0; q < num_quads; ++q) {
    result.charts[q].F.resize(rows[q], 3);
    result.charts[q].UV.resize(rows[q], 6);
    rows[q] = 0;
  }
  const auto add = [&](int t, int q, const Triangle2& uv) {
    PatchChart& chart = result.charts[q];
    const int r = rows[q]++;
    for (int c = 0; c < 3; ++c) {
      chart.F(r, c) = partition_.mesh.F(t, c);
      chart.UV(r, 2 * c) = uv[c].x();
      chart.UV(r, 2 * c + 1) = uv[c].y();
    }
  };
  for (int t = 0; t < num_triangles; ++t) {
    if (inside[t] >= 0) {
      const std::array<int, 3> tri = triangle(t);
      add(t, inside[t], {place_[tri[0]].uv, place_[tri[1]].uv, place_[tri[2]].uv});
    }
    for (const auto& [q, uv] : shown[t]) add(t, q, uv);
  }
  return result;
}

}  // namespace

Parameterization relax_across_patches(const SurfacePartition& partition, const Parameterization& per_patch,
                                      const RelaxOptions& options, const Progress& progress,
                                      RelaxStats* stats) {
  return relax_across_patches(partition, [&] { return per_patch; }, options, progress, stats);
}

Parameterization relax_across_patches(const SurfacePartition& partition,
                                      const std::function<Parameterization()>& map_patches,
                                      const RelaxOptions& options, const Progress& progress,
                                      RelaxStats* stats) {
  if (!is_closed_layout(partition)) return map_patches();
  // The set-up as a task a free thread takes, the maps on this thread (they
  // report progress and may be cancelled between their batches).
  std::optional<Relaxer> relaxer;
  tbb::task_group set_up;
  set_up.run([&] { relaxer.emplace(partition, options); });
  Parameterization per_patch;
  try {
    per_patch = map_patches();
  } catch (...) {
    set_up.wait();
    throw;
  }
  set_up.wait();
  relaxer->place(per_patch);
  RelaxStats local;
  RelaxStats& s = stats ? *stats : local;
  s = RelaxStats{};
  progress.report("relax", 0.0);
  for (int sweep = 0; sweep < options.iterations; ++sweep) {
    s.last_max_move = relaxer->sweep(options, s);
    ++s.sweeps;
    progress.report("relax", static_cast<double>(sweep + 1) / (options.iterations + 1));
    if (s.last_max_move < options.tolerance) break;
  }
  Parameterization result = relaxer->charts();
  progress.report("relax", 1.0);
  return result;
}

}  // namespace polypipe::detail
