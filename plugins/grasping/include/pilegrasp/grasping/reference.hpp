#pragma once
// Unoptimised reference paths of the grasping library, kept for the equivalence tests and the
// benchmark (not for pipelines): they give the same results as the public functions, slower.
#include <pilegrasp/grasping/grasping.hpp>

namespace pilegrasp::grasping::detail {

/// rank_by_interference with one GEOS query per candidate pad and object (prepared
/// intersects, then the prepared-boundary distance or the penetration depth), as first
/// written. The public function skips the GEOS queries whose answer cannot lower a pad's
/// score (envelope bounds on boundary chunks) and must agree with this one within 1e-9 m.
ObjectRanking rank_by_interference_reference(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                             const InterferenceOptions& options = {});

/// apply_finger_collision_filter with one GEOS prepared intersects per candidate pad and object
/// and its own scene shapes, as first written. The public function decides most pads by
/// envelopes and CGAL point-in-polygon tests where those are exact, on the per-frame cached
/// geometry, and must reject the same hypotheses with the same reasons.
int apply_finger_collision_filter_reference(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                            const FingerCollisionOptions& options = {});

/// Whether each point lies in the material of `object` (closed: boundary included), as the frame
/// geometry answers it for the filter and the ranker (a per-object grid decided once, CGAL
/// point-in-polygon only near the boundary; `grid` true), or as CGAL answers it from the rings
/// alone (`grid` false). The two must agree everywhere: for the grid's tests.
std::vector<bool> in_material(const DetectedObject& object, const std::vector<Eigen::Vector2d>& points, bool grid);

/// Writes `v` with `precision` (0..6) digits after the point, exactly as std::to_chars (and
/// printf's "%.Nf") does: the exact binary value rounded to nearest, ties to even, a minus sign
/// on every negative value (also when it rounds to zero). Needs `out` to hold 32 characters;
/// returns the end. |v| >= 1e9, NaN and infinities are handed to std::to_chars (and a value too
/// large for 31 characters of fixed-point text gets its shortest form instead). For the filters'
/// reasons, thousands per plan: integer arithmetic, no formatting library.
char* write_fixed(char* out, double v, int precision);

/// Frees this thread's cached frame geometry. The interference ranker calls it when done: it
/// runs last in a plan, so every plan builds its frame's geometry afresh (a new frame usually
/// differs anyway, and a benchmark that plans one frame repeatedly times what a first plan
/// costs). A benchmark of the filters alone calls it between iterations for the same reason.
void release_scene_geometry();

/// How many times this thread built a frame's shared geometry (the finger-collision filter and
/// the interference ranker share one per scene): for the cache's tests.
int scene_geometry_builds();

}  // namespace pilegrasp::grasping::detail
