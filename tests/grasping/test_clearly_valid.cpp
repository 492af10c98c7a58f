// detail::clearly_valid, the grasping library's shortcut past GEOSisValid for the scene's contours:
// it may answer "ask GEOS" for a valid polygon, but it must never call a polygon valid that GEOS
// calls invalid (make_object_shape would then skip GEOSMakeValid and answer on a broken shape).
#include <catch2/catch.hpp>

#include "../../plugins/grasping/src/geos_util.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace d = pilegrasp::grasping::detail;
using pilegrasp::Polygon2d;

namespace {

bool geos_valid(const Polygon2d& outer, const std::vector<Polygon2d>& holes) {
  const d::Geos geos;
  const d::GeometryPtr polygon = geos.polygon(outer, holes, "test");
  return geos.is_valid(polygon.get());
}

/// A star-shaped ring around (cx, cy): simple whatever the radii (angles increase).
Polygon2d star(std::mt19937& rng, double cx, double cy, double r_min, double r_max, int n) {
  std::uniform_real_distribution<double> radius(r_min, r_max);
  Polygon2d ring;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    const double r = radius(rng);
    ring.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a));
  }
  return ring;
}

Polygon2d square(double cx, double cy, double half) {
  return {{cx - half, cy - half}, {cx + half, cy - half}, {cx + half, cy + half}, {cx - half, cy + half}};
}

}  // namespace

TEST_CASE("clearly_valid says yes only where GEOS says valid, over random and degenerate polygons") {
  std::mt19937 rng(20261224);
  int checked = 0, said_valid = 0, geos_said_valid = 0;
  const auto check = [&](const Polygon2d& outer, const std::vector<Polygon2d>& holes) {
    const bool shortcut = d::clearly_valid(outer, holes);
    const bool geos = geos_valid(outer, holes);
    INFO("case " << checked);
    if (shortcut) CHECK(geos);
    ++checked;
    said_valid += shortcut;
    geos_said_valid += geos;
  };
  std::uniform_real_distribution<double> unit(-0.1, 0.1);
  std::uniform_int_distribution<int> count(3, 40);
  for (int trial = 0; trial < 3000; ++trial) {
    // Random vertex orders: mostly self-intersecting.
    Polygon2d random_ring;
    const int n = count(rng);
    for (int i = 0; i < n; ++i) random_ring.emplace_back(unit(rng), unit(rng));
    check(random_ring, {});
    // Star-shaped contours like the segmenter's, 1 mm vertex noise, with and without a hole.
    const Polygon2d outer = star(rng, 0.3, -0.2, 0.03, 0.05, count(rng) + 3);
    check(outer, {});
    check(outer, {star(rng, 0.3, -0.2, 0.005, 0.02, count(rng))});
    // A hole poking out of the shell, two overlapping holes, a hole inside a hole, touching holes.
    check(outer, {star(rng, 0.3, -0.2, 0.02, 0.07, count(rng))});
    check(outer, {square(0.3, -0.2, 0.008), square(0.305, -0.2, 0.008)});
    check(outer, {square(0.3, -0.2, 0.012), square(0.3, -0.2, 0.004)});
    check(outer, {square(0.29, -0.2, 0.005), square(0.30, -0.2, 0.005)});
    // A spike folding back on its edge, a vertex visited twice, a vertex a hair off an edge.
    Polygon2d spike = outer;
    spike.insert(spike.begin() + 2, spike[1] + 0.5 * (spike[2] - spike[1]));
    spike.insert(spike.begin() + 3, spike[1] + 0.25 * (spike[3] - spike[1]));
    check(spike, {});
    Polygon2d twice = outer;
    twice.insert(twice.begin() + 3, twice[0]);
    check(twice, {});
    Polygon2d near = square(0, 0, 0.01);
    near.insert(near.begin() + 2, Eigen::Vector2d(0.01 + 1e-3, 0));
    near.insert(near.begin() + 4, Eigen::Vector2d(0.01 - std::ldexp(1.0, -40 - trial % 20), 0.0));
    check(near, {});
  }
  // Bow-tie, collinear triangle, a repeated closing vertex (allowed), equal consecutive vertices.
  check({{0, 0}, {1, 1}, {1, 0}, {0, 1}}, {});
  check({{0, 0}, {1, 0}, {2, 0}}, {});
  check({{0, 0}, {1, 0}, {1, 1}, {0, 0}}, {});
  check({{0, 0}, {1, 0}, {1, 0}, {1, 1}}, {});
  INFO(said_valid << " of " << checked << " called clearly valid, " << geos_said_valid << " valid by GEOS");
  // Not vacuous: the contours it exists for (star-shaped, with or without an inner hole) pass.
  CHECK(said_valid >= 6000);
  CHECK(d::clearly_valid(square(0, 0, 1), {square(0.2, 0, 0.1)}));
  CHECK_FALSE(d::clearly_valid({{0, 0}, {1, 1}, {1, 0}, {0, 1}}, {}));
  CHECK_FALSE(d::clearly_valid(square(0, 0, 1), {square(2, 0, 0.1)}));
  CHECK_FALSE(d::clearly_valid(square(0, 0, 1), {square(0, 0, 0.5), square(0, 0, 0.2)}));
}
