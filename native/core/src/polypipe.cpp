#include "polypipe/polypipe.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>

#include <tbb/parallel_invoke.h>

#include "polypipe/errors.h"
#include "polypipe/frame.h"
#include "polypipe/projection.h"
#include "polypipe/surface.h"
#include "polypipe/topology.h"

namespace polypipe {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

using Square = std::array<int, 4>;

// Corner k of a pipe square lies at 45 + 90 k degrees from u towards v.
Eigen::Vector3d corner_direction(const Frame& f, int k) {
  const double su = (k == 0 || k == 3) ? 1.0 : -1.0, sv = k < 2 ? 1.0 : -1.0;
  return (su * f.u + sv * f.v).normalized();
}

// Builds the complex of one model: hinges first (their faces fix the pipe
// ends), then pipes between them, projecting every vertex as it is made.
class Assembler {
 public:
  Assembler(const Skeleton& s, const TriMesh& mesh, const SurfaceQuery& surface,
            const PolyPipeOptions& options, const PolyPipeLayout* reference,
            const std::map<int, Eigen::Vector3d>& placed)
      : s_(s), mesh_(mesh), surface_(surface), options_(options), reference_(reference), placed_(placed),
        hinge_face_(s.nodes.size()), hinge_arc_(s.nodes.size(), -1) {}

  PolyPipe run(PolyPipeLayout& layout, std::map<int, HingeFrame>& frames) {
    for (int v = 0; v < static_cast<int>(s_.nodes.size()); ++v)
      if (s_.nodes[v].valence() >= 3) build_hinge(v, layout, frames);
    build_pipes(layout);
    return finish();
  }

  // Seconds spent projecting vertices onto the surface.
  double projection_seconds() const { return projection_seconds_; }

 private:
  int add_vertex(const ProjectionRay& ray, int arc) {
    const auto start = Clock::now();
    const SurfacePoint radial = project_radially(surface_, ray, s_.bones[s_.arcs[arc].bone].name);
    const auto placed = placed_.find(static_cast<int>(out_.size()));
    if (placed == placed_.end()) {
      out_.push_back({radial, ray, radial.position});
    } else {
      // The ray is turned towards the placed point so that the guide curves
      // of partition (radial images of the edges) end there too.
      const SurfacePoint p = surface_.closest_point(placed->second);
      const Eigen::Vector3d d = p.position - ray.center;
      out_.push_back({p, {ray.center, d.norm() > 0 ? Eigen::Vector3d(d.normalized()) : ray.direction},
                      radial.position});
    }
    projection_seconds_ += seconds_since(start);
    return static_cast<int>(out_.size()) - 1;
  }

  void add_face(const Square& q) {
    faces_.push_back(q);
    face_part_.push_back(static_cast<int>(parts_.size()) - 1);
  }

  void build_hinge(int node, PolyPipeLayout& layout, std::map<int, HingeFrame>& frames) {
    const SkeletonNode& n = s_.nodes[node];
    HingeFrame frame;
    if (reference_) {
      const HingeLayout& ref = reference_->hinges.at(node);
      frame = aligned_hinge_frame(s_, node, ref, options_.hinge);
      layout.hinges[node] = ref;
    } else {
      frame = principal_hinge_frame(s_, node);
      layout.hinges[node] = build_hinge_layout(s_, node, frame, options_.hinge);
    }
    frames[node] = frame;
    const HingeLayout& h = layout.hinges[node];
    const auto rays = hinge_projection_rays(s_, node, frame, h, options_.hinge);
    std::vector<int> ids(h.vertices.size());
    for (size_t k = 0; k < ids.size(); ++k) {
      const HingeVertex& hv = h.vertices[k];
      const int arc = hv.corner >= 0 ? n.axis[hv.corner & 4 ? 0 : 1] : n.arcs[hv.anchor_slot];
      ids[k] = add_vertex(rays[k], arc);
    }
    parts_.push_back({PolyPipePart::Kind::Hinge, node, {}});
    for (size_t f = 0; f < h.faces.size(); ++f) {
      const Square q = {ids[h.faces[f][0]], ids[h.faces[f][1]], ids[h.faces[f][2]],
                        ids[h.faces[f][3]]};
      const int slot = h.face_slot[f];
      if (slot < 0) {
        add_face(q);
        continue;
      }
      const int arc = n.arcs[slot];
      const int neighbour = s_.arcs[arc].other(node);
      if (s_.nodes[neighbour].valence() == 1) {
        add_face(q);  // the arc ends here: its face closes the hinge
      } else {
        hinge_face_[neighbour] = q;
        hinge_arc_[neighbour] = arc;
      }
    }
  }

