// The four indices on top of the hull back-ends (spec §5-§8).
#include "internal.hpp"

#include <glpk.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>

namespace pilegrasp::quality {
namespace {

constexpr double kInsideTol = 1e-9;  // spec §10: E vertex inside if facet margin >= -1e-9 N

Eigen::MatrixXd all_base_vectors(const GraspGeometry& g) {
  Eigen::MatrixXd w(6, 24 * g.fingers);
  for (int i = 0; i < g.fingers; ++i) w.middleCols(24 * i, 24) = g.mapped_base[static_cast<std::size_t>(i)];
  return w;
}

bool fast_applicable(const GraspGeometry& g) { return g.fingers == 2; }

// Support repair and deduplication (spec §5.2 steps 3-4): every plane becomes exact.
HalfSpaces repair(std::vector<Vec6> normals, const std::function<double(const Vec6&)>& support, bool dedupe) {
  HalfSpaces h;
  std::vector<std::pair<std::array<long long, 6>, std::size_t>> keys;
  for (Vec6& n : normals) {
    const double len = n.norm();
    if (!(len > 0)) continue;
    n /= len;
  }
  if (dedupe) {
    for (std::size_t j = 0; j < normals.size(); ++j) {
      std::array<long long, 6> k{};
      for (int d = 0; d < 6; ++d) k[static_cast<std::size_t>(d)] = std::llround(normals[j][d] * 1e10);
      keys.emplace_back(k, j);
    }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (i > 0 && keys[i].first == keys[i - 1].first) continue;
      h.normals.push_back(normals[keys[i].second]);
    }
  } else {
    h.normals = std::move(normals);
  }
  h.offsets.reserve(h.normals.size());
  for (const Vec6& n : h.normals) h.offsets.push_back(support(n));
  return h;
}

// GLPK: a small LP in standard form; returns the status and fills x.
struct GlpProblem {
  glp_prob* lp = glp_create_prob();
  ~GlpProblem() { glp_delete_prob(lp); }
};

int solve_lp(glp_prob* lp) {
  glp_smcp parm;
  glp_init_smcp(&parm);
  parm.msg_lev = GLP_MSG_OFF;
  parm.presolve = GLP_OFF;
  const int rc = glp_simplex(lp, &parm);
  if (rc != 0) {
    // Retry once from a fresh basis (GLPK recommends it for a singular basis).
    glp_adv_basis(lp, 0);
    if (glp_simplex(lp, &parm) != 0) return GLP_UNDEF;
  }
  return glp_get_status(lp);
}

}  // namespace

int contact_set_rank(const GraspGeometry& g, Method method) {
  if (method == Method::Fast) return detail::numeric_rank(g.fbar * all_base_vectors(g));
  return detail::numeric_rank(g.candidate_points());
}

HalfSpaces contact_set_facets(const GraspGeometry& g, Method method) {
  auto support = [&g](const Vec6& n) { return g.support_contact_set(n); };
  if (method == Method::Fast && fast_applicable(g)) {
    return repair(detail::minkowski_facet_normals(g), support, false);
  }
  const HalfSpaces raw = detail::qhull_facets(g.candidate_points());
  HalfSpaces h = repair(raw.normals, support, true);
  h.qhull_options = raw.qhull_options;
  return h;
}

