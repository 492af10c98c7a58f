#pragma once
// An 11-object pile as the perception step would report it: contours with a vertex every
// ~5 mm and +-0.5 mm of deterministic noise (the segmenter simplifies to 1 mm), some objects
// touching, one ring with a hole, one non-convex L and a small dust pan.
#include <pilegrasp/algorithms.hpp>

#include <cmath>
#include <numbers>
#include <random>

namespace pilegrasp::grasping::bench {

inline Polygon2d densify(const Polygon2d& p, double step, double noise, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> jitter(-noise, noise);
  Polygon2d out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d a = p[i], b = p[(i + 1) % p.size()];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * (static_cast<double>(k) / n) + Eigen::Vector2d(jitter(rng), jitter(rng)));
  }
  return out;
}

inline Polygon2d place(Polygon2d p, double x, double y, double deg) {
  const Eigen::Rotation2Dd r(deg * std::numbers::pi / 180);
  for (auto& v : p) v = r * v + Eigen::Vector2d(x, y);
  return p;
}

inline Polygon2d rect(double w, double h) { return {{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}}; }

inline Polygon2d ellipse(double a, double b, int n, bool ccw = true) {
  Polygon2d p;
  for (int i = 0; i < n; ++i) {
    const double t = (ccw ? 1 : -1) * 2 * std::numbers::pi * i / n;
    p.emplace_back(a * std::cos(t), b * std::sin(t));
  }
  return p;
}

inline Scene pile_scene() {
  std::mt19937_64 rng(20190501);
  Scene scene;
  auto add = [&](const Polygon2d& shape, double top, std::vector<Polygon2d> holes = {}) {
    DetectedObject o;
    o.id = static_cast<int>(scene.objects.size()) + 1;
    o.polygon_m = densify(shape, 0.005, 0.0005, rng);
    for (auto& h : holes) o.holes_m.push_back(densify(h, 0.005, 0.0005, rng));
    o.top_height_m = top;
    o.volume_m3 = 0;  // prism estimate
    scene.objects.push_back(std::move(o));
  };
  add(place(rect(0.06, 0.04), 0.0, 0.0, 0), 0.045);
  add(place(rect(0.05, 0.03), 0.058, 0.004, 20), 0.03);             // touches object 1
  add(place(ellipse(0.03, 0.03, 40), 0.15, 0.05, 0), 0.06);          // can
  add(place(ellipse(0.045, 0.045, 48), 0.25, 0.0, 0), 0.05,          // tape roll
      {place(ellipse(0.03, 0.03, 36, false), 0.25, 0.0, 0)});
  add(place({{0, 0}, {0.07, 0}, {0.07, 0.02}, {0.02, 0.02}, {0.02, 0.06}, {0, 0.06}}, -0.03, 0.07, 0), 0.025);
  add(place(rect(0.08, 0.025), 0.1, 0.13, -30), 0.02);               // long box
  add(place(ellipse(0.02, 0.02, 24), 0.2, 0.15, 0), 0.07);
  add(place(rect(0.04, 0.04), 0.3, 0.12, 45), 0.04);
  add(place({{0, -0.035}, {0.07, -0.035}, {0.07, -0.01}, {0.13, -0.01}, {0.13, 0.01}, {0.07, 0.01}, {0.07, 0.035}, {0, 0.035}},
            0.0, 0.25, 10), 0.02);                                    // small dust pan
  add(place({{0, 0}, {0.06, 0}, {0.03, 0.05}}, 0.16, 0.23, 0), 0.03);
  add(place(ellipse(0.025, 0.015, 32), 0.28, 0.26, 30), 0.035);
  return scene;
}

}  // namespace pilegrasp::grasping::bench
