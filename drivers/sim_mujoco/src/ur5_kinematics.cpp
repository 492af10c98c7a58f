#include <pilegrasp/sim/ur5_kinematics.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pilegrasp::sim {
namespace {

constexpr double kPi = 3.141592653589793;

/// cos and sin of one angle.
struct Trig {
  double cos, sin;
};

Trig trig(double angle) { return {std::cos(angle), std::sin(angle)}; }

/// Standard DH link transform: Rz(theta) Tz(d) Tx(a) Rx(alpha), from the cos/sin of theta and alpha.
Eigen::Isometry3d dh_link(const Trig& theta, double d, double a, const Trig& alpha) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const double ct = theta.cos, st = theta.sin, ca = alpha.cos, sa = alpha.sin;
  t.matrix() << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,            //
      0, sa, ca, d,                             //
      0, 0, 0, 1;
  return t;
}

struct DhTable {
  std::array<double, 6> d, a;
  std::array<Trig, 6> alpha;
};

DhTable table(const Ur5Dh& dh) {
  // The twists are fixed: their cos/sin are computed once, not in every link transform.
  static const std::array<Trig, 6> alpha{trig(kPi / 2), trig(0), trig(0), trig(kPi / 2), trig(-kPi / 2), trig(0)};
  return {{dh.d1, 0, 0, dh.d4, dh.d5, dh.d6}, {0, dh.a2, dh.a3, 0, 0, 0}, alpha};
}

Eigen::Isometry3d link(const DhTable& t, int i, const Trig& theta) {
  return dh_link(theta, t.d[static_cast<std::size_t>(i)], t.a[static_cast<std::size_t>(i)],
                 t.alpha[static_cast<std::size_t>(i)]);
}

/// Flange pose of a chain of six link transforms, multiplied in the order ur5_forward uses.
Eigen::Isometry3d chain(const std::array<Eigen::Isometry3d, 6>& links) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (const auto& l : links) pose = pose * l;
  return pose;
}

double wrap(double angle) {
  while (angle > kPi) angle -= 2 * kPi;
  while (angle < -kPi) angle += 2 * kPi;
  return angle;
}

/// Link transform of the wrapped joint angle: the one built from the raw angle when wrap()
/// leaves it unchanged (most joints), so that the forward check needs no new cos/sin.
Eigen::Isometry3d wrapped_link(const DhTable& t, int i, double raw, const Eigen::Isometry3d& raw_link) {
  return raw >= -kPi && raw <= kPi ? raw_link : link(t, i, trig(wrap(raw)));
}

/// True when the wrist centre p05 is so far from the shoulder (frame 1 origin) that every
/// branch below fails its elbow test |c3| > 1, so none need be tried. Whatever q5 and q6, frame
/// 4's origin lies within |d5| of p05, and within |d4| + |d5| of the x1-y1 plane (z1 . p05 = d4
/// by the choice of q1), so the planar reach r14 is at least
/// sqrt((|p05 - p01| - |d5|)^2 - (|d4| + |d5|)^2), and |c3| > 1 once r14 > |a2| + |a3|.
/// The 10 um margin covers rounding and a flange rotation up to 1e-6 from orthonormal (one
/// further off fails the forward check in every branch anyway).
bool beyond_elbow_reach(const Eigen::Vector3d& p05, const Ur5Dh& dh) {
  constexpr double margin = 1e-5;  // m
  if (dh.a2 * dh.a3 == 0.0) return false;  // the elbow test is then no reach test
  const double lever = (p05 - Eigen::Vector3d(0, 0, dh.d1)).norm() - std::abs(dh.d5) - margin;
  const double offset = std::abs(dh.d4) + std::abs(dh.d5) + margin;
  const double arm = std::abs(dh.a2) + std::abs(dh.a3) + margin;
  return lever > 0 && lever * lever - offset * offset > arm * arm;
}