namespace {
// EPA answers "inside" only with a clear margin and "outside" only with a clear violation (its value
// is an upper bound on s); borderline and lower-dimensional cases go through the enumeration.
constexpr double kEpaInsideMargin = 1e-7;  // N; EPA's own error is <= 1e-10 of the point scale

// Distance from e to C' (Wolfe's min-norm point): Minkowski oracle (fast) or the candidate points.
double distance_to_set(const GraspGeometry& g, Method method, const Mat6X& points, const Vec6& e) {
  return method == Method::Fast ? distance_to_contact_set(g, e).distance : distance_to_hull(points, e).distance;
}

// Largest distance to C' over the box vertices outside the half-spaces h (spec §5.2 step 7). h is
// C' itself or an inner polytope Q of it: a vertex inside Q lies in C' (distance 0), every other
// vertex gets its exact QP distance.
double farthest_outside_distance(const GraspGeometry& g, const HalfSpaces& h, Method method) {
  const Mat6X pts = method == Method::Fast ? Mat6X() : g.candidate_points();
  Mat6X normals(6, static_cast<Eigen::Index>(h.normals.size()));
  for (std::size_t j = 0; j < h.normals.size(); ++j) normals.col(static_cast<Eigen::Index>(j)) = h.normals[j];
  const Eigen::Map<const Eigen::VectorXd> offsets(h.offsets.data(), static_cast<Eigen::Index>(h.offsets.size()));
  double worst = 0;
  for (const Vec6& e : g.box_vertices) {
    if ((offsets - normals.transpose() * e).minCoeff() >= -kInsideTol) continue;
    worst = std::max(worst, distance_to_set(g, method, pts, e));
  }
  return worst;
}
}  // namespace

namespace {
/// An early exit's result: `s` is the upper bound below the floor, at the direction that gave it.
RobustnessResult proven_below(const detail::EpaResult& search) {
  RobustnessResult r;
  r.s = search.value;
  r.proven_below = true;
  r.binding_normal = search.normal;
  return r;
}
}  // namespace

RobustnessResult equilibrium_robustness_warm(const GraspGeometry& g, const std::vector<Vec6>& warm_normals,
                                             double stop_below) {
  if (fast_applicable(g)) {
    // Early exit: a short descent from the warm normals and the finger facets' probes proves many
    // s < stop_below (candidates that cannot tie the best) without the full search (measured on the
    // rendered 11-object pile: about half of the early exits, robustness stage 2.3 -> 1.7 ms).
    if (stop_below > -kInf && !warm_normals.empty()) {
      std::vector<Vec6> starts = warm_normals;
      const std::vector<Vec6> probes = detail::finger_facet_probes(g);
      starts.insert(starts.end(), probes.begin(), probes.end());
      const detail::EpaResult d = detail::descend_contact_set(g, starts, stop_below, 60);
      if (d.status == detail::EpaResult::Below) return proven_below(d);
    }
    HalfSpaces inner;
    const detail::EpaResult e = detail::epa_contact_set(g, warm_normals, stop_below, &inner);
    if (e.status == detail::EpaResult::Below) return proven_below(e);
    if (e.status == detail::EpaResult::Converged && e.value > kEpaInsideMargin) {
      RobustnessResult r;
      r.s = e.value;
      r.case_name = "inside";
      r.rank = 6;
      r.binding_normal = e.normal;
      return r;
    }
    // Clearly outside (s <= e.value < 0): the QP distances of the vertices outside EPA's inner hull
    // Q are exact, and the vertices inside Q lie in C'; no facet enumeration is needed.
    if (e.status == detail::EpaResult::Converged && e.value < -kEpaInsideMargin &&
        contact_set_rank(g, Method::Fast) == 6) {
      RobustnessResult r;
      r.s = -farthest_outside_distance(g, inner, Method::Fast);
      r.case_name = "outside";
      r.rank = 6;
      r.binding_normal = e.normal;
      r.facet_count = inner.normals.size();
      r.proven_below = r.s < stop_below;
      return r;
    }
  }
  RobustnessResult r = equilibrium_robustness(g, Method::Fast, nullptr, false);
  r.proven_below = r.s < stop_below;
  return r;
}

RobustnessResult equilibrium_robustness(const GraspGeometry& g, Method method, const HalfSpaces* facets) {
  if (method == Method::Fast && facets == nullptr) return equilibrium_robustness_warm(g, {}, -kInf);
  return equilibrium_robustness(g, method, facets, false);
}

