#include <pilegrasp/safety.hpp>

#include <cmath>
#include <sstream>

namespace pilegrasp {

namespace {
std::string num(double x) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  o << x;
  return o.str();
}
}  // namespace

Status check_motion(const SafetyEnvelope& env, const Pose& target, double speed, double acceleration) {
  static const char* axis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(target.position[k]))
      return Status::error(ErrorCode::SafetyViolation, std::string("target ") + axis[k] + " is not finite");
    if (!std::isfinite(target.rotation[k]))
      return Status::error(ErrorCode::SafetyViolation, std::string("target r") + axis[k] + " is not finite");
  }
  if (target.rotation.norm() > 2 * M_PI + 1e-9)
    return Status::error(ErrorCode::SafetyViolation, "target rotation vector longer than 2*pi (" + num(target.rotation.norm()) + ")");
  for (int k = 0; k < 3; ++k) {
    if (target.position[k] < env.workspace_min[k] || target.position[k] > env.workspace_max[k])
      return Status::error(ErrorCode::SafetyViolation,
                           std::string("target ") + axis[k] + " = " + num(target.position[k]) + " m is outside the workspace [" +
                               num(env.workspace_min[k]) + ", " + num(env.workspace_max[k]) + "]");
  }
  if (!std::isfinite(speed) || speed <= 0 || speed > env.max_tool_speed)
    return Status::error(ErrorCode::SafetyViolation,
                         "tool speed " + num(speed) + " m/s is outside (0, " + num(env.max_tool_speed) + "]");
  if (!std::isfinite(acceleration) || acceleration <= 0 || acceleration > env.max_tool_acceleration)
    return Status::error(ErrorCode::SafetyViolation, "tool acceleration " + num(acceleration) + " m/s^2 is outside (0, " +
                                                         num(env.max_tool_acceleration) + "]");
  return Status::success();
}

Status check_joints(const SafetyEnvelope& env, const std::vector<double>& q, double speed, double acceleration) {
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) return Status::error(ErrorCode::SafetyViolation, "joint " + std::to_string(i) + " is not finite");
    if (i < env.joint_min.size() && q[i] < env.joint_min[i])
      return Status::error(ErrorCode::SafetyViolation, "joint " + std::to_string(i) + " = " + num(q[i]) + " rad is below its limit " + num(env.joint_min[i]));
    if (i < env.joint_max.size() && q[i] > env.joint_max[i])
      return Status::error(ErrorCode::SafetyViolation, "joint " + std::to_string(i) + " = " + num(q[i]) + " rad is above its limit " + num(env.joint_max[i]));
  }
  if (!std::isfinite(speed) || speed <= 0) return Status::error(ErrorCode::SafetyViolation, "joint speed must be finite and > 0");
  if (!std::isfinite(acceleration) || acceleration <= 0) return Status::error(ErrorCode::SafetyViolation, "joint acceleration must be finite and > 0");
  return Status::success();
}

}  // namespace pilegrasp
