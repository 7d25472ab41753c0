#include "polypipe/report.h"

#include <nlohmann/json.hpp>

#include "polypipe/topology.h"

namespace polypipe {

namespace {
using nlohmann::json;

json polypipe_json(const PolyPipeResult& r) {
  const PolyPipe& p = r.polypipe;
  const TopologyReport t = analyze_topology(p.Q, static_cast<int>(p.V.rows()));
  int hinges = 0;
  for (const auto& part : p.parts) hinges += part.kind == PolyPipePart::Kind::Hinge;
  return {{"model", r.model},
          {"mesh_genus", r.genus},
          {"skeleton",
           {{"bones", r.skeleton.bones.size()},
            {"nodes", r.skeleton.nodes.size()},
            {"arcs", r.skeleton.arcs.size()},
            {"rings", r.skeleton.rings}}},
          {"polypipe",
           {{"vertices", p.V.rows()},
            {"quads", p.Q.rows()},
            {"edges", t.num_edges},
            {"euler", t.euler},
            {"genus", t.genus()},
            {"closed", t.closed()},
            {"manifold", t.manifold()},
            {"hinges", hinges},
            {"pipes", static_cast<int>(p.parts.size()) - hinges}}},
          {"timings_seconds", r.timings}};
}

json stretch_json(const StretchResult& s) {
  return {{"l2", s.l2},
          {"l2_normalized", s.l2_normalized},
          {"linf", s.linf},
          {"within_patches", s.within_patches},
          {"patch_areas", s.patch_areas},
          {"flipped_triangles", s.flipped},
          {"degenerate_triangles", s.degenerate}};
}

json quality_json(const QualityReport& q) {
  const auto& d = q.distance;
  const auto& v = q.validity;
  return {{"parameterization_stretch", stretch_json(q.parameterization)},
          {"quad_mesh_stretch", stretch_json(q.quad_mesh)},
          {"distance",
           {{"hausdorff", d.hausdorff},
            {"rms", d.rms},
            {"hausdorff_relative", d.hausdorff_relative},
            {"rms_relative", d.rms_relative},
            {"bounding_box_diagonal", d.diagonal}}},
          {"quads",
           {{"mean_angle_deviation_degrees", q.quads.mean_angle_deviation},
            {"min_angle_degrees", q.quads.min_angle},
            {"max_angle_degrees", q.quads.max_angle},
            {"min_scaled_jacobian", q.quads.min_scaled_jacobian},
            {"inverted_quads", q.quads.inverted_quads},
            {"turned_over_quads", q.facing.turned_over_quads},
            {"irregular_vertices", q.quads.irregular_vertices}}},
          {"validity",
           {{"valid", v.valid()},
            {"closed", v.closed},
            {"manifold", v.manifold},
            {"oriented", v.oriented},
            {"components", v.components},
            {"genus", v.genus},
            {"expected_genus", v.expected_genus}}}};
}
// "worst" and "poor" count the half-way blends too after a group's untangling.
json untangle_json(const UntangleResult& u) {
  return {{"sweeps", u.sweeps},
          {"moves", u.moves},
          {"poor_quads_before", u.poor_before},
          {"poor_quads_after", u.poor_after},
          {"worst_scaled_jacobian_before", u.worst_before},
          {"worst_scaled_jacobian_after", u.worst_after},
          {"turned_over_quads_before", u.turned_over_before},
          {"turned_over_quads_after", u.turned_over_after}};
}
json turn_back_json(const TurnBackResult& t) {
  return {{"passes", t.passes},
          {"moves", t.moves},
          {"turned_over_quads_before", t.turned_over_before},
          {"too_many_turned_over", t.too_many},
          {"turned_over_quads_after", t.turned_over_after}};
}
// Distances in mean quad edge lengths (tips.h).
json tips_json(const TipResult& t) {
  return {{"candidates", t.candidates},
          {"moved", t.moved},
          {"refused", t.refused},
          {"worst_distance_before_edges", t.worst_before},
          {"worst_distance_after_edges", t.worst_after}};
}
}  // namespace

std::string polypipe_report_json(const PolyPipeResult& result) {
  return polypipe_json(result).dump(2);
}

std::string quality_report_json(const QualityReport& report) { return quality_json(report).dump(2); }

std::string quadrangulation_report_json(const QuadrangulationResult& r) {
  json j = polypipe_json(r.polypipe);
  j["quad_mesh"] = {{"vertices", r.quads.mesh.V.rows()}, {"quads", r.quads.mesh.Q.rows()}};
  j["metrics"] = quality_json(r.metrics);
  j["untangling"] = untangle_json(r.untangling);
  j["turning_back"] = turn_back_json(r.turning_back);
  if (r.group_untangling.sweeps > 0) j["group_untangling"] = untangle_json(r.group_untangling);
  j["tips"] = tips_json(r.tips);
  j["timings_seconds"] = r.timings;
  return j.dump(2);
}

}  // namespace polypipe
