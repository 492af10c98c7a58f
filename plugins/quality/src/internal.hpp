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

/// Expanding-polytope search (epa.cpp): min over unit n of h_P(n) - h_E(n), certified by an inner
/// hull. Converged: `value` is exact (support-repaired, within 1e-10 of the scale); Below: some
/// direction gave value < stop_below (s < stop_below proven); Failed: use the enumeration.
struct EpaResult {
  enum Status { Failed, Converged, Below } status = Failed;
  double value = kInf;   ///< min over queried directions of h_P(n) - h_E(n) (an upper bound, exact when converged)
  double lower = -kInf;  ///< inner-hull margin (a lower bound when E lies in P)
  Vec6 normal = Vec6::Zero();
  int points = 0;
  int facets_created = 0;
};
/// P = C', E = the task box; `seeds`: warm-start directions (e.g. neighbours' binding normals).
/// `inner` (optional), filled when converged with value < 0: the facets of the final inner hull Q
/// (conv of support points of C', so Q is a subset of C').
EpaResult epa_contact_set(const GraspGeometry& g, const std::vector<Vec6>& seeds, double stop_below,
                          HalfSpaces* inner = nullptr);
/// P = conv(W_1 U W_2), E = {0} (eps_L1).
EpaResult epa_union(const GraspGeometry& g);

/// One finger's 24 canonical base vertices (1, +-e_a, +-e_b) as columns: d * 6 + e, d over
/// (+t, -t, +b, -b), e over (+u, -u, +t, -t, +b, -b) (geometry.cpp).
const Eigen::Matrix<double, 6, 24>& canonical_base();

}  // namespace pilegrasp::quality::detail
