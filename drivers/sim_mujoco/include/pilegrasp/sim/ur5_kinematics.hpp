#pragma once
// UR5 forward and analytic inverse kinematics with the standard UR5 DH parameters
// (Universal Robots' published table; closed form after Hawkins 2013).
#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <vector>

namespace pilegrasp::sim {

using JointVector = std::array<double, 6>;

struct Ur5Dh {
  double d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823;
};

struct Ur5Limits {
  double joint_min = -2.0 * 3.141592653589793;  ///< rad, every joint (UR5: +-360 deg)
  double joint_max = 2.0 * 3.141592653589793;
  /// Margins that keep a solution away from the three UR singularities.
  double min_sin_wrist = 0.05;      ///< |sin q5| (wrist singularity)
  double min_sin_elbow = 0.05;      ///< |sin q3| (elbow stretched out = edge of reach)
  double min_shoulder_offset = 0.01;///< m beyond d4 of the wrist centre from the base z axis
};

/// Flange pose in the base frame.
Eigen::Isometry3d ur5_forward(const JointVector& q, const Ur5Dh& dh = {});

/// All (up to 8) analytic solutions for a flange pose, each verified by forward kinematics
/// and within the limits/margins; empty when the pose is out of reach.
std::vector<JointVector> ur5_inverse(const Eigen::Isometry3d& flange_in_base, const Ur5Limits& limits = {},
                                     const Ur5Dh& dh = {});

/// Whether ur5_inverse would return any solution (the same branches, checks and tolerances),
/// stopping at the first verified one: the reachability test.
bool ur5_has_solution(const Eigen::Isometry3d& flange_in_base, const Ur5Limits& limits = {}, const Ur5Dh& dh = {});

/// The solution nearest `seed` (joint-space distance), or nullopt when unreachable.
std::optional<JointVector> ur5_nearest_solution(const Eigen::Isometry3d& flange_in_base, const JointVector& seed,
                                                const Ur5Limits& limits = {}, const Ur5Dh& dh = {});

}  // namespace pilegrasp::sim
