// Sampling the parameterized patches into one semi-regular quad mesh. Edge
// segment counts are chosen per chord (strip of quads joined through
// opposite edges), so neighbouring patches agree on every shared edge.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "polypipe/mesh.h"
#include "polypipe/parameterize.h"
#include "polypipe/partition.h"

namespace polypipe {

struct ResampleOptions {
  // Wanted number of output quads (used when target_edge_length is 0).
  int target_quads = 8000;
  // Wanted edge length in mesh units; overrides target_quads when > 0.
  double target_edge_length = 0.0;
};

// Chords of a quad layout.  Q #Q by 4, quad_edges #Q by 4 (as in
// SurfacePartition). Result: #E chord id of each edge.
Eigen::VectorXi chords(const RowMatrix4i& quad_edges, int num_edges);

// Per edge, the surface width of its chord: the area-weighted geometric mean,
// over the chord's patches, of each patch's width along that edge
// (PatchExtent::width). Counts from it keep quads near square in the wide and
// the narrow patches of a chord alike, in the least-squares sense of log
// aspect; the boundary curves alone under-sample patches that bulge between
// them (a hand beyond its wrist, a chest between its shoulders). A chord with
// no measured patch keeps the mean of its `fallback` lengths (#E).
//   result #E  (equal along each chord)
Eigen::VectorXd chord_widths(const RowMatrix4i& quad_edges, const PatchExtent& extents,
                             const Eigen::VectorXd& fallback);

// The widths a compatible group is sampled by: each model's chord widths
// (#E, chord_widths) over their mean, so no model's units outweigh the
// others' (CGAL's armadillo is 200 times the man's size), quadratic mean over
// the models, back in the reference's units (a target edge length means the
// reference's). Quadratic, not geometric: a chord that is wide on one model
// only (the camel's legs, the bears' thighs) keeps more of its samples; at the
// same total the quadruped group's summed RMS distance went down (docs/fixtures.md).
Eigen::VectorXd group_chord_widths(const std::vector<Eigen::VectorXd>& widths, int reference);

// Segments per edge (equal along a chord) from edge lengths (#E; for a group
// of models group_chord_widths), at least 1 each.
Eigen::VectorXi chord_segment_counts(const RowMatrix4i& quad_edges,
                                     const Eigen::VectorXd& edge_lengths,
                                     const ResampleOptions& options);

struct ResampledMesh {
  QuadMesh mesh;
  Eigen::VectorXi quad_patch;  // #Q_out  poly-pipe quad each output quad lies in
};

// Grid points of each patch are located in its chart and interpolated on the
// surface; points on shared edges and corners are made once, so the mesh is
// welded.
ResampledMesh resample(const SurfacePartition& partition, const Parameterization& param,
                       const Eigen::VectorXi& edge_segments);

}  // namespace polypipe
