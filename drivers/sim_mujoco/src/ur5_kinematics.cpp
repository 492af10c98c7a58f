#include <pilegrasp/sim/ur5_kinematics.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pilegrasp::sim {
namespace {

constexpr double kPi = 3.141592653589793;

/// Standard DH link transform: Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d dh_link(double theta, double d, double a, double alpha) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha), sa = std::sin(alpha);
  t.matrix() << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,            //
      0, sa, ca, d,                             //
      0, 0, 0, 1;
  return t;
}

struct DhTable {
  std::array<double, 6> d, a, alpha;
};

DhTable table(const Ur5Dh& dh) {
  return {{dh.d1, 0, 0, dh.d4, dh.d5, dh.d6}, {0, dh.a2, dh.a3, 0, 0, 0}, {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0}};
}

double wrap(double angle) {
  while (angle > kPi) angle -= 2 * kPi;
  while (angle < -kPi) angle += 2 * kPi;
  return angle;
}

}  // namespace

Eigen::Isometry3d ur5_forward(const JointVector& q, const Ur5Dh& dh) {
  const DhTable t = table(dh);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) pose = pose * dh_link(q[i], t.d[i], t.a[i], t.alpha[i]);
  return pose;
}

std::vector<JointVector> ur5_inverse(const Eigen::Isometry3d& flange, const Ur5Limits& limits, const Ur5Dh& dh) {
  std::vector<JointVector> solutions;
  const DhTable t = table(dh);
  const Eigen::Matrix3d r06 = flange.linear();
  const Eigen::Vector3d p06 = flange.translation();
  // Wrist centre (frame 5 origin): back along the flange z axis by d6.
  const Eigen::Vector3d p05 = p06 - dh.d6 * r06.col(2);
  const double r_xy = std::hypot(p05.x(), p05.y());
  if (r_xy < dh.d4 + limits.min_shoulder_offset) return solutions;  // shoulder singularity / inside
  const double psi = std::atan2(p05.y(), p05.x());
  const double phi = std::acos(std::clamp(dh.d4 / r_xy, -1.0, 1.0));
  for (int s1 : {1, -1}) {
    const double q1 = psi + s1 * phi + kPi / 2;
    const double c1 = std::cos(q1), s1v = std::sin(q1);
    const double c5 = (p06.x() * s1v - p06.y() * c1 - dh.d4) / dh.d6;
    if (std::abs(c5) > 1.0 + 1e-9) continue;
    for (int s5 : {1, -1}) {
      const double q5 = s5 * std::acos(std::clamp(c5, -1.0, 1.0));
      const double sin5 = std::sin(q5);
      if (std::abs(sin5) < limits.min_sin_wrist) continue;  // wrist singularity: q6 undefined
      // Frame 0 axes seen from frame 6: rows of R06.
      const Eigen::Vector3d x60 = r06.row(0).transpose();
      const Eigen::Vector3d y60 = r06.row(1).transpose();
      const double q6 = std::atan2((-x60.y() * s1v + y60.y() * c1) / sin5, (x60.x() * s1v - y60.x() * c1) / sin5);
      // Planar 3R problem for q2, q3, q4 in frame 1.
      const Eigen::Isometry3d t01 = dh_link(q1, t.d[0], t.a[0], t.alpha[0]);
      const Eigen::Isometry3d t45 = dh_link(q5, t.d[4], t.a[4], t.alpha[4]);
      const Eigen::Isometry3d t56 = dh_link(q6, t.d[5], t.a[5], t.alpha[5]);
      const Eigen::Isometry3d t14 = t01.inverse() * flange * t56.inverse() * t45.inverse();
      const Eigen::Vector3d p14 = t14.translation();
      // Links 2 and 3 turn about z1: the planar problem lives in the x1-y1 plane.
      const double r14 = std::hypot(p14.x(), p14.y());
      const double c3 = (r14 * r14 - dh.a2 * dh.a2 - dh.a3 * dh.a3) / (2 * dh.a2 * dh.a3);
      if (std::abs(c3) > 1.0) continue;  // beyond the arm's reach
      for (int s3 : {1, -1}) {
        const double q3 = s3 * std::acos(c3);
        if (std::abs(std::sin(q3)) < limits.min_sin_elbow) continue;  // stretched out: reach limit
        const double q2 = std::atan2(p14.y(), p14.x()) - std::atan2(dh.a3 * std::sin(q3), dh.a2 + dh.a3 * std::cos(q3));
        const Eigen::Isometry3d t12 = dh_link(q2, t.d[1], t.a[1], t.alpha[1]);
        const Eigen::Isometry3d t23 = dh_link(q3, t.d[2], t.a[2], t.alpha[2]);
        const Eigen::Isometry3d t34 = t23.inverse() * t12.inverse() * t14;
        const double q4 = std::atan2(t34.linear()(1, 0), t34.linear()(0, 0));
        JointVector q{wrap(q1), wrap(q2), wrap(q3), wrap(q4), wrap(q5), wrap(q6)};
        bool within = true;
        for (double v : q) within = within && v >= limits.joint_min && v <= limits.joint_max;
        if (!within) continue;
        // Verify: the closed form has sign branches; keep only exact solutions.
        const Eigen::Isometry3d check = ur5_forward(q, dh);
        if ((check.translation() - p06).norm() > 1e-6 || (check.linear() - r06).norm() > 1e-6) continue;
        solutions.push_back(q);
      }
    }
  }
  return solutions;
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