RobustnessResult equilibrium_robustness(const GraspGeometry& g, Method method, const HalfSpaces* facets, bool) {
  RobustnessResult r;
  r.rank = contact_set_rank(g, method);
  if (r.rank < 6) {
    // Degenerate (spec §5.2 step 4): dC' = C', s = -max_v dist(e_v, C').
    r.case_name = "degenerate";
    double worst = 0;
    const Mat6X pts = method == Method::Fast ? Mat6X() : g.candidate_points();
    for (const Vec6& e : g.box_vertices) worst = std::max(worst, distance_to_set(g, method, pts, e));
    r.s = -worst;
    return r;
  }
  HalfSpaces computed;
  const HalfSpaces& h = facets ? *facets : (computed = contact_set_facets(g, method));
  r.facet_count = h.normals.size();
  double best = kInf;
  std::size_t arg = 0;
  for (std::size_t j = 0; j < h.normals.size(); ++j) {
    const double margin = h.offsets[j] - g.support_box(h.normals[j]);
    if (margin < best) {
      best = margin;
      arg = j;
    }
  }
  if (best >= -kInsideTol) {
    r.case_name = "inside";
    r.s = best;
    r.binding_normal = h.normals[arg];
    return r;
  }
  // Outside (step 7): the QP distance of every violating vertex; inside vertices have sd >= 0.
  r.case_name = "outside";
  r.s = -farthest_outside_distance(g, h, method);
  r.binding_normal = h.normals[arg];
  return r;
}

double scaling_factor(const GraspGeometry& g, Method method, const HalfSpaces* facets) {
  bool box_is_point = g.box_center.isZero(0) && g.box_half.isZero(0);
  if (box_is_point) return kInf;
  if (contact_set_rank(g, method) < 6) return scaling_factor_lp(g);
  HalfSpaces computed;
  const HalfSpaces& h = facets ? *facets : (computed = contact_set_facets(g, method));
  double k = kInf;
  for (std::size_t j = 0; j < h.normals.size(); ++j) {
    const double he = g.support_box(h.normals[j]);
    if (he > 0) k = std::min(k, std::max(0.0, h.offsets[j]) / he);
  }
  return k;
}

