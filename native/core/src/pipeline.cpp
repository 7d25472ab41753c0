#include "polypipe/pipeline.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <numeric>
#include <optional>
#include <tuple>
#include <typeinfo>

#include "polypipe/errors.h"
#include "find_root.h"
#include "quad_neighbourhood.h"

namespace polypipe {

namespace {

using Clock = std::chrono::steady_clock;

// Runs `f`, adding its wall time to timings[name].
template <typename F>
auto timed(std::map<std::string, double>& timings, const std::string& name, F&& f) {
  const auto start = Clock::now();
  auto result = f();
  timings[name] += std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

// Progress fractions of the stages after the poly-pipe, per model.
constexpr double kPartitionEnd = 0.35, kParameterizeEnd = 0.8, kResampleEnd = 0.9;

// Runs a stage of one model. A plain Error (the stage gave up on this
// surface) is given the model's name, so a group run says which model failed;
// the typed errors name their input already, and cancelling passes through.
template <typename F>
void for_model(const ModelInput& model, F&& stage) {
  try {
    stage();
  } catch (const Error& e) {
    if (typeid(e) != typeid(Error)) throw;
    throw Error("model '" + model.name + "': " + e.what());
  }
}

// Partition and parameterize one model whose poly-pipe is built.
void cut_and_map(const ModelInput& model, QuadrangulationResult& r,
                 const QuadrangulateOptions& options, const Progress& progress) {
  for_model(model, [&] {
    r.partition = timed(r.timings, "partition", [&] {
      return partition_surface(model.mesh, *r.polypipe.surface, r.polypipe.polypipe,
                               options.partition, progress.sub(0.0, kPartitionEnd));
    });
    r.parameterization = timed(r.timings, "parameterize", [&] {
      return parameterize(r.partition, options.parameterize,
                          progress.sub(kPartitionEnd, kParameterizeEnd));
    });
    r.home = home_triangles(r.parameterization);
  });
}

// Per edge, the width its chord is sampled by (resample.h).
Eigen::VectorXd sampling_widths(const QuadrangulationResult& r) {
  return chord_widths(r.partition.quad_edges, patch_extents(r.partition, r.parameterization, r.home),
                      path_lengths(r.partition));
}

// Poly-pipe corners come first and stay: they carry the layout (and an
// artist's feature points) across a compatible group.
std::vector<char> corner_flags(const QuadrangulationResult& r) {
  std::vector<char> fixed(r.quads.mesh.V.rows(), 0);
  std::fill_n(fixed.begin(), std::min<Eigen::Index>(r.partition.corner_vertex.size(), fixed.size()), 1);
  return fixed;
}

void sample_and_fair(QuadrangulationResult& r, const QuadrangulateOptions& options, const Progress& progress) {
  progress.report("resample", kParameterizeEnd);
  r.quads = timed(r.timings, "resample",
                  [&] { return resample(r.partition, r.parameterization, r.edge_segments); });
  const std::vector<char> fixed = corner_flags(r);
  r.fairing = timed(r.timings, "fair", [&] {
    return fair_quad_mesh(*r.polypipe.surface, r.quads.mesh, fixed, options.fairing);
  });
  r.untangling = timed(r.timings, "untangle", [&] {
    return untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, fixed, options.untangle);
  });
}

// How far the model's quads miss its surface: per poly-pipe quad (adapt.h),
// and the RMS distance measured as the metrics measure it (the same samples,
// so the kept sampling's is what its report says).
struct ModelMisses {
  Eigen::MatrixX2d patches;
  double rms = 0;
};

ModelMisses misses_of(const ModelInput& model, QuadrangulationResult& r, const SurfaceDistanceOptions& distance) {
  return timed(r.timings, "adapt", [&] {
    return ModelMisses{
        patch_misses(model.mesh, *r.polypipe.surface, r.quads, static_cast<int>(r.partition.quad_edges.rows())),
        surface_distance(model.mesh, *r.polypipe.surface, r.quads.mesh, distance).rms_relative};
  });
}

// Turns back what untangling and tips left turned over (unturn.h), last:
// before the tips, they found fewer to reach (armadillo at 8000 quads:
// Hausdorff 0.76 -> 0.86 %). Timed with untangling, whose work it finishes
// on what the untangler's scaled Jacobian cannot see. In a group, per model
// and kept only where the blends allow it (turn_back_group).
void turn_back(QuadrangulationResult& r, const TurnBackOptions& options) {
  r.turning_back = timed(r.timings, "untangle", [&] {
    return turn_back_quads(*r.polypipe.surface, r.quads.mesh, corner_flags(r), options);
  });
}

void measure_and_finish(const ModelInput& model, QuadrangulationResult& r, const QuadrangulateOptions& options,
                        const Progress& progress) {
  progress.report("metrics", kResampleEnd);
  if (options.compute_metrics)
    r.metrics = timed(r.timings, "metrics", [&] { return measure(model.mesh, r, options.distance); });
  for (const auto& [stage, seconds] : r.polypipe.timings) r.timings[stage] += seconds;
  progress.report("done", 1.0);
}

// The group's input surfaces and quad meshes, in model order, for the group
// stages (untangle.h, tips.h).
struct GroupMeshes {
  std::vector<const SurfaceQuery*> surfaces;
  std::vector<QuadMesh*> meshes;
};

GroupMeshes group_meshes(std::vector<QuadrangulationResult>& results) {
  GroupMeshes g;
  for (QuadrangulationResult& r : results) {
    g.surfaces.push_back(r.polypipe.surface.get());
    g.meshes.push_back(&r.quads.mesh);
  }
  return g;
}

// Runs the group stage `f` (one result per model), its wall time shared out
// evenly over the models' timings[stage].
template <typename F>
auto timed_for_group(std::vector<QuadrangulationResult>& results, const std::string& stage, F&& f) {
  std::map<std::string, double> timing;
  auto each = timed(timing, stage, f);
  for (QuadrangulationResult& r : results) r.timings[stage] += timing[stage] / results.size();
  return each;
}

// Untangles the group's quads again with their half-way blends.
void untangle_group(std::vector<QuadrangulationResult>& results, int reference, const UntangleOptions& options) {
  GroupMeshes g = group_meshes(results);
  const std::vector<UntangleResult> joint = timed_for_group(results, "untangle", [&] {
    return untangle_compatible(g.surfaces, g.meshes, reference, corner_flags(results[reference]), options);
  });
  for (size_t i = 0; i < results.size(); ++i) results[i].group_untangling = joint[i];
}

// Each model's quads reach for its tips (tips.h), last: after the group's
// untangling, which would bound its moves by where the vertices were before
// it, and with the half-way blends in view so none is left inverted.
void reach_group_tips(const std::vector<ModelInput>& models, std::vector<QuadrangulationResult>& results,
                      int reference, const TipOptions& options) {
  GroupMeshes g = group_meshes(results);
  std::vector<const TriMesh*> inputs;
  for (const ModelInput& m : models) inputs.push_back(&m.mesh);
  const std::vector<TipResult> reached = timed_for_group(results, "tips", [&] {
    return reach_tips_compatible(inputs, g.surfaces, g.meshes, reference, corner_flags(results[reference]), options);
  });
  for (size_t i = 0; i < results.size(); ++i) results[i].tips = reached[i];
}

// Quads inverted in each of a group's half-way blends, each pair once, in
// pair order (in the frame of its first model: a similarity does not change
// a quad's shape).
std::vector<int> inverted_per_blend(const std::vector<QuadMesh*>& meshes, int reference) {
  std::vector<int> inverted;
  for (size_t i = 0; i + 1 < meshes.size(); ++i) {
    const std::vector<RowMatrix3d> partners = detail::blend_partners(meshes, reference, i);
    for (size_t k = i; k < partners.size(); ++k) {  // partners[k] is model k + 1 for k >= i
      QuadMesh blend{0.5 * (meshes[i]->V + partners[k]), meshes[i]->Q};
      inverted.push_back(quad_quality(blend).inverted_quads);
    }
  }
  return inverted;
}

// The vertices whose rows differ between `before` and `after`, in regions
// joined by the quads they share: a region's moves change only its own
// quads, so each can be kept or put back alone.
std::vector<std::vector<int>> moved_regions(const QuadMesh& mesh, const RowMatrix3d& before, const RowMatrix3d& after) {
  std::vector<int> root(mesh.V.rows());
  std::iota(root.begin(), root.end(), 0);
  const auto find = [&](int v) { return detail::find_root(root, v); };
  const auto moved = [&](int v) { return before.row(v) != after.row(v); };
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q) {
    int first = -1;
    for (int k = 0; k < 4; ++k) {
      const int v = mesh.Q(q, k);
      if (!moved(v)) continue;
      if (first < 0) first = v;
      else root[find(v)] = find(first);
    }
  }
  std::map<int, std::vector<int>> regions;
  for (int v = 0; v < static_cast<int>(root.size()); ++v)
    if (moved(v)) regions[find(v)].push_back(v);
  std::vector<std::vector<int>> out;
  for (auto& [_, vertices] : regions) out.push_back(std::move(vertices));
  return out;
}

// V.row(v) = from.row(v) for the given rows.
void set_rows(RowMatrix3d& V, const RowMatrix3d& from, const std::vector<int>& rows) {
  for (int v : rows) V.row(v) = from.row(v);
}

// Each model's quads turned back on its own surface (unturn.h), last, the
// vertices alone (the face arrays stay equal). The moves are taken region by
// region (moved_regions), each kept only if no half-way blend (each pair's,
// as the add-on's morph shows it) has more inverted quads than before it,
// else put back: kept or refused whole, the man's at 10,000 quads (23 -> 4
// turned over) inverted up to 14 quads in a blend and none was kept. The
// alignments onto the reference move with any model, so all pairs are asked.
void turn_back_group(std::vector<QuadrangulationResult>& results, int reference, const TurnBackOptions& options) {
  GroupMeshes g = group_meshes(results);
  std::vector<int> inverted = inverted_per_blend(g.meshes, reference);
  const auto no_worse = [&](const std::vector<int>& now) {
    return std::equal(now.begin(), now.end(), inverted.begin(), std::less_equal<int>());
  };
  for (QuadrangulationResult& r : results) {
    RowMatrix3d& V = r.quads.mesh.V;
    const RowMatrix3d before = V;
    turn_back(r, options);
    if (r.turning_back.moves == 0) continue;
    // The blends' checks are this model's turning back too: timed with it.
    r.turning_back.turned_over_after = timed(r.timings, "untangle", [&] {
      const RowMatrix3d after = V;
      V = before;
      for (const std::vector<int>& region : moved_regions(r.quads.mesh, before, after)) {
        set_rows(V, after, region);
        std::vector<int> now = inverted_per_blend(g.meshes, reference);
        if (no_worse(now)) inverted = std::move(now);
        else set_rows(V, before, region);
      }
      return surface_facing(*r.polypipe.surface, r.quads.mesh).turned_over_quads;
    });
  }
}

// The group's quads from `segments`: each model's sampled, faired and
// untangled, then the group's untangling and tips.
void place_group_quads(const std::vector<ModelInput>& models, std::vector<QuadrangulationResult>& results,
                       int reference, const Eigen::VectorXi& segments, const QuadrangulateOptions& options,
                       const std::function<Progress(size_t)>& progress_of) {
  for (size_t i = 0; i < results.size(); ++i) {
    results[i].edge_segments = segments;
    for_model(models[i], [&] { sample_and_fair(results[i], options, progress_of(i)); });
  }
  untangle_group(results, reference, options.untangle);
  reach_group_tips(models, results, reference, options.tips);
}

// What one sampling made of a model: the fields sample_and_fair, the tips
// and turning back fill.
struct Sampling {
  Eigen::VectorXi edge_segments;
  ResampledMesh quads;
  FairingResult fairing;
  UntangleResult untangling, group_untangling;
  TipResult tips;
  TurnBackResult turning_back;
};

Sampling sampling_of(const QuadrangulationResult& r) {
  return {r.edge_segments, r.quads, r.fairing, r.untangling, r.group_untangling, r.tips, r.turning_back};
}

void restore(QuadrangulationResult& r, Sampling s) {
  r.edge_segments = std::move(s.edge_segments);
  r.quads = std::move(s.quads);
  r.fairing = s.fairing;
  r.untangling = s.untangling;
  r.group_untangling = s.group_untangling;
  r.tips = s.tips;
  r.turning_back = s.turning_back;
}

// Their sum over all pairs.
int inverted_in_blends(const std::vector<QuadrangulationResult*>& results, int reference) {
  std::vector<QuadMesh*> meshes;
  for (QuadrangulationResult* r : results) meshes.push_back(&r->quads.mesh);
  const std::vector<int> inverted = inverted_per_blend(meshes, reference);
  return std::accumulate(inverted.begin(), inverted.end(), 0);
}

// How a sampling of the models does: first how many models miss by more
// than the bound (adapt.h) and, while some do, the farthest miss (what the
// samplings are for: the quadruped group, all over, kept its lower miss),
// then its quads inverted, in the models and a group's half-way blends (a
// blend is a shape the morph shows), then how many models are over the RMS
// bound and, while some are, the largest RMS, then whether a quad is turned
// over on the surface (metrics.h), then the farthest miss.
struct SamplingScore {
  explicit SamplingScore(const AdaptOptions& options) : miss_bound(options.miss_bound), rms_bound(options.rms_bound) {}
  double miss_bound, rms_bound;
  int over_bound = 0;
  int inverted = 0;
  int over_rms = 0;
  double rms = 0;
  bool turned_over = false;
  double miss = 0;
  void add(const QuadrangulationResult& r, const ModelMisses& misses) {
    inverted += quad_quality(r.quads.mesh).inverted_quads;
    turned_over = turned_over || surface_facing(*r.polypipe.surface, r.quads.mesh).turned_over_quads > 0;
    const double own = misses.patches.size() ? misses.patches.maxCoeff() : 0.0;
    over_bound += own > miss_bound;
    miss = std::max(miss, own);
    over_rms += misses.rms > rms_bound;
    rms = std::max(rms, misses.rms);
  }
  bool operator<(const SamplingScore& o) const {
    const double missing = over_bound ? miss : 0, o_missing = o.over_bound ? o.miss : 0;
    const double above = over_rms ? rms : 0, o_above = o.over_rms ? o.rms : 0;
    return std::tie(over_bound, missing, inverted, over_rms, above, turned_over, miss) <
           std::tie(o.over_bound, o_missing, o.inverted, o.over_rms, o_above, o.turned_over, o.miss);
  }
};

// The models' quads sampled again, by `place(counts)`, from counts raised
// where any of them missed (counts_where_missed, shared by all: a group's
// face arrays stay equal), each sampling from the one before's misses, up to
// options.samplings in all; the one that scores best is kept.
template <typename Place>
void resample_where_missed(const std::vector<const ModelInput*>& models,
                           const std::vector<QuadrangulationResult*>& results, int reference,
                           const AdaptOptions& options, const SurfaceDistanceOptions& distance, Place&& place) {
  Eigen::MatrixX2d misses;
  const auto score = [&] {
    SamplingScore s(options);
    for (size_t i = 0; i < results.size(); ++i) {
      const ModelMisses own = misses_of(*models[i], *results[i], distance);
      s.add(*results[i], own);
      misses = i ? misses.cwiseMax(own.patches) : own.patches;
    }
    if (results.size() > 1) s.inverted += inverted_in_blends(results, reference);
    return s;
  };
  const auto snapshot = [&] {
    std::vector<Sampling> kept;
    for (const QuadrangulationResult* r : results) kept.push_back(sampling_of(*r));
    return kept;
  };
  SamplingScore best = score();
  std::vector<Sampling> kept;
  const QuadrangulationResult& any = *results.front();
  const Eigen::VectorXi original = any.edge_segments;
  for (int sampling = 1; sampling < options.samplings; ++sampling) {
    const Eigen::VectorXi again =
        counts_where_missed(any.partition.quad_edges, any.edge_segments, misses, options, original);
    if (again == any.edge_segments) break;
    if (kept.empty()) kept = snapshot();
    place(again);
    const SamplingScore s = score();
    if (s < best) best = s, kept.clear();
  }
  if (kept.empty()) return;
  for (size_t i = 0; i < results.size(); ++i) restore(*results[i], std::move(kept[i]));
}

}  // namespace

