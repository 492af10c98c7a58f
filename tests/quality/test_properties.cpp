// Invariances, fbar scaling, Lipschitz continuity, bounds and LP cross-checks (spec §5.4, §6).
#include <catch2/catch.hpp>

#include "golden_cases.hpp"
#include "random_grasps.hpp"

#include <pilegrasp/status.hpp>

#include <cmath>
#include <random>

using namespace pilegrasp::quality;

namespace {
struct All {
  double s, k, eps, n;
};
All all(const golden::Case& c, Method m = Method::Fast) {
  const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
  const NetForceResult nf = net_force(g);
  return {equilibrium_robustness(g, m).s, scaling_factor(g, m), ferrari_canny_l1(g, m), nf.feasible ? nf.value : kInf};
}
void check_same(const All& a, const All& b, double tol = 1e-9) {
  CHECK(a.s == Approx(b.s).margin(tol));
  CHECK(a.k == Approx(b.k).margin(tol));
  CHECK(a.eps == Approx(b.eps).margin(tol));
  if (std::isinf(a.n)) CHECK(std::isinf(b.n));
  else CHECK(a.n == Approx(b.n).margin(1e-7));
}
}  // namespace

TEST_CASE("finger swap, translation and rotation invariance", "[quality][invariance]") {
  std::mt19937_64 rng(20240603);
  for (int trial = 0; trial < 12; ++trial) {
    golden::Case base = random_grasps::make_case(rng, trial % 3 == 2 ? random_grasps::Kind::Outside : random_grasps::Kind::Inside);
    base.box.frame = BoxFrame::Grasp;
    base.box.center_is_weight = true;  // weight-centred: invariant under the swap's 180 deg turn
    const All ref = all(base);
    INFO("trial " << trial);
    {
      golden::Case c = base;
      c.grasp = golden::swapped(base.grasp);
      check_same(all(c), ref);
    }
    {
      golden::Case c = base;
      const Eigen::Vector3d t(0.3, -1.2, 0.45);
      for (auto& ct : c.grasp.contacts) ct.position += t;
      c.grasp.centroid += t;
      check_same(all(c), ref);
    }
    {
      std::uniform_real_distribution<double> angle(0, 360);
      golden::Case c = base;
      c.grasp = golden::rotated(base.grasp, angle(rng));
      check_same(all(c), ref);  // grasp-frame box: every rotation about the vertical
    }
    {
      golden::Case c = base;
      c.box.frame = BoxFrame::World;
      const All w = all(c);
      for (int quarter = 1; quarter < 4; ++quarter) {
        golden::Case r = c;
        r.grasp = golden::rotated(c.grasp, 90.0 * quarter);
        check_same(all(r), w);  // world-frame box: multiples of 90 deg only
      }
    }
  }
}

TEST_CASE("world-frame box is not rotation invariant (G13 vs G05)", "[quality][invariance]") {
  const All g05 = all(golden::make("G05"));
  const All g13 = all(golden::make("G13"));
  CHECK(std::abs(g05.s - g13.s) > 0.1);
  CHECK(g05.eps == Approx(g13.eps).margin(1e-12));
  CHECK(g05.n == Approx(g13.n).margin(1e-9));
}

TEST_CASE("fbar scaling: s(a fbar) = min_j (a b_j - h_E(n_j))", "[quality][scaling]") {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 6; ++trial) {
    golden::Case c = random_grasps::make_case(rng, random_grasps::Kind::Inside);
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    const HalfSpaces h = contact_set_facets(g, Method::Fast);
    for (double alpha : {0.5, 1.7, 3.0}) {
      golden::Case cs = c;
      cs.model.max_grip_force *= alpha;
      const GraspGeometry gs = build_geometry(cs.grasp, cs.model, cs.box);
      double predicted = kInf;
      for (std::size_t j = 0; j < h.normals.size(); ++j)
        predicted = std::min(predicted, alpha * h.offsets[j] - g.support_box(h.normals[j]));
      const RobustnessResult r = equilibrium_robustness(gs, Method::Fast);
      if (r.case_name == "inside") CHECK(r.s == Approx(predicted).margin(1e-9));
    }
    // Without a box, s and k are exactly linear in fbar.
    golden::Case p = c;
    p.box.half_widths.setZero();
    p.box.center_is_weight = false;
    p.box.center.setZero();
    golden::Case p2 = p;
    p2.model.max_grip_force *= 2.5;
    CHECK(all(p2).s == Approx(2.5 * all(p).s).epsilon(1e-12));
  }
}

TEST_CASE("s is 1-Lipschitz in the box position", "[quality][lipschitz]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 10; ++trial) {
    golden::Case c = random_grasps::make_case(rng, trial % 2 ? random_grasps::Kind::Outside : random_grasps::Kind::Inside);
    c.box.center_is_weight = false;
    c.box.center.setZero();
    const All a = all(c);
    Vec6 delta;
    for (int k = 0; k < 6; ++k) delta[k] = n01(rng);
    delta *= 3.0 / delta.norm();
    golden::Case d = c;
    d.box.center = delta;
    // The centre is given in N and N*m; the homogenised shift is (df, dn/rho).
    const GraspGeometry g = build_geometry(d.grasp, d.model, d.box);
    Vec6 h = delta;
    h.tail<3>() /= g.rho;
    const All b = all(d);
    CHECK(std::abs(b.s - a.s) <= h.norm() + 1e-9);
  }
  // G04: the weight shifts s by m g |n*_z| (spec §5.4).
  CHECK(all(golden::make("G02")).s - all(golden::make("G04")).s == Approx(1.463).margin(5e-4));
}