/// Calls `on_solution(q)` for every analytic solution within the limits and margins that
/// forward kinematics confirms, in a fixed branch order; stops when it returns true.
/// Returns whether it was stopped.
template <class OnSolution>
bool for_each_solution(const Eigen::Isometry3d& flange, const Ur5Limits& limits, const Ur5Dh& dh,
                       OnSolution&& on_solution) {
  const DhTable t = table(dh);
  const Eigen::Matrix3d r06 = flange.linear();
  const Eigen::Vector3d p06 = flange.translation();
  // Wrist centre (frame 5 origin): back along the flange z axis by d6.
  const Eigen::Vector3d p05 = p06 - dh.d6 * r06.col(2);
  const double r_xy = std::hypot(p05.x(), p05.y());
  if (r_xy < dh.d4 + limits.min_shoulder_offset) return false;  // shoulder singularity / inside
  if (beyond_elbow_reach(p05, dh)) return false;
  const double psi = std::atan2(p05.y(), p05.x());
  const double phi = std::acos(std::clamp(dh.d4 / r_xy, -1.0, 1.0));
  // Frame 0 axes seen from frame 6: rows of R06.
  const Eigen::Vector3d x60 = r06.row(0).transpose();
  const Eigen::Vector3d y60 = r06.row(1).transpose();
  for (int s1 : {1, -1}) {
    const double q1 = psi + s1 * phi + kPi / 2;
    const Trig trig1 = trig(q1);
    const double c1 = trig1.cos, s1v = trig1.sin;
    const double c5 = (p06.x() * s1v - p06.y() * c1 - dh.d4) / dh.d6;
    if (std::abs(c5) > 1.0 + 1e-9) continue;
    const Eigen::Isometry3d t01 = link(t, 0, trig1);
    const Eigen::Isometry3d t10_flange = t01.inverse() * flange;
    const double wrist_angle = std::acos(std::clamp(c5, -1.0, 1.0));
    for (int s5 : {1, -1}) {
      const double q5 = s5 * wrist_angle;
      const double sin5 = std::sin(q5);
      if (std::abs(sin5) < limits.min_sin_wrist) continue;  // wrist singularity: q6 undefined
      const double q6 = std::atan2((-x60.y() * s1v + y60.y() * c1) / sin5, (x60.x() * s1v - y60.x() * c1) / sin5);
      // Planar 3R problem for q2, q3, q4 in frame 1.
      const Eigen::Isometry3d t45 = link(t, 4, {std::cos(q5), sin5});
      const Eigen::Isometry3d t56 = link(t, 5, trig(q6));
      const Eigen::Isometry3d t14 = t10_flange * t56.inverse() * t45.inverse();
      const Eigen::Vector3d p14 = t14.translation();
      // Links 2 and 3 turn about z1: the planar problem lives in the x1-y1 plane.
      const double r14 = std::hypot(p14.x(), p14.y());
      const double c3 = (r14 * r14 - dh.a2 * dh.a2 - dh.a3 * dh.a3) / (2 * dh.a2 * dh.a3);
      if (std::abs(c3) > 1.0) continue;  // beyond the arm's reach
      for (int s3 : {1, -1}) {
        const double q3 = s3 * std::acos(c3);
        const Trig trig3 = trig(q3);
        if (std::abs(trig3.sin) < limits.min_sin_elbow) continue;  // stretched out: reach limit
        const double q2 = std::atan2(p14.y(), p14.x()) - std::atan2(dh.a3 * trig3.sin, dh.a2 + dh.a3 * trig3.cos);
        const Eigen::Isometry3d t12 = link(t, 1, trig(q2));
        const Eigen::Isometry3d t23 = link(t, 2, trig3);
        const Eigen::Isometry3d t34 = t23.inverse() * t12.inverse() * t14;
        const double q4 = std::atan2(t34.linear()(1, 0), t34.linear()(0, 0));
        JointVector q{wrap(q1), wrap(q2), wrap(q3), wrap(q4), wrap(q5), wrap(q6)};
        bool within = true;
        for (double v : q) within = within && v >= limits.joint_min && v <= limits.joint_max;
        if (!within) continue;
        // Verify: the closed form has sign branches; keep only exact solutions. This is
        // ur5_forward(q), reusing the link transforms already built for unwrapped angles.
        const Eigen::Isometry3d check = chain({wrapped_link(t, 0, q1, t01), wrapped_link(t, 1, q2, t12),
                                               wrapped_link(t, 2, q3, t23), link(t, 3, trig(q[3])),
                                               wrapped_link(t, 4, q5, t45), wrapped_link(t, 5, q6, t56)});
        if ((check.translation() - p06).norm() > 1e-6 || (check.linear() - r06).norm() > 1e-6) continue;
        if (on_solution(q)) return true;
      }
    }
  }
  return false;
}

}  // namespace

Eigen::Isometry3d ur5_forward(const JointVector& q, const Ur5Dh& dh) {
  const DhTable t = table(dh);
  std::array<Eigen::Isometry3d, 6> links;
  for (int i = 0; i < 6; ++i) links[static_cast<std::size_t>(i)] = link(t, i, trig(q[static_cast<std::size_t>(i)]));
  return chain(links);
}

std::vector<JointVector> ur5_inverse(const Eigen::Isometry3d& flange, const Ur5Limits& limits, const Ur5Dh& dh) {
  std::vector<JointVector> solutions;
  for_each_solution(flange, limits, dh, [&](const JointVector& q) {
    solutions.push_back(q);
    return false;
  });
  return solutions;
}

bool ur5_has_solution(const Eigen::Isometry3d& flange, const Ur5Limits& limits, const Ur5Dh& dh) {
  return for_each_solution(flange, limits, dh, [](const JointVector&) { return true; });
}

std::optional<JointVector> ur5_nearest_solution(const Eigen::Isometry3d& flange, const JointVector& seed,
                                                const Ur5Limits& limits, const Ur5Dh& dh) {
  const auto solutions = ur5_inverse(flange, limits, dh);
  std::optional<JointVector> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const auto& q : solutions) {
    double distance = 0;
    for (int i = 0; i < 6; ++i) distance += std::pow(wrap(q[i] - seed[i]), 2);
    if (distance < best_distance) {
      best_distance = distance;
      best = q;
    }
  }
  return best;
}

}  // namespace pilegrasp::sim