QuadrangulationResult quadrangulate(const ModelInput& model, const QuadrangulateOptions& options,
                                    const Progress& progress) {
  QuadrangulationResult r;
  r.polypipe = build_polypipe(model, options.polypipe, progress.sub(0.0, 0.05));
  const Progress rest = progress.sub(0.05, 1.0);
  cut_and_map(model, r, options, rest);
  r.edge_segments = timed(r.timings, "resample", [&] {
    return chord_segment_counts(r.partition.quad_edges, sampling_widths(r), options.resample);
  });
  const auto place_quads = [&](const Eigen::VectorXi& segments) {
    r.edge_segments = segments;
    sample_and_fair(r, options, rest);
    r.tips = timed(r.timings, "tips", [&] {
      return reach_tips(model.mesh, *r.polypipe.surface, r.quads.mesh, corner_flags(r), options.tips);
    });
    turn_back(r, options.turn_back);
  };
  for_model(model, [&] {
    place_quads(r.edge_segments);
    if (options.adapt.enabled && options.adapt.single_models) resample_where_missed({&model}, {&r}, 0, options.adapt, options.distance, place_quads);
    measure_and_finish(model, r, options, rest);
  });
  return r;
}

std::vector<QuadrangulationResult> quadrangulate_compatible(const std::vector<ModelInput>& models,
                                                            int reference,
                                                            const QuadrangulateOptions& options,
                                                            const Progress& progress) {
  const size_t n = models.size();
  std::vector<PolyPipeResult> polypipes =
      build_compatible_polypipes(models, reference, options.polypipe, progress.sub(0.0, 0.05));
  std::vector<QuadrangulationResult> results(n);
  const auto share = [&](size_t i, double a, double b) {
    return progress.sub(0.05 + 0.95 * (i + a) / n, 0.05 + 0.95 * (i + b) / n);
  };
  std::vector<Eigen::VectorXd> widths(n);
  for (size_t i = 0; i < n; ++i) {
    results[i].polypipe = std::move(polypipes[i]);
    cut_and_map(models[i], results[i], options, share(i, 0.0, kParameterizeEnd));
    widths[i] = sampling_widths(results[i]);
  }
  // One count per chord for the whole group keeps the face arrays equal.
  const Eigen::VectorXi segments = chord_segment_counts(
      results[reference].partition.quad_edges, group_chord_widths(widths, reference), options.resample);
  // A quad a model's own untangling leaves inverted is the group pass's to
  // open, with the blends (untangle_compatible), not pulled in there: that
  // changed which sampling won (humanoid five at 8000 quads: 8012 quads, not
  // 8000, the man's Hausdorff 0.672 -> 0.764 %, makehuman's 0.538 -> 0.662 %).
  QuadrangulateOptions in_group = options;
  in_group.untangle.pull_in = false;
  const auto place_quads = [&](const Eigen::VectorXi& counts) {
    place_group_quads(models, results, reference, counts, in_group, [&](size_t i) { return share(i, kParameterizeEnd, 1.0); });
  };
  place_quads(segments);
  if (options.adapt.enabled) {
    std::vector<const ModelInput*> inputs;
    std::vector<QuadrangulationResult*> outputs;
    for (size_t i = 0; i < n; ++i) inputs.push_back(&models[i]), outputs.push_back(&results[i]);
    resample_where_missed(inputs, outputs, reference, options.adapt, options.distance, place_quads);
  }
  // Turned back once, after the samplings are scored: turning back inside each
  // sampling changed which one won (humanoid five at 8000 quads: the 7920-quad
  // one, armadillo's RMS 0.1074 -> 0.1055 % but the man's Hausdorff 0.672 -> 0.701 %).
  turn_back_group(results, reference, options.turn_back);
  for (size_t i = 0; i < n; ++i)
    for_model(models[i], [&] { measure_and_finish(models[i], results[i], options, share(i, kParameterizeEnd, 1.0)); });
  for (size_t i = 0; i < n; ++i)
    if (results[i].quads.mesh.Q != results[reference].quads.mesh.Q)
      throw Error("internal error: the quad mesh of model '" + models[i].name +
                  "' is not compatible with the reference's");
  return results;
}

