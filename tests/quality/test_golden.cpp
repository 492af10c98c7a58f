// Golden cases G01-G17 of the spec (§12) for all four indices and both methods.
#include <catch2/catch.hpp>

#include "golden_cases.hpp"

#include <cmath>
#include <tuple>

using namespace pilegrasp::quality;

namespace {

struct Expected {
  const char* id;
  double s;       // N
  double k;       // kInf for +inf
  double n_lp;    // N, kInf = infeasible
  double eps;
  int rank;
  const char* s_case;
  // Printed digits of the spec's table: the tolerance cannot be tighter than half a unit of
  // the last printed digit (5e-7) when no closed form is given.
  bool closed_s, closed_k, closed_eps;
};

const double r281 = std::sqrt(2.81);
const double mg = 0.5 * 9.81;

// Closed forms from the spec's table and derivations where they exist.
const Expected kCases[] = {
    {"G01", -0.25 / (0.02 * std::sqrt(2.0)), 0, mg / 0.6, 0, 5, "degenerate", true, true, true},
    {"G02", 202.25 / r281, 960.0 / 151.0, mg / 0.6, std::sqrt(0.72 / 4.18), 6, "inside", true, true, true},
    {"G03", 442.25 / r281, 2 * 960.0 / 151.0, mg / 0.6, std::sqrt(0.72 / 4.18), 6, "inside", true, true, true},
    {"G04", 202.25 / r281 - mg / (std::sqrt(2.0) * std::sqrt(5.62)), 5.969778, mg / 0.6, std::sqrt(0.72 / 4.18), 6,
     "inside", true, false, true},
    {"G05", 61.041755, 4.549763, mg * 0.03 / 0.012, 0.202837, 6, "inside", false, false, false},
    {"G06", -0.55 / std::sqrt(0.0035), 0, kInf, 0, 5, "degenerate", true, true, true},
    {"G07", 59.043025, 4.076000, mg * 0.03 / 0.012, 0.202837, 6, "inside", false, false, false},
    {"G08", -(0.03 * (mg + 10) + 0.25) / std::sqrt(0.0035), 0, kInf, 0, 5, "degenerate", true, true, true},
    {"G09", -19.556534, 0, kInf, 0, 6, "outside", false, true, true},
    {"G10", 50.517126, 4.291792, mg / (0.6 - std::tan(20 * M_PI / 180)), 0.161631, 6, "inside", false, false, false},
    {"G11", -std::sqrt(200.0), 0, kInf, 0, 4, "degenerate", true, true, true},
    {"G12", 139.302135, 120.0 / 13.0, mg / 0.6, 0.3 * std::sqrt(2.0), 6, "inside", false, true, true},
    {"G13", 60.652241, 4.448987, mg * 0.03 / 0.012, 0.202837, 6, "inside", false, false, false},
    {"G14", 61.041755, 4.549763, mg * 0.03 / 0.012, 0.202837, 6, "inside", false, false, false},
    {"G15", 50.517126, 4.291792, mg / (0.6 - std::tan(20 * M_PI / 180)), 0.161631, 6, "inside", false, false, false},
    {"G16", 63.086128, 4.549763, mg * 0.05 / (0.02 * 0.6 + 0.012), 0.210949, 6, "inside", false, false, false},
    {"G17", 240.0 / r281, kInf, mg / 0.6, std::sqrt(0.72 / 4.18), 6, "inside", true, true, true},
};

// Spec §10 tolerances: s 1e-6 N, k 1e-8 relative, eps 1e-9, N*_LP 1e-7 N; widened to the
// printed precision (5e-7 absolute) where only a 6-decimal value is known.
double tol_s(const Expected& e) { return e.closed_s ? 1e-6 : 1e-6 + 5e-7; }
double tol_k(const Expected& e) { return e.closed_k ? 1e-8 * std::abs(e.k) : 5e-7 + 1e-8 * std::abs(e.k); }
double tol_eps(const Expected& e) { return e.closed_eps ? 1e-9 : 5e-7; }

}  // namespace

TEST_CASE("golden cases G01-G17, both methods", "[quality][golden]") {
  for (const Expected& e : kCases) {
    const golden::Case c = golden::make(e.id);
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    for (Method m : {Method::Fast, Method::QhullReference}) {
      INFO(e.id << (m == Method::Fast ? " fast" : " qhull_reference"));
      const RobustnessResult r = equilibrium_robustness(g, m);
      CHECK(r.rank == e.rank);
      CHECK(r.case_name == e.s_case);
      CHECK(r.s == Approx(e.s).margin(tol_s(e)).epsilon(0));
      const double k = scaling_factor(g, m);
      if (std::isinf(e.k)) {
        CHECK(std::isinf(k));
      } else {
        CHECK(k == Approx(e.k).margin(tol_k(e)).epsilon(0));
      }
      CHECK(ferrari_canny_l1(g, m) == Approx(e.eps).margin(tol_eps(e)).epsilon(0));
    }
    const NetForceResult nf = net_force(g);
    INFO(e.id << " net force");
    if (std::isinf(e.n_lp)) {
      CHECK_FALSE(nf.feasible);
      CHECK(nf.eta == 0.0);
    } else {
      REQUIRE(nf.feasible);
      CHECK(nf.value == Approx(e.n_lp).margin(1e-7).epsilon(0));
      CHECK(nf.eta == Approx(mg / e.n_lp).epsilon(1e-9));
    }
  }
}

TEST_CASE("G02 binding facet is the hand-checked one", "[quality][golden]") {
  const golden::Case c = golden::make("G02");
  const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
  const double s2 = std::sqrt(2.0);
  Vec6 n;
  n << -0.9 * s2, -1 / s2, -1 / s2, -1, 1, -1;
  n /= std::sqrt(5.62);
  // h_C'(n*) = 200 * 1.2 sqrt2 / sqrt5.62 and h_E(n*) = 37.75 sqrt2 / sqrt5.62 (spec §12).
  CHECK(g.support_contact_set(n) == Approx(240 * s2 / std::sqrt(5.62)).epsilon(1e-12));
  CHECK(g.support_box(n) == Approx(37.75 * s2 / std::sqrt(5.62)).epsilon(1e-12));
  CHECK(g.support_contact_set(n) - g.support_box(n) == Approx(equilibrium_robustness(g, Method::Fast).s).epsilon(1e-12));
}

TEST_CASE("mu_n continuity (spec §5.4)", "[quality][golden]") {
  // Symmetric pinch: s = -8.8388, -8.8250, -7.46, +4.95, 120.65 N for the listed mu_n.
  // The spec prints 4 or 2 decimals: the tolerance is half a unit of the last digit.
  const std::tuple<double, double, double> expected[] = {
      {0.0, -8.8388, 5e-5}, {1e-6, -8.8250, 5e-5}, {1e-4, -7.46, 5e-3}, {1e-3, 4.95, 5e-3}, {0.012, 120.65, 5e-3}};
  for (const auto& [mu_n, s, tol] : expected) {
    golden::Case c = golden::make("G02");
    c.model.moment_friction_coefficient = mu_n;
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    INFO("mu_n " << mu_n);
    CHECK(equilibrium_robustness(g, Method::Fast).s == Approx(s).margin(tol));
    CHECK(equilibrium_robustness(g, Method::QhullReference).s == Approx(s).margin(tol));
  }
}
