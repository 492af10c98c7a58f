#pragma once
// The safety envelope every motion request passes before it leaves the process.
#include <pilegrasp/status.hpp>
#include <pilegrasp/types.hpp>

#include <vector>

namespace pilegrasp {

struct SafetyEnvelope {
  Eigen::Vector3d workspace_min{-1.0, -1.0, -0.05};  ///< m, robot base frame
  Eigen::Vector3d workspace_max{1.0, 1.0, 1.0};
  double max_tool_speed = 0.5;          ///< m/s
  double max_tool_acceleration = 1.5;   ///< m/s^2
  std::vector<double> joint_min;        ///< rad; empty = not checked
  std::vector<double> joint_max;
};

/// Ok, or SafetyViolation naming the offending value. Rejects NaN/Inf everywhere.
Status check_motion(const SafetyEnvelope& env, const Pose& target, double speed, double acceleration);
Status check_joints(const SafetyEnvelope& env, const std::vector<double>& q, double speed, double acceleration);

}  // namespace pilegrasp
