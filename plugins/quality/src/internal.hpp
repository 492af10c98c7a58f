#pragma once
// Internal entry points shared by the index code and the two hull back-ends.
#include <pilegrasp/quality/quality.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pilegrasp::quality::detail {

/// Qhull hull of 6-D points with the spec's option chain (Qt Qx -> Q12 -> QJ + polish).
/// Returns raw outward unit normals (offsets not yet repaired) and the options used.
/// Throws std::runtime_error when every option fails.
HalfSpaces qhull_facets(const Mat6X& points);

/// Exact facet-normal superset of C' = A_1 + A_2 from pairs of per-finger faces (fast method).
std::vector<Vec6> minkowski_facet_normals(const GraspGeometry& g);
/// Exact facet-normal superset of conv(W_1 U W_2) (fast eps_L1).
std::vector<Vec6> union_facet_normals(const GraspGeometry& g);

int numeric_rank(const Eigen::MatrixXd& m);

}  // namespace pilegrasp::quality::detail
