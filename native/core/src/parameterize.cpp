#include "polypipe/parameterize.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <numeric>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/SparseCore>
#include <klu.h>
#include <metis.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "quad_layout.h"
#include "relax.h"

namespace polypipe {

namespace {

// One patch with its vertices renumbered locally.
//   faces        #T  rows of partition.mesh.F
//   vertices     #n  global ids, sorted (local id = position)
//   F            #T by 3  the same triangles in local ids
//   boundary     #b  local ids of the CCW boundary loop, starting at corner 0
//   boundary_uv  #b  their fixed places on the square's sides
//   side_of      #b  sides each boundary vertex lies on (bit k: side k)
struct PatchDisk {
  std::vector<int> faces;
  std::vector<int> vertices;
  RowMatrix3i F;
  std::vector<int> boundary;
  std::vector<Eigen::Vector2d> boundary_uv;
  std::vector<unsigned> side_of;
};

// KLU's user ordering: METIS's nested dissection of the pattern (which is
// structurally symmetric: every inner edge has a weight each way). METIS
// draws from one random state for the whole process (Debian's build: libc's
// rand(), seeded anew by each call), so calls are made one at a time: the
// ordering, and so the map, is then the same whichever thread orders which
// patch first.
int nested_dissection(int n, int* Ap, int* Ai, int* Perm, klu_common* /*common*/) {
  std::vector<idx_t> xadj(n + 1, 0), adjncy;
  adjncy.reserve(Ap[n]);
  for (int j = 0; j < n; ++j) {
    for (int k = Ap[j]; k < Ap[j + 1]; ++k)
      if (Ai[k] != j) adjncy.push_back(Ai[k]);
    xadj[j + 1] = static_cast<idx_t>(adjncy.size());
  }
  idx_t nv = n, options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  std::vector<idx_t> perm(n), iperm(n);
  static std::mutex metis_mutex;
  const std::lock_guard<std::mutex> lock(metis_mutex);
  if (METIS_NodeND(&nv, xadj.data(), adjncy.data(), nullptr, options, perm.data(), iperm.data()) != METIS_OK)
    return 0;
  std::copy(perm.begin(), perm.end(), Perm);  // perm[k]: the k-th pivot's column
  return 1;
}

std::string patch_name(int q) { return "patch of poly-pipe quad " + std::to_string(q); }

std::uint64_t directed_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

std::vector<std::vector<int>> faces_by_patch(const SurfacePartition& partition, int num_quads) {
  if (partition.face_patch.size() != partition.mesh.F.rows())
    throw Error("face_patch has " + std::to_string(partition.face_patch.size()) +
                " entries for " + std::to_string(partition.mesh.F.rows()) + " triangles");
  std::vector<std::vector<int>> faces(num_quads);
  for (Eigen::Index f = 0; f < partition.face_patch.size(); ++f) {
    const int q = partition.face_patch[f];
    if (q < 0 || q >= num_quads) throw Error("triangle " + std::to_string(f) + " has no patch");
    faces[q].push_back(static_cast<int>(f));
  }
  return faces;
}

int local_id(const std::vector<int>& sorted_vertices, int global) {
  const auto it = std::lower_bound(sorted_vertices.begin(), sorted_vertices.end(), global);
  if (it == sorted_vertices.end() || *it != global) return -1;
  return static_cast<int>(it - sorted_vertices.begin());
}

void renumber_triangles(const SurfacePartition& partition, PatchDisk& disk) {
  for (int f : disk.faces)
    for (int c = 0; c < 3; ++c) disk.vertices.push_back(partition.mesh.F(f, c));
  std::sort(disk.vertices.begin(), disk.vertices.end());
  disk.vertices.erase(std::unique(disk.vertices.begin(), disk.vertices.end()), disk.vertices.end());
  disk.F.resize(static_cast<Eigen::Index>(disk.faces.size()), 3);
  for (size_t t = 0; t < disk.faces.size(); ++t)
    for (int c = 0; c < 3; ++c)
      disk.F(t, c) = local_id(disk.vertices, partition.mesh.F(disk.faces[t], c));
}

// The four edge paths, each turned to run from corner k to corner k+1, placed
// on side k of the square by chord length (corners land exactly on corners).
void trace_boundary(const SurfacePartition& partition, int q, PatchDisk& disk) {
  const std::array<int, 4> corners = detail::quad_corners(partition, q);
  for (int k = 0; k < 4; ++k) {
    const int e = partition.quad_edges(q, k);
    std::vector<int> path = partition.edge_paths.at(e);
    if (path.size() < 2) throw Error(patch_name(q) + ": path of edge " + std::to_string(e) + " is empty");
    if (!detail::side_is_forward(partition, corners, q, k)) std::reverse(path.begin(), path.end());
    if (path.front() != partition.corner_vertex[corners[k]] ||
        path.back() != partition.corner_vertex[corners[(k + 1) % 4]])
      throw Error(patch_name(q) + ": path of edge " + std::to_string(e) +
                  " does not join its corner vertices");
    std::vector<double> arc(path.size(), 0.0);
    for (size_t i = 1; i < path.size(); ++i)
      arc[i] = arc[i - 1] + (partition.mesh.V.row(path[i]) - partition.mesh.V.row(path[i - 1])).norm();
    if (!(arc.back() > 0)) throw Error(patch_name(q) + ": path of edge " + std::to_string(e) + " has zero length");
    for (size_t i = 0; i + 1 < path.size(); ++i) {  // the last vertex starts the next side
      const int v = local_id(disk.vertices, path[i]);
      if (v < 0) throw Error(patch_name(q) + ": boundary vertex " + std::to_string(path[i]) + " is not in the patch");
      disk.boundary.push_back(v);
      disk.boundary_uv.push_back(detail::square_side_point(k, i == 0 ? 0.0 : arc[i] / arc.back()));
      // A corner lies on the side before it too.
      disk.side_of.push_back((1u << k) | (i == 0 ? 1u << ((k + 3) % 4) : 0u));
    }
  }
}

// The patch must be a disk whose boundary is exactly the loop, run CCW
// (patch interior on its left, as the triangles' own half-edges run), and no
// edge inside may join two vertices of one side: that edge's triangles would
// be flat in the square (Floater 2003's condition for a one-to-one map onto a
// weakly convex polygon). Throws Error otherwise.
void check_disk(int q, const PatchDisk& disk) {
  const int n = static_cast<int>(disk.vertices.size());
  std::unordered_set<std::uint64_t> half_edges;
  for (Eigen::Index t = 0; t < disk.F.rows(); ++t)
    for (int c = 0; c < 3; ++c)
      if (!half_edges.insert(directed_key(disk.F(t, c), disk.F(t, (c + 1) % 3))).second)
        throw Error(patch_name(q) + " is not consistently oriented or not manifold");

  std::vector<int> loop_position(n, -1);
  for (size_t i = 0; i < disk.boundary.size(); ++i) {
    if (loop_position[disk.boundary[i]] >= 0) throw Error(patch_name(q) + ": its boundary touches itself");
    loop_position[disk.boundary[i]] = static_cast<int>(i);
  }
  const size_t b = disk.boundary.size();
  for (size_t i = 0; i < b; ++i) {
    const int from = disk.boundary[i], to = disk.boundary[(i + 1) % b];
    if (!half_edges.count(directed_key(from, to)))
      throw Error(patch_name(q) + ": its boundary paths do not run counter-clockwise along its triangles");
  }

  size_t open_half_edges = 0;
  for (std::uint64_t h : half_edges) {
    const int from = static_cast<int>(h >> 32), to = static_cast<int>(h & 0xffffffffu);
    if (half_edges.count(directed_key(to, from))) {
      const int pf = loop_position[from], pt = loop_position[to];
      if (pf >= 0 && pt >= 0 && (disk.side_of[pf] & disk.side_of[pt]))
        throw Error(patch_name(q) + ": an inner edge joins two vertices of one side");
    } else {
      ++open_half_edges;
    }
  }
  if (open_half_edges != b) throw Error(patch_name(q) + " has boundary edges off its four paths");
  // Euler characteristic 1: a disk, so every interior vertex is tied to the boundary.
  const long edges = (3 * static_cast<long>(disk.F.rows()) + static_cast<long>(b)) / 2;
  if (n - edges + disk.F.rows() != 1) throw Error(patch_name(q) + " is not a disk");
}

// Floater's mean-value weights, one entry per directed edge (i, j):
// (tan(alpha/2) + tan(beta/2)) / |x_j - x_i|, alpha and beta the angles at
// i on either side of the edge. Positive on every non-degenerate triangle,
// which is what makes the map one-to-one; they also reproduce planar
// patches exactly, unlike Tutte's uniform weights.
std::vector<Eigen::Triplet<double>> mean_value_weights(const SurfacePartition& partition,
                                                       const PatchDisk& disk) {
  std::vector<Eigen::Triplet<double>> w;
  w.reserve(6 * disk.F.rows());
  for (Eigen::Index t = 0; t < disk.F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int i = disk.F(t, c), j = disk.F(t, (c + 1) % 3), k = disk.F(t, (c + 2) % 3);
      const Eigen::Vector3d xi = partition.mesh.V.row(disk.vertices[i]);
      const Eigen::Vector3d xj = partition.mesh.V.row(disk.vertices[j]);
      const Eigen::Vector3d xk = partition.mesh.V.row(disk.vertices[k]);
      const double tangent = detail::half_angle_tangent(xi, xj, xk);
      w.emplace_back(i, j, tangent / std::max((xj - xi).norm(), 1e-300));
      w.emplace_back(i, k, tangent / std::max((xk - xi).norm(), 1e-300));
    }
  return w;
}

// uv of every local vertex: boundary fixed, each interior vertex the
// weighted mean of its neighbours (one sparse solve, two right-hand sides).
// The matrix has the same pattern for every divisor: its column-compressed
// structure, where each weight lands in it, the fill-reducing ordering (AMD,
// or nested dissection for large patches) and the pivot sequence are made
// once, by the first solve; the later ones only refill the values and
// refactorize with KLU (SuiteSparse) along the same pivots. The matrices are
// diagonally dominant by rows (the weights are positive, each diagonal their
// sum), so the first pivots stay good; a refactorization whose pivots come
// out poor is done again in full.
class WeightedMapSolver {
 public:
  WeightedMapSolver(int q, const PatchDisk& disk, const std::vector<Eigen::Triplet<double>>& weights)
      : q_(q), weights_(weights), unknown_(disk.vertices.size(), 0) {
    const int n = static_cast<int>(disk.vertices.size());
    fixed_uv_ = RowMatrix2d::Zero(n, 2);
    for (size_t i = 0; i < disk.boundary.size(); ++i) {
      unknown_[disk.boundary[i]] = kFixed;
      fixed_uv_.row(disk.boundary[i]) = disk.boundary_uv[i].transpose();
    }
    for (int v = 0; v < n; ++v)
      if (unknown_[v] != kFixed) unknown_[v] = num_unknowns_++;
    make_pattern();
    klu_defaults(&common_);
    if (num_unknowns_ >= kNestedDissectionFrom) {
      common_.ordering = 3;  // user: nested_dissection
      common_.user_order = nested_dissection;
      common_.btf = 0;  // so it is handed this matrix's own (symmetric) pattern, not a permuted block
    }
  }
  ~WeightedMapSolver() {
    if (numeric_) klu_free_numeric(&numeric_, &common_);
    if (symbolic_) klu_free_symbolic(&symbolic_, &common_);
  }
  WeightedMapSolver(const WeightedMapSolver&) = delete;
  WeightedMapSolver& operator=(const WeightedMapSolver&) = delete;

