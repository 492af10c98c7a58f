#pragma once
// The `ur5` Arm plugin class and the `ur5_dry_run` arm that prints, instead of sending, the
// exact messages the driver would send (`PORT<TAB>payload`, numbers %.6f in the C locale).
#include <pilegrasp/devices.hpp>
#include <pilegrasp/ur5/controller.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pilegrasp::ur5 {

/// UR5 joint limits (rad): every joint +-2*pi (UR5 CB3 user manual, joint ranges +-360 deg).
std::vector<double> ur5_joint_min();
std::vector<double> ur5_joint_max();
/// Client-side joint limits of ur_rtde: 3.14 rad/s, 40 rad/s^2.
inline constexpr double kMaxJointSpeed = 3.14;
inline constexpr double kMaxJointAcceleration = 40.0;

/// Common schema of both arms (the network part is ignored by the dry-run arm).
ParamSchema ur5_schema();
Ur5Config ur5_config_from(const Parameters& p);

class Ur5Arm : public Arm {
 public:
  static ParamSchema schema() { return ur5_schema(); }
  /// Joint move, refused (SafetyViolation, nothing sent) outside the joint limits.
  Status move_joints(const std::vector<double>& q, double speed, double acceleration);
  Status recover_protective_stop();
  /// For tests and the CLI: the controller (null before configure).
  Ur5Controller* controller() { return controller_.get(); }
  /// Configure without the plugin host (tests, tools).
  void configure_for_test(const Ur5Config& config, const SafetyEnvelope& envelope);

 protected:
  void do_configure(const Parameters& params) override;
  Status do_move_to(const Pose& target, double speed, double acceleration) override;
  Status do_stop() override;
  Result<ArmState> do_state() override;

 private:
  std::unique_ptr<Ur5Controller> controller_;
  SafetyEnvelope joint_limits_;
};

/// Messages the driver sends, as `PORT<TAB>payload` lines. Binary RTDE packages are rendered
/// as their type letter followed by the named fields; script text has "\n" escaped.
std::vector<std::string> dry_run_connect_lines(const Ur5Config& config);
std::vector<std::string> dry_run_command_lines(const Ur5Config& config, Command command, int sequence,
                                               const std::array<double, kArgumentCount>& args);

/// An arm with a simulated state that records the lines the real driver would send.
class DryRunArm : public Arm {
 public:
  static ParamSchema schema();
  using Sink = std::function<void(const std::string&)>;
  /// Where lines go (default: stdout, one per line).
  void set_sink(Sink sink) { sink_ = std::move(sink); }
  [[nodiscard]] const std::vector<std::string>& lines() const { return lines_; }
  Status move_joints(const std::vector<double>& q, double speed, double acceleration);
  void configure_for_test(const Ur5Config& config, const SafetyEnvelope& envelope, const Pose& start);

 protected:
  void do_configure(const Parameters& params) override;
  Status do_move_to(const Pose& target, double speed, double acceleration) override;
  Status do_stop() override;
  Result<ArmState> do_state() override;

 private:
  void emit(const std::vector<std::string>& lines);
  Ur5Config config_;
  SafetyEnvelope joint_limits_;
  ArmState state_;
  bool connected_ = false;
  int sequence_ = 0;
  Sink sink_;
  std::vector<std::string> lines_;
};

}  // namespace pilegrasp::ur5

namespace pilegrasp::ur5 {
/// A real cell: fixed transforms from the camera-to-robot calibration (docs/hardware.md).
class FixedCell final : public Cell {
 public:
  static ParamSchema schema();
  [[nodiscard]] Eigen::Isometry3d table_to_base() const override { return table_to_base_; }
  [[nodiscard]] std::optional<Eigen::Vector3d> bin_position() const override { return bin_; }
 protected:
  void do_configure(const Parameters& p) override;
 private:
  Eigen::Isometry3d table_to_base_ = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Vector3d> bin_;
};
}  // namespace pilegrasp::ur5
