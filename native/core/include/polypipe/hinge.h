// Hinge polyhedra at skeleton nodes of valence >= 3 (Yao, Chu, Ju, Lee 2009,
// "Compatible quadrangulation by sketching", section "Hinge Construction").
//
// A hinge starts as a box around the node whose two end faces belong to the
// node's axis arcs. Every other arc is intersected with the box; each face
// met by more than one arc is split 1-to-5 (quintic subdivision: an inner quad
// at scale h about the face's centroid and four trapezoids) with the h that
// spreads the arcs best, until every face meets at most one arc. Subdivision
// never splits an edge, so the hinge stays a closed quad mesh.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "polypipe/frame.h"
#include "polypipe/skeleton.h"

namespace polypipe {

struct HingeOptions {
  // Half-length over half-width of the idealized box: arcs within about
  // atan(1 / aspect) of the axis meet an end face, the others a side face.
  double box_aspect = 2.0;
  // Range for the inner-quad scale h of quintic subdivision.
  double min_h = 0.2;
  double max_h = 0.8;
  // Subdivision levels before arcs are declared inseparable.
  int max_depth = 8;
  // Box corners turned about the axis towards the arcs of their two side
  // faces: by this share of the mean of the faces' turns (a face's turn: the
  // angle from its normal to the mean direction of the arcs meeting it, 0
  // where none does). 1 makes each corner bisect the directions its faces
  // are met from. 0 (default) keeps the corners at the square's 45 degrees.
  // The camel's legs leave its chest and hips sideways and down, 33 degrees
  // below their faces' centres; the pipe face under each leg then runs from
  // the flank under the leg to its inner side and samples into pleats turned
  // over on the surface. 1.5 turns them back (docs/polypipe.md, *Box corners
  // turned towards the legs*); not the default since it moves every model's
  // hinge corners (man at 10,000 quads: 1 inverted quad at 1.5).
  double corner_turn_share = 0.0;
};

// A vertex of the hinge: one of the 8 box corners, or a vertex made by
// subdivision, given by its box face and coordinates in that face's square.
struct HingeVertex {
  int corner = -1;                        // 0..7 for box corners, else -1
  int box_face = -1;                      // for subdivision vertices
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  Eigen::Vector2d center_uv = Eigen::Vector2d::Zero();  // centroid of the split face
  int anchor_slot = -1;  // arc slot whose neighbouring node the vertex is placed around
};

// The combinatorial structure of one hinge. Arc slots index the node's
// incident arcs (SkeletonNode::arcs); slot order is the same for every model
// of a compatible group, so one layout serves all of them.
struct HingeLayout {
  std::vector<HingeVertex> vertices;
  std::vector<std::array<int, 4>> faces;  // hinge-local vertex ids, CCW from outside
  std::vector<int> face_slot;             // per face: the arc slot it meets, or -1
  std::vector<int> slot_face;             // per slot: its face
  std::vector<int> slot_box_face;         // per slot: box face the arc meets
  std::vector<Eigen::Vector2d> slot_uv;   // per slot: where it meets it
  int subdivisions = 0;
};

// Orientation of the hinge box at a node: z runs from the second axis arc to
// the first; x is the side-face normal.
struct HingeFrame {
  Eigen::Vector3d x, y, z;
};

// Frame of a reference hinge: x along the principal direction (PCA) of the
// non-axis arcs projected onto the plane orthogonal to the axis.
HingeFrame principal_hinge_frame(const Skeleton& skeleton, int node);

// Frame for another model of a group: the rotation about its own axis that
// best aligns its arcs with where the reference layout has them.
HingeFrame aligned_hinge_frame(const Skeleton& skeleton, int node, const HingeLayout& reference,
                               const HingeOptions& options);

// Builds the layout by intersecting arcs with the box and subdividing.
// Throws SkeletonError if arcs cannot be separated (same direction).
HingeLayout build_hinge_layout(const Skeleton& skeleton, int node, const HingeFrame& frame,
                               const HingeOptions& options);

// Where to project a hinge vertex from: a point on the skeleton and a direction.
struct ProjectionRay {
  Eigen::Vector3d center;
  Eigen::Vector3d direction;
};

// Box corners are placed on the square at the neighbouring node of their axis
// arc, subdivision vertices on the square at their anchor arc's neighbour
// node, as in the paper; each is then projected radially from that node.
std::vector<ProjectionRay> hinge_projection_rays(const Skeleton& skeleton, int node,
                                                 const HingeFrame& frame,
                                                 const HingeLayout& layout,
                                                 const HingeOptions& options);

}  // namespace polypipe
