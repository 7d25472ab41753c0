// The whole method: skeleton -> poly-pipe -> surface partition ->
// parameterization -> semi-regular quad mesh -> metrics, for one model or a
// compatible group (Yao, Chu, Ju, Lee 2009, "Compatible quadrangulation by
// sketching"). Each stage lives in its own header; this one only chains them.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "polypipe/adapt.h"
#include "polypipe/fair.h"
#include "polypipe/metrics.h"
#include "polypipe/parameterize.h"
#include "polypipe/partition.h"
#include "polypipe/polypipe.h"
#include "polypipe/progress.h"
#include "polypipe/resample.h"
#include "polypipe/tips.h"
#include "polypipe/untangle.h"
#include "polypipe/unturn.h"

namespace polypipe {

struct QuadrangulateOptions {
  PolyPipeOptions polypipe;
  PartitionOptions partition;
  ParameterizeOptions parameterize;
  ResampleOptions resample;
  FairingOptions fairing;
  UntangleOptions untangle;
  TurnBackOptions turn_back;  // last, after the tips (unturn.h; in a group after the samplings, where the blends allow)
  TipOptions tips;  // after untangling (in a group, after the group's)
  AdaptOptions adapt;  // after the tips: sampled again where the quads missed
  bool compute_metrics = true;
  SurfaceDistanceOptions distance;
};

// The figures of ../shared/metrics.md for one model.
struct QualityReport {
  StretchResult parameterization;  // each surface triangle against its patch's square
  StretchResult quad_mesh;         // each output quad against the unit square
  SurfaceDistanceResult distance;  // output quads against the input surface
  QuadQualityResult quads;
  SurfaceFacingResult facing;      // output quads against the input surface's normals
  ValidityReport validity;
};

struct QuadrangulationResult {
  PolyPipeResult polypipe;
  SurfacePartition partition;
  Parameterization parameterization;
  HomeTriangles home;             // each surface triangle once, in its chart
  Eigen::VectorXi edge_segments;  // #E  segments per poly-pipe edge
  ResampledMesh quads;             // sampled, then faired on the surface
  FairingResult fairing;
  UntangleResult untangling;        // the model's own quads
  UntangleResult group_untangling;  // in a group, again with the half-way blends (untangle.h)
  TipResult tips;                   // the tips reached (tips.h)
  TurnBackResult turning_back;      // then the quads turned over turned back (unturn.h; in a group moves counts those put back too)
  QualityReport metrics;           // filled when compute_metrics
  std::map<std::string, double> timings;  // seconds per stage
};

QuadrangulationResult quadrangulate(const ModelInput& model,
                                    const QuadrangulateOptions& options = {},
                                    const Progress& progress = {});

// All models share the reference's poly-pipe structure and one set of chord
// segment counts (from the models' mean edge lengths), so every output has
// the same quads. After each model's own untangling, the group is untangled
// with the half-way blends of every pair of models (untangle_compatible),
// then each model's quads reach for its tips with those blends in view
// (reach_tips_compatible). With options.adapt, the counts are then raised
// where any model's quads miss its surface and all of it is done once more.
// Last, each model's quads are turned back on its surface (turn_back_quads),
// region by region, each kept only if no half-way blend gains inverted quads.
std::vector<QuadrangulationResult> quadrangulate_compatible(
    const std::vector<ModelInput>& models, int reference,
    const QuadrangulateOptions& options = {}, const Progress& progress = {});

// The figures of any quad mesh, from any remesher, against the input surface:
// quad-mesh stretch, distance, quad quality and validity for `expected_genus`
// (`parameterization` stays empty: a foreign mesh has none). measure() uses it,
// and the QuadriFlow benchmark scores both tools' outputs with it alike.
// `input_surface`, if given, is an index of `input` built earlier.
QualityReport measure_quad_mesh(const TriMesh& input, const QuadMesh& quads, int expected_genus,
                                const SurfaceDistanceOptions& distance = {},
                                const SurfaceQuery* input_surface = nullptr);

// The metrics of one result (used by quadrangulate when compute_metrics).
QualityReport measure(const TriMesh& input, const QuadrangulationResult& result,
                      const SurfaceDistanceOptions& distance = {});

}  // namespace polypipe