  //   divisor  #n  per-vertex factor dividing the weights of edges towards it (1: plain mean value)
  //   result   #n by 2
  RowMatrix2d solve(const Eigen::VectorXd& divisor) {
    RowMatrix2d uv = fixed_uv_;
    if (num_unknowns_ == 0) return uv;
    std::fill(values_.begin(), values_.end(), 0.0);
    rhs_.setZero(num_unknowns_, 2);
    diagonal_.assign(num_unknowns_, 0.0);
    for (size_t k = 0; k < weights_.size(); ++k) {
      const auto& t = weights_[k];
      const int row = unknown_[t.row()];
      if (row < 0) continue;
      const double w = t.value() / divisor[t.col()];
      diagonal_[row] += w;
      if (slot_[k] >= 0)
        values_[slot_[k]] -= w;
      else
        rhs_.row(row) += w * uv.row(t.col());
    }
    for (int r = 0; r < num_unknowns_; ++r) {
      if (!(diagonal_[r] > 0)) throw Error(patch_name(q_) + " has a vertex with no usable neighbours");
      values_[diagonal_slot_[r]] += diagonal_[r];
    }
    factorize();
    if (!klu_solve(symbolic_, numeric_, num_unknowns_, 2, rhs_.data(), &common_) || !rhs_.allFinite())
      throw Error(patch_name(q_) + ": mean-value system could not be solved");
    for (Eigen::Index v = 0; v < uv.rows(); ++v)
      if (unknown_[v] >= 0) uv.row(v) = rhs_.row(unknown_[v]);
    return uv;
  }

