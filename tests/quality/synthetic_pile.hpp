#pragma once
// Synthetic 11-object pile and its pinch hypotheses (bench_quality's BM_rank_pile_with_bounds and
// the ranking test): boxes and cylinders of plausible size, density 500 kg/m^3 as in
// configs/plan_paper.yaml, pinch hypotheses from parallel lines every 5 mm and every 10 deg over the
// top-view contour (the parallel_lines sampler's defaults), contacts 20 mm below the top, the 85 mm
// stroke filter.
#include <pilegrasp/types.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace synthetic_pile {

struct PileObject {
  bool cylinder = false;
  double a = 0, b = 0, height = 0;  // box: half extents a x b; cylinder: radius a
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double yaw = 0;
};

inline std::vector<std::vector<pilegrasp::GraspWrenchInput>> pile_hypotheses() {
  std::mt19937_64 rng(110011);
  std::uniform_real_distribution<double> u01(0, 1);
  auto uni = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  std::vector<std::vector<pilegrasp::GraspWrenchInput>> out;
  for (int k = 0; k < 11; ++k) {
    PileObject o;
    o.cylinder = k % 3 == 2;
    o.a = o.cylinder ? uni(0.02, 0.04) : uni(0.02, 0.06);
    o.b = o.cylinder ? o.a : uni(0.015, 0.04);
    o.height = uni(0.03, 0.08);
    o.centre = Eigen::Vector2d(uni(-0.2, 0.2), uni(-0.2, 0.2));
    o.yaw = uni(0, M_PI);
    const double mass = 500.0 * (o.cylinder ? M_PI * o.a * o.a : 4 * o.a * o.b) * o.height;
    const double z = o.height - 0.02;
    std::vector<pilegrasp::GraspWrenchInput> hyps;
    const double reach = std::hypot(o.a, o.b);
    for (int deg = 0; deg < 180; deg += 10) {
      const double th = deg * M_PI / 180 - o.yaw;  // grasp axis in the object frame
      const Eigen::Vector2d axis(std::cos(th), std::sin(th)), side(-axis.y(), axis.x());
      for (double off = -reach; off <= reach; off += 0.005) {
        // Chord of the line {off * side + t * axis} through the contour, outward normals at its ends.
        double t0 = 0, t1 = 0;
        Eigen::Vector2d n0 = Eigen::Vector2d::Zero(), n1 = Eigen::Vector2d::Zero();
        const Eigen::Vector2d base = off * side;
        if (o.cylinder) {
          if (std::abs(off) >= o.a - 0.002) continue;
          const double h = std::sqrt(o.a * o.a - off * off);
          t0 = -h, t1 = h;
          n0 = (base + t0 * axis).normalized(), n1 = (base + t1 * axis).normalized();
        } else {
          // Slab intersection with |x| <= a, |y| <= b; the entering/leaving slab gives the normal.
          double lo = -1e9, hi = 1e9;
          Eigen::Vector2d nlo = Eigen::Vector2d::Zero(), nhi = Eigen::Vector2d::Zero();
          bool ok = true;
          for (int d = 0; d < 2 && ok; ++d) {
            const double half = d == 0 ? o.a : o.b;
            if (std::abs(axis[d]) < 1e-12) {
              ok = std::abs(base[d]) < half;
              continue;
            }
            double ta = (-half - base[d]) / axis[d], tb = (half - base[d]) / axis[d];
            Eigen::Vector2d na = Eigen::Vector2d::Zero(), nb = Eigen::Vector2d::Zero();
            na[d] = -1, nb[d] = 1;
            if (ta > tb) std::swap(ta, tb), std::swap(na, nb);
            if (ta > lo) lo = ta, nlo = na;
            if (tb < hi) hi = tb, nhi = nb;
          }
          if (!ok || hi - lo < 0.01) continue;
          // Skip lines that hit within 2 mm of a corner (the normal is ambiguous there).
          auto near_corner = [&](double t) {
            const Eigen::Vector2d p = base + t * axis;
            return o.a - std::abs(p.x()) < 0.002 && o.b - std::abs(p.y()) < 0.002;
          };
          if (near_corner(lo) || near_corner(hi)) continue;
          t0 = lo, t1 = hi, n0 = nlo, n1 = nhi;
        }
        if (t1 - t0 > 0.085 || t1 - t0 < 0.01) continue;  // stroke filter / finger clearance
        const Eigen::Rotation2Dd rot(o.yaw);
        auto world = [&](const Eigen::Vector2d& p) { return Eigen::Vector3d((rot * p + o.centre).x(), (rot * p + o.centre).y(), z); };
        auto world_n = [&](const Eigen::Vector2d& n) { const Eigen::Vector2d r = rot * n; return Eigen::Vector3d(r.x(), r.y(), 0); };
        pilegrasp::GraspWrenchInput g;
        g.contacts = {pilegrasp::Contact{world(base + t0 * axis), world_n(n0)}, pilegrasp::Contact{world(base + t1 * axis), world_n(n1)}};
        g.centroid = Eigen::Vector3d(o.centre.x(), o.centre.y(), o.height / 2);
        g.mass_kg = mass;
        hyps.push_back(g);
      }
    }
    out.push_back(std::move(hyps));
  }
  return out;
}

}  // namespace synthetic_pile
