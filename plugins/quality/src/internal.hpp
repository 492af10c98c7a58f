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
/// Normals of each finger's cone facets through the apex and of its cap (lambda <= fbar), in
/// w coordinates: cheap, always-valid probe directions for upper bounds on s.
std::vector<Vec6> finger_facet_probes(const GraspGeometry& g);

/// Local descent of f(n) = h_C'(n) - h_E(n) over unit n, from the best of `starts`: steps along
/// the sphere against f's gradient (the difference of the two support points), longer after a
/// decrease, halved after a rise. Every f(n) is >= s (s = min over unit n of f), so Below (some
/// f(n) < stop_below) proves s < stop_below, in a few dozen support queries where the search for
/// s needs hundreds; f is a difference of convex functions, so a descent may also end in a local
/// minimum above stop_below: Failed, with the smallest f found. `points`: steps taken.
EpaResult descend_contact_set(const GraspGeometry& g, const std::vector<Vec6>& starts, double stop_below, int max_steps);
/// P = conv(W_1 U W_2), E = {0} (eps_L1).
EpaResult epa_union(const GraspGeometry& g);

/// One finger's 24 canonical base vertices (1, +-e_a, +-e_b) as columns: d * 6 + e, d over
/// (+t, -t, +b, -b), e over (+u, -u, +t, -t, +b, -b) (geometry.cpp).
const Eigen::Matrix<double, 6, 24>& canonical_base();

}  // namespace pilegrasp::quality::detail