  bool is_pipe_arc(int arc) const {
    return s_.nodes[s_.arcs[arc].nodes[0]].valence() < 3 &&
           s_.nodes[s_.arcs[arc].nodes[1]].valence() < 3;
  }

  int pipe_degree(int node) const {
    int d = 0;
    for (int a : s_.nodes[node].arcs) d += is_pipe_arc(a);
    return d;
  }

  void build_pipes(PolyPipeLayout& layout) {
    std::vector<char> used(s_.arcs.size(), 0);
    const auto walk = [&](int start, int first_arc, std::vector<int>& nodes,
                          std::vector<int>& arcs) {
      nodes = {start};
      arcs.clear();
      int node = start, arc = first_arc;
      while (arc >= 0 && !used[arc]) {
        used[arc] = 1;
        arcs.push_back(arc);
        node = s_.arcs[arc].other(node);
        nodes.push_back(node);
        int next = -1;
        for (int a : s_.nodes[node].arcs)
          if (a != arc && is_pipe_arc(a) && !used[a]) next = a;
        arc = pipe_degree(node) == 2 ? next : -1;
      }
    };
    std::vector<int> nodes, arcs;
    for (int v = 0; v < static_cast<int>(s_.nodes.size()); ++v) {
      if (s_.nodes[v].valence() >= 3 || pipe_degree(v) != 1) continue;
      for (int a : s_.nodes[v].arcs)
        if (is_pipe_arc(a) && !used[a]) {
          walk(v, a, nodes, arcs);
          build_pipe(nodes, arcs, false, layout);
        }
    }
    // What is left are rings without hinges.
    for (int a = 0; a < static_cast<int>(s_.arcs.size()); ++a)
      if (is_pipe_arc(a) && !used[a]) {
        walk(s_.arcs[a].nodes[0], a, nodes, arcs);
        nodes.pop_back();  // the start again
        build_pipe(nodes, arcs, true, layout);
      }
  }

  // u of the frame whose squares have corners ids (CCW about t). From the
  // radial projections, so that a placed vertex moves only itself.
  Eigen::Vector3d square_u(const Square& ids, const Eigen::Vector3d& t) const {
    const auto p = [&](int k) { return out_[ids[k]].radial; };
    const Eigen::Vector3d d = (p(0) - p(2)) - (p(1) - p(3));
    return d - d.dot(t) * t;
  }

  Square new_square(const Eigen::Vector3d& center, const Frame& f, int arc) {
    Square q;
    for (int k = 0; k < 4; ++k) q[k] = add_vertex({center, corner_direction(f, k)}, arc);
    return q;
  }

  // Squares of a pipe sit at its nodes and, where the artist drew long
  // bones, at evenly spaced points between them, so that pipe faces come
  // out about as long as they are wide.
  struct Station {
    Eigen::Vector3d position, tangent;
    int arc;  // for naming the bone in errors
  };

  // The limb around a point of an arc, from rays orthogonal to it: the mean
  // and the largest distance to the surface, and the mean edge length of the
  // triangles hit.
  struct Section {
    double radius = 0.0, reach = 0.0, edge = 0.0;  // 0: no ray met the surface
  };
  Section local_section(const Eigen::Vector3d& p, const Eigen::Vector3d& t) const {
    const Frame f = make_frame(t, Eigen::Vector3d(0.267, 0.534, 0.802));
    Section s;
    int hits = 0;
    for (int k = 0; k < 8; ++k) {
      const double a = k * M_PI / 4;
      if (const auto hit = surface_.first_hit(p, std::cos(a) * f.u + std::sin(a) * f.v)) {
        s.radius += hit->distance;
        s.reach = std::max(s.reach, hit->distance);
        s.edge += mean_edge_length(hit->face);
        ++hits;
      }
    }
    if (hits) s.radius /= hits, s.edge /= hits;
    return s;
  }
  double local_radius(const Eigen::Vector3d& p, const Eigen::Vector3d& t) const {
    return local_section(p, t).radius;
  }
  double mean_edge_length(int face) const {
    const auto x = [&](int k) { return mesh_.V.row(mesh_.F(face, k)); };
    return ((x(0) - x(1)).norm() + (x(1) - x(2)).norm() + (x(2) - x(0)).norm()) / 3.0;
  }