QualityReport measure_quad_mesh(const TriMesh& input, const QuadMesh& quads, int expected_genus,
                                const SurfaceDistanceOptions& distance,
                                const SurfaceQuery* input_surface) {
  // Without an index of the input, one is built here for both the distances and the facing.
  std::optional<SurfaceQuery> own;
  const SurfaceQuery& surface = input_surface ? *input_surface : own.emplace(input);
  QualityReport q;
  q.quad_mesh = quad_mesh_stretch(quads);
  q.distance = surface_distance(input, surface, quads, distance);
  q.quads = quad_quality(quads);
  q.facing = surface_facing(surface, quads);
  q.validity = validity(quads, expected_genus);
  q.validity.turned_over_quads = q.facing.turned_over_quads;
  return q;
}

QualityReport measure(const TriMesh& input, const QuadrangulationResult& r,
                      const SurfaceDistanceOptions& distance) {
  QualityReport q = measure_quad_mesh(input, r.quads.mesh, r.polypipe.genus, distance, r.polypipe.surface.get());
  const SurfacePartition& p = r.partition;
  const HomeTriangles& home = r.home;
  const Eigen::Index count = static_cast<Eigen::Index>(home.size());
  RowMatrix3d V3(3 * count, 3);
  RowMatrix2d UV(3 * count, 2);
  RowMatrix3i F(count, 3);
  Eigen::VectorXi patch(count);
  for (Eigen::Index t = 0; t < count; ++t) {
    patch(t) = static_cast<int>(home[t].first);
    const PatchChart& chart = r.parameterization.charts[home[t].first];
    const Eigen::Index k = home[t].second;
    for (int j = 0; j < 3; ++j) {
      V3.row(3 * t + j) = p.mesh.V.row(chart.F(k, j));
      UV.row(3 * t + j) << chart.UV(k, 2 * j), chart.UV(k, 2 * j + 1);
      F(t, j) = static_cast<int>(3 * t + j);
    }
  }
  q.parameterization = parameterization_stretch(V3, UV, F, patch);
  return q;
}

}  // namespace polypipe
