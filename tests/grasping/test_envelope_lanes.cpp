// The SSE2 forms of the grasping library's envelope helpers (scene_geometry.hpp) against the
// scalar formulas they replace, bit for bit: the ranker's and the filters' answers depend on
// these values, and the lanes' operand order is what gives std::min / std::max semantics (NaN,
// signed zeros). On a build without SSE2 the helpers are the scalar formulas themselves.
#include <catch2/catch.hpp>

#include "../../plugins/grasping/src/scene_geometry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace d = pilegrasp::grasping::detail;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

double scalar_gap2(const d::Bounds& a, const d::Bounds& b) {
  const double dx = std::max(0.0, std::max(a.xmin - b.xmax, b.xmin - a.xmax));
  const double dy = std::max(0.0, std::max(a.ymin - b.ymax, b.ymin - a.ymax));
  return dx * dx + dy * dy;
}
double scalar_point_gap2(const Eigen::Vector2d& p, const d::Bounds& b) {
  const double dx = std::max(0.0, std::max(b.xmin - p.x(), p.x() - b.xmax));
  const double dy = std::max(0.0, std::max(b.ymin - p.y(), p.y() - b.ymax));
  return dx * dx + dy * dy;
}
bool scalar_in_box(const Eigen::Vector2d& p, const d::Bounds& b) {
  return !(p.x() < b.xmin || p.x() > b.xmax || p.y() < b.ymin || p.y() > b.ymax);
}

/// Coordinates a pile gives (metres, around the table) and the awkward ones.
std::vector<double> values(std::mt19937& rng, std::size_t n) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<double> out{0.0, -0.0, 0.5, -0.5, 1e-300, -1e-300, inf, -inf, nan, 0.1, 0.1 + 1e-17};
  std::uniform_real_distribution<double> near(-0.6, 0.6);
  while (out.size() < n) out.push_back(near(rng));
  return out;
}

}  // namespace

TEST_CASE("the envelope helpers' SSE2 lanes give the scalar formulas' bits, NaN and signed zeros included") {
  std::mt19937 rng(24);
  const std::vector<double> v = values(rng, 64);
  std::uniform_int_distribution<std::size_t> pick(0, v.size() - 1);
  const auto any = [&] { return v[pick(rng)]; };
  for (int trial = 0; trial < 20000; ++trial) {
    const d::Bounds a{any(), any(), any(), any()}, b{any(), any(), any(), any()};
    const Eigen::Vector2d p(any(), any()), q(any(), any());
    INFO("trial " << trial);
    CHECK(same_bits(d::gap2(a, b), scalar_gap2(a, b)));
    CHECK(same_bits(d::point_gap2(p, b), scalar_point_gap2(p, b)));
    CHECK(d::in_box(p, b) == scalar_in_box(p, b));
    const d::Bounds s = d::segment_bounds(p, q);
    CHECK(same_bits(s.xmin, std::min(p.x(), q.x())));
    CHECK(same_bits(s.ymin, std::min(p.y(), q.y())));
    CHECK(same_bits(s.xmax, std::max(p.x(), q.x())));
    CHECK(same_bits(s.ymax, std::max(p.y(), q.y())));
    const double c = std::cos(0.1 * trial), sn = std::sin(0.1 * trial);
    const Eigen::Vector2d r = d::rotate_into(p.x(), p.y(), c, sn);
    CHECK(same_bits(r.x(), p.x() * c + p.y() * sn));
    CHECK(same_bits(r.y(), -p.x() * sn + p.y() * c));
  }
  // The prune tests rely on this: a squared gap is never NaN, whatever the coordinates.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(d::gap2({nan, nan, nan, nan}, {0, 0, 1, 1}) >= 0);
  CHECK(d::point_gap2(Eigen::Vector2d(nan, nan), {0, 0, 1, 1}) >= 0);
}