  // Cross-sections wanted per unit length at evenly spaced points of an arc:
  // one per pipe_segment_aspect times the side of the square inscribed in the
  // section (r * sqrt(2)), at most one per min_segment_edges mesh edges. The
  // section's reach, not its mean radius: where a leg's bone still runs
  // inside the body some rays cross the body, and a square there would have
  // corners on far flanks (folded faces at the top of the leg).
  std::vector<double> section_density(int arc) const {
    constexpr int kSamples = 16;
    const Eigen::Vector3d a = s_.nodes[s_.arcs[arc].nodes[0]].position;
    const Eigen::Vector3d b = s_.nodes[s_.arcs[arc].nodes[1]].position;
    std::vector<double> density(kSamples, 0.0);
    for (int k = 0; k < kSamples; ++k) {
      const Section sec = local_section(a + (b - a) * ((k + 0.5) / kSamples), (b - a).normalized());
      const double spacing = std::max(options_.pipe_segment_aspect * std::sqrt(2.0) * sec.reach,
                                      options_.min_segment_edges * sec.edge);
      if (spacing > 0) density[k] = 1.0 / spacing;
    }
    return density;
  }

  // Where the cross-sections inside an arc go, as fractions of its length:
  // their number from the density integrated along the arc (or the
  // reference's, for compatibility), their places at equal shares of it, so
  // that a bone running from the body into a thin leg gets its squares in
  // the leg, not inside the body where their rays would reach far flanks.
  std::vector<double> section_fractions(int arc, PolyPipeLayout& layout) const {
    if (options_.pipe_segment_aspect <= 0 && !reference_) {
      layout.arc_segments[arc] = 1;
      return {};
    }
    const std::vector<double> density = section_density(arc);
    const double n = static_cast<double>(density.size());
    std::vector<double> cumulative = {0.0};
    for (double d : density) cumulative.push_back(cumulative.back() + d / n);
    const double total = cumulative.back();
    const double length = (s_.nodes[s_.arcs[arc].nodes[1]].position -
                           s_.nodes[s_.arcs[arc].nodes[0]].position).norm();
    int segments = reference_ ? reference_->arc_segments.at(arc)
                              : static_cast<int>(std::lround(total * length));
    segments = std::clamp(segments, 1, options_.max_pipe_segments);
    layout.arc_segments[arc] = segments;
    std::vector<double> fractions;
    for (int j = 1; j < segments; ++j) {
      const double share = static_cast<double>(j) / segments;
      if (total <= 0) {  // no section measured: evenly
        fractions.push_back(share);
        continue;
      }
      const auto k = std::upper_bound(cumulative.begin(), cumulative.end(), share * total) -
                     cumulative.begin() - 1;
      const double inside = density[k] > 0 ? (share * total - cumulative[k]) * n / density[k] : 0.0;
      fractions.push_back((static_cast<double>(k) + inside) / n);
    }
    return fractions;
  }

  std::vector<Station> stations(const std::vector<int>& nodes, const std::vector<int>& arcs,
                                bool closed, PolyPipeLayout& layout) const {
    std::vector<Station> out;
    const size_t n = nodes.size();
    for (size_t i = 0; i < n; ++i) {
      const int node = nodes[i];
      Eigen::Vector3d t;
      if (i > 0) t = s_.tangent(node, arcs[i - 1]);
      else if (closed) t = s_.tangent(node, arcs.back());
      else if (hinge_arc_[node] >= 0) t = s_.tangent(node, hinge_arc_[node]);
      else t = s_.direction(node, arcs[0]);
      out.push_back({s_.nodes[node].position, t, arcs[std::min(i, arcs.size() - 1)]});
      if (i + 1 == n && !closed) break;
      // Points inside the arc to the next node (the closing arc of a ring too).
      const int arc = arcs[i];
      const Eigen::Vector3d a = s_.nodes[node].position;
      const Eigen::Vector3d b = s_.nodes[nodes[(i + 1) % n]].position;
      // Fractions run along the arc's own direction, which the walk may go against.
      std::vector<double> fractions = section_fractions(arc, layout);
      if (s_.arcs[arc].nodes[0] != node) {
        std::reverse(fractions.begin(), fractions.end());
        for (double& f : fractions) f = 1.0 - f;
      }
      for (double f : fractions) out.push_back({a + (b - a) * f, (b - a).normalized(), arc});
    }
    return out;
  }

