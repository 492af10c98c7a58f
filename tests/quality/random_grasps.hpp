#pragma once
// Seeded random pinch grasps for the property and equivalence tests (spec §11's population:
// contacts in a 100 mm square, normals antipodal +-25 deg; outside: tilted 35-55 deg;
// degenerate: mu_n = 0 or mu_f = 0).
#include "golden_cases.hpp"

#include <random>

namespace random_grasps {

enum class Kind { Inside = 0, Outside = 1, Degenerate = 2 };

inline golden::Case make_case(std::mt19937_64& rng, Kind kind) {
  std::uniform_real_distribution<double> u01(0, 1);
  auto uni = [&](double a, double b) { return a + (b - a) * u01(rng); };
  golden::Case c;
  c.id = "random";
  const Eigen::Vector3d centre(uni(-0.05, 0.05), uni(-0.05, 0.05), 0.0);
  const double yaw = uni(0, 2 * M_PI);
  const double half = uni(0.01, 0.04);
  const Eigen::Vector3d axis(std::cos(yaw), std::sin(yaw), 0);
  const Eigen::Vector3d p1 = centre - half * axis, p2 = centre + half * axis;
  const double max_tilt = kind == Kind::Outside ? 55.0 : 25.0;
  const double min_tilt = kind == Kind::Outside ? 35.0 : 0.0;
  auto normal = [&](const Eigen::Vector3d& out) {
    const double tilt = uni(min_tilt, max_tilt) * M_PI / 180 * (u01(rng) < 0.5 ? -1 : 1);
    const double elev = uni(-10, 10) * M_PI / 180;
    Eigen::Vector3d n = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitZ()) * out;
    n = Eigen::AngleAxisd(elev, n.cross(Eigen::Vector3d::UnitZ()).normalized()) * n;
    return n;
  };
  c.grasp = golden::pinch(p1, normal(-axis), p2, normal(axis), Eigen::Vector3d(uni(-0.03, 0.03), uni(-0.03, 0.03), uni(-0.01, 0.01)),
                          uni(0.1, 2.0));
  c.model.max_grip_force = uni(40, 250);
  c.model.friction_coefficient = uni(0.3, 0.9);
  c.model.moment_friction_coefficient = uni(0.002, 0.02);
  if (kind == Kind::Degenerate) {
    if (u01(rng) < 0.7) c.model.moment_friction_coefficient = 0.0;
    else c.model.friction_coefficient = 0.0;
  }
  c.box.center_is_weight = u01(rng) < 0.7;
  c.box.frame = u01(rng) < 0.5 ? pilegrasp::quality::BoxFrame::World : pilegrasp::quality::BoxFrame::Grasp;
  return c;
}

}  // namespace random_grasps