 private:
  static constexpr int kFixed = -1;

  // The matrix's column-compressed pattern (sorted rows, every diagonal
  // entry present) and, per weight, the entry it goes into (-1: the weight
  // points at a boundary vertex and goes to the right-hand side).
  void make_pattern() {
    std::vector<std::vector<int>> rows_of(num_unknowns_);
    for (int r = 0; r < num_unknowns_; ++r) rows_of[r].push_back(r);
    for (const auto& t : weights_) {
      const int row = unknown_[t.row()], col = unknown_[t.col()];
      if (row >= 0 && col >= 0) rows_of[col].push_back(row);
    }
    column_start_.assign(1, 0);
    for (auto& rows : rows_of) {
      std::sort(rows.begin(), rows.end());
      rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
      row_index_.insert(row_index_.end(), rows.begin(), rows.end());
      column_start_.push_back(static_cast<int>(row_index_.size()));
    }
    values_.assign(row_index_.size(), 0.0);
    const auto entry = [&](int row, int col) {
      const auto first = row_index_.begin() + column_start_[col], last = row_index_.begin() + column_start_[col + 1];
      return static_cast<int>(std::lower_bound(first, last, row) - row_index_.begin());
    };
    slot_.assign(weights_.size(), -1);
    for (size_t k = 0; k < weights_.size(); ++k) {
      const int row = unknown_[weights_[k].row()], col = unknown_[weights_[k].col()];
      if (row >= 0 && col >= 0) slot_[k] = entry(row, col);
    }
    diagonal_slot_.resize(num_unknowns_);
    for (int r = 0; r < num_unknowns_; ++r) diagonal_slot_[r] = entry(r, r);
  }