  // The square closing a pipe at a leaf joint, which is the cap face.
  // Projected square to the bone from the joint, the cap would be all the
  // surface beyond that plane: its corners would lie on one smooth section
  // curve (180 degrees inside the cap, darts in the quads there) and its size
  // would hang on where the artist ended the bone. Instead it is a cube's face
  // about the end's dome: rays towards cube corners from a centre one local
  // radius short of the tip, so the cap and its two side faces share each
  // corner about evenly. The centre stays on the bone or its extension to
  // the tip, never more than half way back to the previous square.
  Square cap_square(const Station& end, const Eigen::Vector3d& previous, const Eigen::Vector3d& outward,
                    const Frame& f) {
    Eigen::Vector3d center = end.position;
    if (const auto tip = surface_.first_hit(end.position, outward)) {
      const double back = 0.5 * (end.position - previous).norm();
      const double shift = std::max(tip->distance - local_radius(end.position, outward), -back);
      center = end.position + shift * outward;
    }
    Square q;
    for (int k = 0; k < 4; ++k)
      q[k] = add_vertex({center, (corner_direction(f, k) + outward / std::sqrt(2.0)).normalized()}, end.arc);
    return q;
  }

  // A pipe along nodes[0..k] through arcs[0..k-1] (a ring when `closed`:
  // arcs[k-1] then joins nodes[k-1] back to nodes[0]).
  void build_pipe(const std::vector<int>& nodes, const std::vector<int>& arcs, bool closed,
                  PolyPipeLayout& layout) {
    const std::vector<Station> st = stations(nodes, arcs, closed, layout);
    const size_t n = st.size();
    std::vector<Eigen::Vector3d> tangents(n);
    std::vector<double> length(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      tangents[i] = st[i].tangent;
      if (i > 0) length[i] = length[i - 1] + (st[i].position - st[i - 1].position).norm();
    }
    const int first = nodes.front(), last = nodes.back();
    const bool start_fixed = !closed && hinge_arc_[first] >= 0;
    const bool end_fixed = !closed && hinge_arc_[last] >= 0;
    // The far hinge's face is CCW seen from that hinge: reverse it to run CCW
    // about the pipe's direction of travel.
    const Square end_face = end_fixed ? Square{hinge_face_[last][0], hinge_face_[last][3],
                                               hinge_face_[last][2], hinge_face_[last][1]}
                                      : Square{};
    PipeEnds ends;
    ends.start_u = start_fixed ? square_u(hinge_face_[first], tangents[0])
                               : Eigen::Vector3d(0.267, 0.534, 0.802);
    if (end_fixed) ends.end_u = square_u(end_face, tangents.back());
    ends.closed = closed;
    if (closed) ends.closing_length = (st.front().position - st.back().position).norm();
    const bool has_shift = end_fixed || closed;
    if (has_shift && reference_) {
      const size_t index = layout.pipe_end_shifts.size();
      ends.forced_shift = reference_->pipe_end_shifts.at(index);
    }
    const PipeFrames frames = propagate_frames(tangents, length, ends);
    if (has_shift) layout.pipe_end_shifts.push_back(frames.end_shift);

    parts_.push_back({PolyPipePart::Kind::Pipe, -1, arcs});
    std::vector<Square> squares(n);
    for (size_t i = 0; i < n; ++i) {
      if (i == 0 && start_fixed) squares[i] = hinge_face_[first];
      else if (i + 1 == n && end_fixed) {
        for (int k = 0; k < 4; ++k) squares[i][k] = end_face[(k - frames.end_shift + 4) % 4];
      } else if (!closed && n > 1 && (i == 0 || i + 1 == n)) {
        const size_t inner = i == 0 ? 1 : n - 2;
        const Eigen::Vector3d outward = i == 0 ? Eigen::Vector3d(-tangents[0]) : tangents.back();
        squares[i] = cap_square(st[i], st[inner].position, outward.normalized(), frames.frames[i]);
      } else {
        squares[i] = new_square(st[i].position, frames.frames[i], st[i].arc);
      }
    }
    const auto connect = [&](const Square& a, const Square& b) {
      for (int k = 0; k < 4; ++k) add_face({a[k], a[(k + 1) % 4], b[(k + 1) % 4], b[k]});
    };
    for (size_t i = 0; i + 1 < n; ++i) connect(squares[i], squares[i + 1]);
    if (closed) {
      Square wrapped;
      for (int k = 0; k < 4; ++k) wrapped[k] = squares[0][(k - frames.end_shift + 4) % 4];
      connect(squares.back(), wrapped);
      return;
    }
    if (!start_fixed) add_face({squares[0][3], squares[0][2], squares[0][1], squares[0][0]});
    if (!end_fixed) add_face(squares.back());
  }