TEST_CASE("upper bounds are valid and binding facets tighten them", "[quality][bounds]") {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const auto kind = static_cast<random_grasps::Kind>(trial % 3);
    golden::Case c = random_grasps::make_case(rng, kind);
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    const RobustnessResult r = equilibrium_robustness(g, Method::Fast);
    CHECK(robustness_upper_bound(g, {}) >= r.s - 1e-9);
    if (r.case_name == "inside") CHECK(robustness_upper_bound(g, {r.binding_normal}) == Approx(r.s).margin(1e-9));
    const double k = scaling_factor(g, Method::Fast);
    CHECK(scaling_upper_bound(g, {r.binding_normal}) >= k - 1e-9);
  }
}

TEST_CASE("early exit proves s < floor only where it holds, and is exact otherwise", "[quality][bounds]") {
  // equilibrium_robustness_warm with a floor (the planner's tie window): a proof of s < floor
  // comes from a short descent over directions or from the full search; either way the value it
  // returns is f(n) for some unit n, an upper bound on s. Floors just above s are the sharp
  // case: a wrong support (an f below s) would "prove" a candidate below that ties the best.
  std::mt19937_64 rng(29);
  std::normal_distribution<double> noise(0.0, 1.0);
  int proven = 0, exact = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const auto kind = static_cast<random_grasps::Kind>(trial % 3);
    golden::Case c = random_grasps::make_case(rng, kind);
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    const RobustnessResult r = equilibrium_robustness(g, Method::Fast);
    // Warm starts as a neighbouring grasp gives them: the binding normal turned by ~0.3 rad,
    // or a random direction when there is none.
    Vec6 warm;
    for (int k = 0; k < 6; ++k) warm[k] = noise(rng);
    warm.normalize();
    if (r.binding_normal.norm() > 0) warm = (r.binding_normal.normalized() + 0.3 * warm).normalized();
    const double unit = std::max(1.0, std::abs(r.s));
    for (const double offset : {-0.5, -1e-6, 1e-6, 0.02, 0.2, 2.0}) {
      const double floor = r.s + offset * unit;
      const RobustnessResult w = equilibrium_robustness_warm(g, {warm}, floor);
      INFO("trial " << trial << ", s " << r.s << ", floor " << floor << ", returned " << w.s);
      if (w.proven_below) {
        ++proven;
        CHECK(r.s < floor);
        CHECK(w.s < floor);
        CHECK(w.s >= r.s - 1e-9 * unit);
      } else {
        ++exact;
        CHECK(w.s == Approx(r.s).margin(1e-9 * unit));
        CHECK(w.case_name == r.case_name);
      }
      if (offset < 0) CHECK_FALSE(w.proven_below);
    }
  }
  // Both outcomes occur, so both branches were checked.
  CHECK(proven > 40);
  CHECK(exact > 40);
}

TEST_CASE("scaling factor: hull formula equals the LP; sign(s) = sign(k - 1)", "[quality][lp]") {
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 8; ++trial) {
    golden::Case c = random_grasps::make_case(rng, trial % 4 == 3 ? random_grasps::Kind::Outside : random_grasps::Kind::Inside);
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    const double k = scaling_factor(g, Method::Fast);
    // GLPK's primal feasibility tolerance (1e-7, relative) bounds the LP's accuracy.
    CHECK(scaling_factor_lp(g) == Approx(k).epsilon(1e-6).margin(1e-7));
    if (c.box.center.isZero(0) && !c.box.center_is_weight) {
      const double s = equilibrium_robustness(g, Method::Fast).s;
      if (std::abs(s) > 1e-6) CHECK((s > 0) == (k > 1));
    }
  }
}

TEST_CASE("Wolfe certificate and the Minkowski oracle agree with the point list", "[quality][qp]") {
  const golden::Case c = golden::make("G09");
  const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
  const Mat6X pts = g.candidate_points();
  for (const Vec6& e : g.box_vertices) {
    const MinNormResult a = distance_to_hull(pts, e);
    const MinNormResult b = distance_to_contact_set(g, e);
    CHECK(a.certificate <= 1e-9);
    CHECK(b.certificate <= 1e-9);
    CHECK(a.distance == Approx(b.distance).margin(1e-9));
  }
}

TEST_CASE("bad input names the field", "[quality][input]") {
  golden::Case c = golden::make("G02");
  c.grasp.contacts[1].normal = Eigen::Vector3d::Zero();
  CHECK_THROWS_WITH(build_geometry(c.grasp, c.model, c.box), Catch::Contains("contacts[1].normal"));
  c = golden::make("G02");
  c.grasp.contacts[0].position.x() = std::nan("");
  CHECK_THROWS_WITH(build_geometry(c.grasp, c.model, c.box), Catch::Contains("contacts[0].position"));
  c = golden::make("G02");
  for (auto& ct : c.grasp.contacts) ct.position = c.grasp.centroid;
  CHECK_THROWS_AS(build_geometry(c.grasp, c.model, c.box), pilegrasp::InputError);
}
