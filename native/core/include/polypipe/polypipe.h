// The poly-pipe: a closed, quad-only base complex inflated from the skeleton
// (Yao, Chu, Ju, Lee 2009, "Compatible quadrangulation by sketching",
// section "Poly-pipe Construction"). One hinge per node of valence >= 3, one
// pipe of square cross-sections per path between them; a pipe and a hinge
// share the hinge's face for that arc, so the union is one closed surface
// whose genus is the skeleton's number of rings.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "polypipe/hinge.h"
#include "polypipe/mesh.h"
#include "polypipe/progress.h"
#include "polypipe/skeleton.h"
#include "polypipe/surface.h"

namespace polypipe {

struct PolyPipeOptions {
  // Joints closer than this fraction of the mesh's bounding-box diagonal are
  // one node.
  double merge_tolerance = 0.005;
  // Pipe faces along a bone are made about this many times as long as they
  // are wide, by adding cross-sections between joints (0: squares only at
  // the artist's joints, as in the paper). Cross-sections are spaced by the
  // local width, so few sit where a limb's bone still runs inside the body.
  double pipe_segment_aspect = 1.0;
  // ...but never shorter than this many local mesh edge lengths: on a strand
  // thinner than the mesh's triangles (a tail) squares as long as they are
  // wide put several corners on each triangle, and the partition then spends
  // its time refining around them.
  double min_segment_edges = 2.0;
  int max_pipe_segments = 64;  // per bone piece
  HingeOptions hinge;
};

// What in the skeleton a face of the poly-pipe comes from.
struct PolyPipePart {
  enum class Kind { Hinge, Pipe };
  Kind kind;
  int node = -1;          // the hinge's node
  std::vector<int> arcs;  // the pipe's arcs, in order
};

// The structure shared by all models of a compatible group: hinge layouts
// and the quarter turns with which pipes meet their far ends.
struct PolyPipeLayout {
  std::map<int, HingeLayout> hinges;  // by node
  std::vector<int> pipe_end_shifts;   // per pipe, in construction order
  std::map<int, int> arc_segments;    // per pipe arc: cross-sections it is cut into
};

struct PolyPipe {
  RowMatrix3d V;            // #V by 3  vertices, on the model surface
  RowMatrix4i Q;            // #Q by 4  quads, CCW from outside
  RowMatrix3d centers;      // #V by 3  skeleton point each vertex is projected from
  RowMatrix3d directions;   // #V by 3  unit projection directions
  Eigen::VectorXi surface_face;   // #V  triangle of the model each vertex lies on
  RowMatrix3d barycentric;        // #V by 3  its weights on that triangle
  Eigen::VectorXi face_part;      // #Q  index into parts
  std::vector<PolyPipePart> parts;
};

struct PolyPipeResult {
  std::string model;
  int genus = 0;
  Skeleton skeleton;
  PolyPipeLayout layout;
  std::map<int, HingeFrame> hinge_frames;  // by node
  PolyPipe polypipe;
  // The model's surface index, built once here and reused by the later
  // stages (partition, metrics) of the same model.
  std::shared_ptr<const SurfaceQuery> surface;
  std::map<std::string, double> timings;   // seconds per stage
};

struct ModelInput {
  std::string name;
  TriMesh mesh;
  std::vector<Bone> bones;
  // Feature alignment (paper, Fig. 8): poly-pipe vertex index -> where the
  // artist put it. Each is snapped to the closest surface point and used
  // instead of its radial projection; indices follow the reference's layout,
  // so the same index means the same vertex on every model of a group.
  std::map<int, Eigen::Vector3d> placed_vertices;
};

// Validates the mesh and skeleton (MeshError, SkeletonError), then builds the
// poly-pipe (Error naming the model for a placed vertex index it lacks). With `reference`, its layout is used instead of a new one (the
// skeleton must already be matched to the reference's).
PolyPipeResult build_polypipe(const ModelInput& model, const PolyPipeOptions& options = {},
                              const Progress& progress = {});

// All models with the hinge layouts and pipe shifts of models[reference], so
// every result has the same Q. Throws CompatibilityError naming the model and
// bone when skeletons differ.
std::vector<PolyPipeResult> build_compatible_polypipes(const std::vector<ModelInput>& models,
                                                       int reference,
                                                       const PolyPipeOptions& options = {},
                                                       const Progress& progress = {});

}  // namespace polypipe