  PolyPipe finish() const {
    PolyPipe p;
    const Eigen::Index nv = static_cast<Eigen::Index>(out_.size());
    p.V.resize(nv, 3);
    p.centers.resize(nv, 3);
    p.directions.resize(nv, 3);
    p.surface_face.resize(nv);
    p.barycentric.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i) {
      const auto& o = out_[i];
      p.V.row(i) = o.point.position;
      p.centers.row(i) = o.ray.center;
      p.directions.row(i) = o.ray.direction;
      p.surface_face[i] = o.point.face;
      p.barycentric.row(i) = o.point.barycentric;
    }
    p.Q.resize(static_cast<Eigen::Index>(faces_.size()), 4);
    p.face_part.resize(static_cast<Eigen::Index>(faces_.size()));
    for (size_t f = 0; f < faces_.size(); ++f) {
      for (int k = 0; k < 4; ++k) p.Q(f, k) = faces_[f][k];
      p.face_part[f] = face_part_[f];
    }
    p.parts = parts_;
    return p;
  }

  struct Placed {
    SurfacePoint point;
    ProjectionRay ray;
    Eigen::Vector3d radial;  // the radial projection, even where the artist placed the vertex
  };

  const Skeleton& s_;
  const TriMesh& mesh_;  // the model, for the edge lengths of the triangles rays meet
  const SurfaceQuery& surface_;
  const PolyPipeOptions& options_;
  const PolyPipeLayout* reference_;
  const std::map<int, Eigen::Vector3d>& placed_;
  std::vector<Square> hinge_face_;  // per node next to a hinge: that hinge's face for it
  std::vector<int> hinge_arc_;      // per node next to a hinge: the arc to it, else -1
  std::vector<Placed> out_;
  std::vector<Square> faces_;
  std::vector<int> face_part_;
  std::vector<PolyPipePart> parts_;
  double projection_seconds_ = 0.0;
};

// A model checked and indexed, ready for assembly.
struct PreparedModel {
  int genus = 0;
  Skeleton skeleton;
  std::shared_ptr<const SurfaceQuery> surface;
};

PreparedModel prepare(const ModelInput& model, const PolyPipeOptions& options,
                      std::map<std::string, double>& timings) {
  PreparedModel p;
  validate_mesh_values(model.mesh, model.name);
  // The surface index needs only those checks: it is built while the
  // topology is checked (their timings overlap).
  double validate_seconds = 0, index_seconds = 0;
  tbb::parallel_invoke(
      [&] {
        const auto start = Clock::now();
        p.genus = validate_mesh_topology(model.mesh, model.name);
        validate_seconds = seconds_since(start);
      },
      [&] {
        const auto start = Clock::now();
        p.surface = std::make_shared<const SurfaceQuery>(model.mesh);
        index_seconds = seconds_since(start);
      });
  timings["validate"] = validate_seconds;
  timings["surface_index"] = index_seconds;
  auto start = Clock::now();
  SkeletonOptions so;
  so.merge_distance = options.merge_tolerance * bounding_box_diagonal(model.mesh.V);
  try {
    p.skeleton = build_skeleton(model.bones, so);
  } catch (const SkeletonError& e) {
    throw SkeletonError("model '" + model.name + "': " + e.what(), e.bone());
  }
  if (p.skeleton.rings != p.genus)
    throw SkeletonError("the skeleton of model '" + model.name + "' has " +
                        std::to_string(p.skeleton.rings) + " ring(s) but the mesh has genus " +
                        std::to_string(p.genus) +
                        ": draw one closed ring of bones through each handle");
  timings["skeleton"] = seconds_since(start);
  start = Clock::now();
  check_skeleton_inside(p.skeleton, *p.surface, model.name);
  timings["skeleton"] += seconds_since(start);
  return p;
}

