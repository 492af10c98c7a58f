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

}  // namespace pilegrasp::grasping::detail