double scaling_factor_lp(const GraspGeometry& g) {
  // 64 ray-shooting LPs (spec §6): k* = min_v max{k : k e_v in C'}.
  const int m = g.fingers;
  const int nw = 24 * m;
  double kmin = kInf;
  for (const Vec6& e : g.box_vertices) {
    GlpProblem p;
    glp_set_obj_dir(p.lp, GLP_MAX);
    glp_add_rows(p.lp, 6 + m);
    glp_add_cols(p.lp, nw + 1);
    for (int d = 0; d < 6; ++d) glp_set_row_bnds(p.lp, d + 1, GLP_FX, 0.0, 0.0);
    for (int i = 0; i < m; ++i) glp_set_row_bnds(p.lp, 7 + i, GLP_UP, 0.0, 1.0);
    std::vector<int> ia{0}, ja{0};
    std::vector<double> ar{0.0};
    for (int i = 0; i < m; ++i) {
      const Mat6X& w = g.mapped_base[static_cast<std::size_t>(i)];
      for (int k = 0; k < 24; ++k) {
        const int col = 1 + 24 * i + k;
        glp_set_col_bnds(p.lp, col, GLP_LO, 0.0, 0.0);
        for (int d = 0; d < 6; ++d) {
          if (w(d, k) == 0.0) continue;
          ia.push_back(d + 1); ja.push_back(col); ar.push_back(g.fbar * w(d, k));
        }
        ia.push_back(7 + i); ja.push_back(col); ar.push_back(1.0);
      }
    }
    const int kcol = nw + 1;
    glp_set_col_bnds(p.lp, kcol, GLP_LO, 0.0, 0.0);
    glp_set_obj_coef(p.lp, kcol, 1.0);
    for (int d = 0; d < 6; ++d) {
      if (e[d] == 0.0) continue;
      ia.push_back(d + 1); ja.push_back(kcol); ar.push_back(-e[d]);
    }
    glp_load_matrix(p.lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
    const int status = solve_lp(p.lp);
    if (status == GLP_UNBND) continue;
    if (status != GLP_OPT) return 0.0;
    kmin = std::min(kmin, glp_get_obj_val(p.lp));
  }
  return kmin;
}

NetForceResult net_force(const GraspGeometry& g) {
  // min sum a  s.t.  sum a_iw * omega_iw = w_L,  sum_w a_iw <= fbar,  a >= 0  (spec §7).
  const int m = g.fingers;
  GlpProblem p;
  glp_set_obj_dir(p.lp, GLP_MIN);
  glp_add_rows(p.lp, 6 + m);
  glp_add_cols(p.lp, 24 * m);
  for (int d = 0; d < 6; ++d) glp_set_row_bnds(p.lp, d + 1, GLP_FX, g.load[d], g.load[d]);
  for (int i = 0; i < m; ++i) glp_set_row_bnds(p.lp, 7 + i, GLP_UP, 0.0, g.fbar);
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  for (int i = 0; i < m; ++i) {
    const Mat6X& w = g.mapped_base[static_cast<std::size_t>(i)];
    for (int k = 0; k < 24; ++k) {
      const int col = 1 + 24 * i + k;
      glp_set_col_bnds(p.lp, col, GLP_LO, 0.0, 0.0);
      glp_set_obj_coef(p.lp, col, 1.0);
      for (int d = 0; d < 6; ++d) {
        if (w(d, k) == 0.0) continue;
        ia.push_back(d + 1); ja.push_back(col); ar.push_back(w(d, k));
      }
      ia.push_back(7 + i); ja.push_back(col); ar.push_back(1.0);
    }
  }
  glp_load_matrix(p.lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  NetForceResult r;
  const int status = solve_lp(p.lp);
  if (status != GLP_OPT) return r;
  r.feasible = true;
  r.value = glp_get_obj_val(p.lp);
  const double load = g.load.head<3>().norm();
  r.eta = (r.value > 0 && load > 0) ? load / r.value : 0.0;
  return r;
}

double ferrari_canny_l1(const GraspGeometry& g, Method method) {
  if (method == Method::Fast && fast_applicable(g)) {
    // EPA on the 48 points; a converged positive value implies a full-dimensional hull around 0.
    const detail::EpaResult e = detail::epa_union(g);
    if (e.status == detail::EpaResult::Converged && e.value > 1e-9) return e.value;
  }
  const Eigen::MatrixXd w = all_base_vectors(g);
  if (detail::numeric_rank(w) < 6) return 0.0;
  auto support = [&w](const Vec6& n) { return (w.transpose() * n).maxCoeff(); };
  HalfSpaces h;
  if (method == Method::Fast && fast_applicable(g)) {
    h = repair(detail::union_facet_normals(g), support, false);
  } else {
    // Unique points of the union (spec §8): 48, or 8 when mu_n = 0.
    std::vector<Vec6> uniq;
    for (Eigen::Index k = 0; k < w.cols(); ++k) {
      const Vec6 p = w.col(k);
      bool dup = false;
      for (const Vec6& q : uniq) dup = dup || (p - q).cwiseAbs().maxCoeff() <= 1e-12;
      if (!dup) uniq.push_back(p);
    }
    Mat6X pts(6, static_cast<Eigen::Index>(uniq.size()));
    for (std::size_t k = 0; k < uniq.size(); ++k) pts.col(static_cast<Eigen::Index>(k)) = uniq[k];
    h = repair(detail::qhull_facets(pts).normals, support, true);
  }
  double eps = kInf;
  for (double b : h.offsets) eps = std::min(eps, b);
  return eps > 1e-12 ? eps : 0.0;
}

}  // namespace pilegrasp::quality
