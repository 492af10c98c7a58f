#pragma once
// Grasp robustness indices (paper §4.4; ../shared/notes/quality-indices.md is the spec).
// Everything here works in homogenised wrench coordinates w = (f, n/rho), in newtons.
#include <pilegrasp/types.hpp>

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace pilegrasp::quality {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

inline constexpr double kInf = std::numeric_limits<double>::infinity();

enum class BoxFrame { World, Grasp };
enum class Method { Fast, QhullReference };

/// Soft-finger contact model (spec §3): fbar, mu_f, mu_n.
struct ContactModel {
  double max_grip_force = 200.0;             ///< N per finger (fbar)
  double friction_coefficient = 0.6;         ///< mu_f
  double moment_friction_coefficient = 0.012;///< m (mu_n), see spec §3.3
  Eigen::Vector3d vertical{0.0, 0.0, 1.0};   ///< unit "up"
};

/// Task wrench box E (spec §2), in N and N*m before homogenisation.
struct WrenchBox {
  Vec6 center = Vec6::Zero();
  bool center_is_weight = false;  ///< centre = (0,0,-m g,0,0,0) from the grasp's mass
  Vec6 half_widths = (Vec6() << 10, 10, 10, 0.25, 0.25, 0.25).finished();
  BoxFrame frame = BoxFrame::World;
  double gravity = 9.81;
};

/// Everything the indices need about one grasp, built once (spec §3-§4).
struct GraspGeometry {
  int fingers = 0;
  double rho = 0.0;                 ///< r_rms = sqrt(sum |r_i|^2) (no 1/m, Eq. 3b)
  double fbar = 0.0;
  double mu_f = 0.0, mu_n = 0.0;
  /// Mapped unit-normal-force vectors W_i (6 x 24, duplicates kept) and the linear map
  /// T_i from canonical contact coordinates (lambda, a_t, a_b, m_u, m_t, m_b) to w at unit
  /// fbar (W_i = T_i * canonical base vertices).
  std::vector<Mat6X> mapped_base;
  std::vector<Mat6> contact_map;
  /// Box in homogenised coordinates: E = {center + axes * diag(half) * sigma}.
  Vec6 box_center = Vec6::Zero();
  Mat6 box_axes = Mat6::Identity();
  Vec6 box_half = Vec6::Zero();
  std::vector<Vec6> box_vertices;   ///< unique vertices (<= 64)
  Vec6 load = Vec6::Zero();         ///< weight (0,0,-m g,0,0,0) at C, homogenised (net force)

  /// h_C'(w) = sum_i fbar * max(0, max_omega w.omega)
  [[nodiscard]] double support_contact_set(const Vec6& w) const;
  /// h_E(w) = w.c + sum_k h_k |a_k . w|
  [[nodiscard]] double support_box(const Vec6& w) const;
  /// All candidate points of C' (prod_i (24+1)), duplicates removed, 6 x N.
  [[nodiscard]] Mat6X candidate_points() const;
};

/// Validates the input (throws pilegrasp::InputError naming the field) and builds the model.
GraspGeometry build_geometry(const GraspWrenchInput& grasp, const ContactModel& model, const WrenchBox& box);

/// H-representation {x : n_j.x <= b_j}, |n_j| = 1, every plane an exact supporting plane.
struct HalfSpaces {
  std::vector<Vec6> normals;
  std::vector<double> offsets;
  std::string qhull_options;  ///< reference only: the option chain that succeeded
};

/// Rank of C' (spec §5.2 step 2): #{sigma_k > 1e-9 sigma_1}.
int contact_set_rank(const GraspGeometry& g, Method method);

/// Facets of C' (rank 6 only).
HalfSpaces contact_set_facets(const GraspGeometry& g, Method method);

struct RobustnessResult {
  double s = 0.0;              ///< N
  std::string case_name;       ///< inside | outside | degenerate
  int rank = 0;
  Vec6 binding_normal = Vec6::Zero();  ///< inside: the facet attaining s
  std::size_t facet_count = 0;
  bool proven_below = false;  ///< equilibrium_robustness_warm only: s < stop_below proven, `s` is an upper bound
};

/// Equilibrium robustness s (spec §5).
/// `facets`: a precomputed contact_set_facets(g, method) (rank 6 only), to share one hull.
/// With `fast` and no precomputed facets, two-finger grasps use the expanding-polytope search
/// (exact, see epa.cpp) and fall back to the face-pair enumeration for borderline/outside cases.
RobustnessResult equilibrium_robustness(const GraspGeometry& g, Method method, const HalfSpaces* facets = nullptr);
/// The same through the face-pair enumeration only (the last argument only selects this overload).
RobustnessResult equilibrium_robustness(const GraspGeometry& g, Method method, const HalfSpaces* facets, bool enumeration);
/// Exact s (method fast), warm-started from `warm_normals` (e.g. binding normals of neighbouring
/// grasps), with early exit: once some direction proves s < stop_below the search stops and returns
/// proven_below = true with `s` an upper bound below stop_below. Otherwise the result is exact.
RobustnessResult equilibrium_robustness_warm(const GraspGeometry& g, const std::vector<Vec6>& warm_normals,
                                             double stop_below = -kInf);

/// Scaling factor k* (spec §6); +inf when E = {0}.
double scaling_factor(const GraspGeometry& g, Method method, const HalfSpaces* facets = nullptr);
/// The hull-free LP of spec §6 (GLPK), exposed for cross-checks.
double scaling_factor_lp(const GraspGeometry& g);

struct NetForceResult {
  bool feasible = false;
  double value = kInf;  ///< N* in N (+inf when infeasible)
  double eta = 0.0;     ///< |F_L| / N*, 0 when infeasible or without load
};
/// Net force N*_LP (spec §7, GLPK).
NetForceResult net_force(const GraspGeometry& g);

/// Ferrari-Canny eps_L1 (spec §8), per newton of normal force.
double ferrari_canny_l1(const GraspGeometry& g, Method method);

/// Cheap upper bound on s: min over `directions` (and the per-finger facet normals) of
/// h_C'(n) - h_E(n). Valid in every case (spec §5 / issue 3 "bounds for ranking").
double robustness_upper_bound(const GraspGeometry& g, const std::vector<Vec6>& directions);
/// A direction expressed in the task box's axes, and back: binding normals carried from one grasp
/// to the next this way stay near-binding when the box frame follows the grasp (`grasp`).
inline Vec6 direction_in_box_frame(const GraspGeometry& g, const Vec6& n) { return g.box_axes.transpose() * n; }
inline Vec6 direction_from_box_frame(const GraspGeometry& g, const Vec6& n) { return g.box_axes * n; }
/// Same for k: min over directions with h_E(n) > 0 of h_C'(n) / h_E(n).
double scaling_upper_bound(const GraspGeometry& g, const std::vector<Vec6>& directions);

/// Ranking one object's grasp hypotheses by s with bounds (issue 3, "bounds for ranking").
/// The result is the grasp an exhaustive exact evaluation picks: the largest s. Values within
/// kTieTolerance (relative, 1e-9, far below s's 1e-6 N accuracy) count as equal: then the result is
/// one of the tied grasps, with s equal to the maximum to that tolerance. A grasp is skipped only when
/// some direction n proves s <= best + tie (h_C'(n) - h_E(n) is an upper bound on s for every n);
/// every other grasp is evaluated exactly.
/// Directions come from the binding normals of grasps already evaluated (kept in the box's frame,
/// so they carry over between neighbouring hypotheses and between calls).
struct RankingOutcome {
  std::ptrdiff_t best = -1;        ///< index into the input, -1 when empty
  RobustnessResult result;         ///< exact result of the best grasp
  std::size_t exact = 0;           ///< exact evaluations run to the end
  std::size_t early_exits = 0;     ///< evaluations stopped once s < best was proven
  std::size_t bounded_out = 0;     ///< grasps never evaluated (bound below best)
};
class RobustnessRanker {
 public:
  RobustnessRanker(const ContactModel& model, const WrenchBox& box) : model_(model), box_(box) {}
  RankingOutcome rank(const std::vector<GraspWrenchInput>& grasps);
  /// Directions remembered between calls (box frame), newest first.
  [[nodiscard]] const std::vector<Vec6>& remembered_normals() const { return recent_; }
  void remember(const GraspGeometry& g, const Vec6& normal);
  static constexpr std::size_t kRemembered = 8;
  static constexpr double kTieTolerance = 1e-9;
  /// Remembers the face pair (vertex masks of the two fingers' faces) of a binding facet.
  void remember_face_pair(const GraspGeometry& g, const Vec6& normal);

 private:
  std::vector<std::array<std::uint32_t, 2>> face_pairs_;
  ContactModel model_;
  WrenchBox box_;
  std::vector<Vec6> recent_;
};

/// Distance from e to conv of the columns of `points` (Wolfe's min-norm point, spec §5.3).
struct MinNormResult {
  double distance = 0.0;
  Vec6 closest = Vec6::Zero();
  double certificate = 0.0;  ///< max_j (e - c).(p_j - c); <= ~1e-9 proves optimality
  int iterations = 0;
};
MinNormResult distance_to_hull(const Mat6X& points, const Vec6& e);
/// Same for C' = sum_i conv({0} U fbar W_i), using the Minkowski linear oracle.
MinNormResult distance_to_contact_set(const GraspGeometry& g, const Vec6& e);

}  // namespace pilegrasp::quality