  void factorize() {
    if (!symbolic_) {
      symbolic_ = klu_analyze(num_unknowns_, column_start_.data(), row_index_.data(), &common_);
      if (!symbolic_) throw Error(patch_name(q_) + ": mean-value system could not be analyzed");
    }
    if (numeric_) {
      // Along the first factorization's pivots; again in full if a pivot
      // has become small next to the others.
      if (klu_refactor(column_start_.data(), row_index_.data(), values_.data(), symbolic_, numeric_, &common_) &&
          klu_rcond(symbolic_, numeric_, &common_) && common_.rcond > kMinPivotRatio)
        return;
      klu_free_numeric(&numeric_, &common_);
    }
    numeric_ = klu_factor(column_start_.data(), row_index_.data(), values_.data(), symbolic_, &common_);
    if (!numeric_) throw Error(patch_name(q_) + ": mean-value system is singular");
  }

  // Unknowns from which METIS's nested dissection orders the matrix, not
  // KLU's AMD. By KLU's flop count it pays from about 2,000 unknowns (15 to
  // 30 % fewer on bunny00's patches of 2,000 to 4,400, 30 to 36 % at 31,000
  // to 49,000 on the 1M-triangle mesh; up to 40 % more below 1,300), but
  // klu_refactor's instructions on bunny00 (patches up to 2,600) went up 14 %
  // with it, and the ordering costs too; on the 1M mesh the per-patch maps
  // took 8 % less CPU.
  static constexpr int kNestedDissectionFrom = 5000;
  // Smallest ratio of smallest to largest pivot a refactorization may have.
  static constexpr double kMinPivotRatio = 1e-10;
  int q_;
  const std::vector<Eigen::Triplet<double>>& weights_;
  std::vector<int> unknown_;  // #n  row of each interior vertex, kFixed on the boundary
  int num_unknowns_ = 0;
  RowMatrix2d fixed_uv_;      // #n by 2  boundary places, zero inside
  std::vector<int> column_start_, row_index_, slot_, diagonal_slot_;
  std::vector<double> values_, diagonal_;
  Eigen::MatrixXd rhs_;       // #unknowns by 2, column-major as KLU wants it; the solution after a solve
  klu_common common_{};
  klu_symbolic* symbolic_ = nullptr;
  klu_numeric* numeric_ = nullptr;
};

// The patch's 3D points, by local id.
RowMatrix3d patch_points(const SurfacePartition& partition, const PatchDisk& disk) {
  RowMatrix3d V3(static_cast<Eigen::Index>(disk.vertices.size()), 3);
  for (size_t i = 0; i < disk.vertices.size(); ++i) V3.row(i) = partition.mesh.V.row(disk.vertices[i]);
  return V3;
}

// A map's normalized L2 stretch, infinite if a triangle is flipped or
// degenerate (such a map is never kept).
double usable_stretch(const StretchResult& stretch) {
  return stretch.flipped == 0 && stretch.degenerate == 0 ? stretch.l2_normalized
                                                         : std::numeric_limits<double>::infinity();
}

// Yoshizawa, Belyaev, Seidel 2004, "A fast and simple stretch-minimizing mesh
// parameterization": divide each vertex's incoming weights by its area-
// weighted L2 stretch and solve again. Weights stay positive, so every
// iterate is one-to-one; it pulls uv area towards protrusions (fingers,
// ears) that mean-value maps crowd into a corner. Keeps the best iterate,
// and stops after stop_after_rises rounds in a row whose stretch rose (an
// iterate with flipped or degenerate triangles counts as infinite stretch).
// The patch's points and its triangles' 3D areas are the same every round,
// so they are made once.
RowMatrix2d stretch_minimizing_map(const SurfacePartition& partition, int q, const PatchDisk& disk,
                                   int iterations, int stop_after_rises) {
  const auto weights = mean_value_weights(partition, disk);
  WeightedMapSolver solver(q, disk, weights);
  const RowMatrix3d V3 = patch_points(partition, disk);
  Eigen::VectorXd area3(disk.F.rows());
  for (Eigen::Index t = 0; t < disk.F.rows(); ++t) {
    const Eigen::Vector3d a = V3.row(disk.F(t, 0)), b = V3.row(disk.F(t, 1)), c = V3.row(disk.F(t, 2));
    area3[t] = 0.5 * (b - a).cross(c - a).norm();
  }
  const Eigen::Index n = static_cast<Eigen::Index>(disk.vertices.size());
  Eigen::VectorXd divisor = Eigen::VectorXd::Ones(n);
  RowMatrix2d best = solver.solve(divisor);
  StretchResult best_stretch = parameterization_stretch(V3, best, disk.F);
  RowMatrix2d uv = best;
  StretchResult stretch = best_stretch;
  double previous = usable_stretch(best_stretch);
  int rises = 0;
  for (int it = 0; it < iterations && (stop_after_rises <= 0 || rises < stop_after_rises); ++it) {
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(n), area = Eigen::VectorXd::Zero(n);
    for (Eigen::Index t = 0; t < disk.F.rows(); ++t) {
      const double l2 = stretch.per_face[t];
      if (!std::isfinite(l2)) continue;
      for (int k = 0; k < 3; ++k) {
        sum[disk.F(t, k)] += area3[t] * l2 * l2;
        area[disk.F(t, k)] += area3[t];
      }
    }
    for (Eigen::Index v = 0; v < n; ++v)
      if (area[v] > 0 && sum[v] > 0) divisor[v] *= std::sqrt(sum[v] / area[v]);
    divisor /= divisor.maxCoeff();  // only ratios matter; keep numbers tame
    uv = solver.solve(divisor);
    stretch = parameterization_stretch(V3, uv, disk.F);
    const double current = usable_stretch(stretch);
    rises = current > previous ? rises + 1 : 0;
    previous = current;
    if (current < best_stretch.l2_normalized) {
      best = uv;
      best_stretch = stretch;
    }
  }
  return best;
}

PatchChart chart_of(const SurfacePartition& partition, const PatchDisk& disk, const RowMatrix2d& uv) {
  PatchChart chart;
  chart.F.resize(disk.F.rows(), 3);
  chart.UV.resize(disk.F.rows(), 6);
  for (Eigen::Index t = 0; t < disk.F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      chart.F(t, c) = partition.mesh.F(disk.faces[t], c);
      chart.UV(t, 2 * c) = uv(disk.F(t, c), 0);
      chart.UV(t, 2 * c + 1) = uv(disk.F(t, c), 1);
    }
  return chart;
}

// Floater's mean-value map of one patch onto the unit square, one-to-one
// because the square is convex and check_disk rules out flat triangles,
// then made stretch-minimizing.
PatchChart map_patch_to_square(const SurfacePartition& partition, int q, std::vector<int> faces,
                               const ParameterizeOptions& options) {
  PatchDisk disk;
  disk.faces = std::move(faces);
  if (disk.faces.empty()) throw Error(patch_name(q) + " has no triangles");
  renumber_triangles(partition, disk);
  trace_boundary(partition, q, disk);
  check_disk(q, disk);
  const RowMatrix2d uv = stretch_minimizing_map(partition, q, disk, options.stretch_iterations,
                                                options.stretch_stop_after_rises);
  return chart_of(partition, disk, uv);
}

void check_partition_sizes(const SurfacePartition& partition) {
  const auto num_edges = partition.edges.rows();
  if (static_cast<Eigen::Index>(partition.edge_paths.size()) != num_edges)
    throw Error("partition has " + std::to_string(partition.edge_paths.size()) + " edge paths for " +
                std::to_string(num_edges) + " edges");
  if (partition.quad_edges.size() > 0 &&
      (partition.quad_edges.minCoeff() < 0 || partition.quad_edges.maxCoeff() >= num_edges))
    throw Error("quad_edges has edge indices out of range");
  if (partition.edges.size() > 0 &&
      (partition.edges.minCoeff() < 0 || partition.edges.maxCoeff() >= partition.corner_vertex.size()))
    throw Error("edges has poly-pipe vertex indices out of range");
}

// Phase 1: independent per-patch maps, in batches so progress and
// cancellation are handled on the caller's thread between batches.
// Largest patches first, and several per thread in a batch, so that the
// threads finish a batch together (bunny00 has 26 patches of 200 to 2,600
// vertices).
std::vector<PatchChart> map_patches_to_squares(const SurfacePartition& partition,
                                               const ParameterizeOptions& options, const Progress& progress) {
  const int num_quads = static_cast<int>(partition.quad_edges.rows());
  std::vector<std::vector<int>> faces = faces_by_patch(partition, num_quads);
  std::vector<int> order(num_quads);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return faces[a].size() > faces[b].size(); });
  std::vector<PatchChart> charts(num_quads);
  const int batch = std::max(4 * tbb::this_task_arena::max_concurrency(), num_quads / 20);
  progress.report("parameterize", 0.0);
  for (int begin = 0; begin < num_quads; begin += batch) {
    const int end = std::min(num_quads, begin + batch);
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, 1), [&](const tbb::blocked_range<int>& r) {
      for (int i = r.begin(); i < r.end(); ++i) {
        const int q = order[i];
        charts[q] = map_patch_to_square(partition, q, std::move(faces[q]), options);
      }
    });
    progress.report("parameterize", static_cast<double>(end) / num_quads);
  }
  return charts;
}

}  // namespace

// Phase 1, the per-patch maps, then phase 2, cross-patch relaxation
// (relax.h) when options.smoothing_iterations > 0.
Parameterization parameterize(const SurfacePartition& partition, const ParameterizeOptions& options,
                              const Progress& progress) {
  check_partition_sizes(partition);
  const bool relax = options.smoothing_iterations > 0;
  const auto map_patches = [&] {
    Parameterization maps;
    maps.charts = map_patches_to_squares(partition, options, relax ? progress.sub(0.0, 0.5) : progress);
    return maps;
  };
  if (!relax) return map_patches();
  return detail::relax_across_patches(partition, map_patches, {options.smoothing_iterations},
                                      progress.sub(0.5, 1.0));
}

}  // namespace polypipe
