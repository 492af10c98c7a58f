#pragma once
// Two-finger grasp geometry of the paper's §4.2-4.3 (Fig. 4): parallel-line hypotheses over the
// top-view contour, stroke / finger-collision / reachability / friction-cone filters and the
// interference ranking. Every polygon operation (intersection, distance, penetration) is done
// by GEOS in the .cpp files; this header stays free of GEOS types.
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/types.hpp>

#include <array>
#include <string>
#include <vector>

namespace pilegrasp::grasping {

struct ParallelLinesOptions {
  double line_spacing = 0.005;         ///< m between neighbouring lines of one pattern
  double angle_step_deg = 10.0;        ///< pattern directions 0, step, ... < 180 deg
  double grasp_depth = 0.02;           ///< m below the object's top where the pads close
  double min_finger_clearance = 0.005; ///< m, pad bottom never lower than this above the table
  double object_density = 500.0;       ///< kg/m^3, mass = density x estimated volume
};

/// Hypotheses of one object, deterministic (angle, then line, then pair order along the line).
/// Throws InputError naming the object and field for a polygon with < 3 vertices, non-finite
/// coordinates, zero area, or a negative/non-finite volume or top height.
std::vector<GraspHypothesis> sample_parallel_lines(const DetectedObject& object,
                                                   const ParallelLinesOptions& options);

/// The opening the pads' placement needs: the grasp's width plus `approach_clearance` each side.
/// (Inline: the ranker asks it of every hypothesis twice.)
inline double opening_width(const GraspHypothesis& grasp, const GripperDescription& gripper) {
  return grasp.width_m + 2 * gripper.approach_clearance;
}

/// min_stroke <= width and opening_width <= max_stroke: the paper's 85 mm test, with the pads'
/// clearance (fingers that cannot open clear of the contacts land on the object's rim).
inline bool within_stroke(const GraspHypothesis& grasp, const GripperDescription& gripper) {
  return opening_width(grasp, gripper) <= gripper.max_stroke && grasp.width_m >= gripper.min_stroke;
}

/// Rejects (with reason "stroke: ...") every not-yet-rejected hypothesis outside the stroke.
/// Returns the number it rejected.
int apply_stroke_filter(const GripperDescription& gripper, std::vector<GraspHypothesis>& hypotheses);

/// Footprints (table-frame XY, counter-clockwise) of the two finger pads, each placed
/// `approach_clearance` outside its contact along the closing direction and reaching
/// `opening_margin` beyond its own thickness (where the opened finger descends); the pads'
/// bottom is at the grasp height. footprints[0] belongs to contact 1.
struct FingerPads {
  std::array<Polygon2d, 2> footprints;
  double bottom_z = 0.0;
};
FingerPads finger_pads(const GraspHypothesis& grasp, const GripperDescription& gripper);

struct FingerCollisionOptions {
  /// Also reject pads that land on the grasped object's own material (non-convex shapes).
  /// Off by default: the paper tests against neighbouring objects only.
  bool include_own_object = false;
  /// m. The own-object test rejects a pad only where the grasped object reaches more than this
  /// into it (the pad with each side moved inwards by the tolerance meets the object's polygon)
  /// or buries a pad corner deeper than this (the corner lies in the polygon farther than the
  /// tolerance from its contour): contour detail from the segmentation (a straight side traced
  /// as a staircase, mask noise) that enters a pad less deeply is not a bulge the pad lands on.
  /// At half a pad side or more no inset pad is left and only the corners are tested. 1 mm by
  /// default.
  double own_object_tolerance = 0.001;
};
/// Rejects ("finger_collision: finger K overlaps object N (penetration P m)") hypotheses whose
/// pad footprint meets the polygon of an object rising above the pad bottom.
int apply_finger_collision_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                  const FingerCollisionOptions& options = {});

struct FieldOfViewOptions {
  /// px. Pads must project at least this far inside the image border.
  double border_px = 2.0;
};
/// Rejects ("field_of_view: finger K descends outside the camera's view") hypotheses whose pad
/// footprint, at its bottom or at the top of its length, projects outside the image: the scene
/// there is unobserved (an object cut by the image border is larger than its contour). Needs
/// scene.frame with its camera_to_table; without one it rejects nothing.
int apply_field_of_view_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                               const FieldOfViewOptions& options = {});

/// Rejects ("reachability: ...") hypotheses whose top-down tool pose (grasp_tool_pose)
/// scene.reachable refuses. Without scene.reachable nothing is rejected.
int apply_reachability_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses);

struct FrictionConeOptions {
  /// The limit is atan(friction_coefficient) minus this margin.
  double angle_margin_deg = 0.0;
};
/// Rejects ("friction_cone: ...") hypotheses where a flat pad's push (along the closing
/// direction) leaves the Coulomb cone of a contact: angle(-u_i, push_i) > atan(mu).
int apply_friction_cone_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                               const FrictionConeOptions& options = {});

struct InterferenceOptions {
  /// m. Pad clearances are capped at this value: beyond it a pad is free anyway, and an
  /// object with no neighbour above its finger bottom needs a finite score.
  double max_clearance_score = 0.1;
};

/// Fig. 4. Sets interference_score on every in-stroke hypothesis, rejected or not: the
/// signed distance of its pads to the other objects rising above the pad bottom (smallest
/// clearance in m, or minus the largest penetration depth when a pad overlaps an object),
/// capped at max_clearance_score. Returns the interference matrix, the global scores (mean
/// score x row sum) and the decreasing-score order; objects without an in-stroke hypothesis
/// get a NaN global score and come last, in scene order.
ObjectRanking rank_by_interference(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                   const InterferenceOptions& options = {});

/// Distance (m) between two objects' polygons (holes included); 0 when they touch or overlap.
double object_distance(const DetectedObject& a, const DetectedObject& b);

}  // namespace pilegrasp::grasping