// Catches what a bad skeleton breaks inside assembly and names the model.
PolyPipeResult assemble(const ModelInput& model, PreparedModel& prepared,
                        const PolyPipeOptions& options, const PolyPipeLayout* reference,
                        std::map<std::string, double> timings) {
  PolyPipeResult r;
  r.model = model.name;
  r.genus = prepared.genus;
  const auto start = Clock::now();
  try {
    Assembler assembler(prepared.skeleton, model.mesh, *prepared.surface, options, reference,
                        model.placed_vertices);
    r.polypipe = assembler.run(r.layout, r.hinge_frames);
    timings["projection"] = assembler.projection_seconds();
  } catch (const SkeletonError& e) {
    throw SkeletonError("model '" + model.name + "': " + e.what(), e.bone());
  }
  const auto nv = static_cast<int>(r.polypipe.V.rows());
  for (const auto& [index, position] : model.placed_vertices)
    if (index < 0 || index >= nv)
      throw Error("model '" + model.name + "': placed poly-pipe vertex " + std::to_string(index) +
                  " does not exist (the poly-pipe has " + std::to_string(nv) +
                  " vertices; was the skeleton changed? rebuild the poly-pipe)");
  timings["polypipe"] = seconds_since(start) - timings["projection"];
  const TopologyReport t = analyze_topology(r.polypipe.Q, static_cast<int>(r.polypipe.V.rows()));
  if (!t.closed() || !t.manifold() || !t.oriented() || t.genus() != prepared.skeleton.rings)
    throw Error("internal error: the poly-pipe of model '" + model.name +
                "' is not a closed oriented manifold of genus " +
                std::to_string(prepared.skeleton.rings) + " (please report this skeleton)");
  r.skeleton = std::move(prepared.skeleton);
  r.surface = prepared.surface;
  r.timings = std::move(timings);
  return r;
}

}  // namespace

PolyPipeResult build_polypipe(const ModelInput& model, const PolyPipeOptions& options,
                              const Progress& progress) {
  progress.report("skeleton", 0.0);
  std::map<std::string, double> timings;
  PreparedModel prepared = prepare(model, options, timings);
  progress.report("poly-pipe", 0.5);
  PolyPipeResult r = assemble(model, prepared, options, nullptr, std::move(timings));
  progress.report("poly-pipe", 1.0);
  return r;
}

std::vector<PolyPipeResult> build_compatible_polypipes(const std::vector<ModelInput>& models,
                                                       int reference,
                                                       const PolyPipeOptions& options,
                                                       const Progress& progress) {
  if (models.empty()) throw Error("no models given");
  if (reference < 0 || reference >= static_cast<int>(models.size()))
    throw Error("reference model index " + std::to_string(reference) + " is out of range");
  const size_t n = models.size();
  std::vector<PreparedModel> prepared(n);
  std::vector<std::map<std::string, double>> timings(n);
  for (size_t i = 0; i < n; ++i) {
    progress.report("skeletons", 0.5 * i / n);
    prepared[i] = prepare(models[i], options, timings[i]);
  }
  for (size_t i = 0; i < n; ++i)
    if (static_cast<int>(i) != reference)
      match_skeleton(prepared[i].skeleton, prepared[reference].skeleton, models[i].name);
  std::vector<PolyPipeResult> results(n);
  results[reference] = assemble(models[reference], prepared[reference], options, nullptr,
                                timings[reference]);
  for (size_t i = 0; i < n; ++i) {
    progress.report("poly-pipes", 0.5 + 0.5 * i / n);
    if (static_cast<int>(i) != reference)
      results[i] = assemble(models[i], prepared[i], options, &results[reference].layout,
                            timings[i]);
  }
  progress.report("poly-pipes", 1.0);
  return results;
}

}  // namespace polypipe
