#pragma once
// Device interfaces: a Cell shared by a Camera, an Arm and a Gripper.
#include <pilegrasp/plugin.hpp>
#include <pilegrasp/safety.hpp>
#include <pilegrasp/types.hpp>

#include <chrono>
#include <functional>
#include <optional>
#include <vector>

namespace pilegrasp {

/// Ground truth a simulated cell may expose, for benchmarks only (never to the planner).
struct GroundTruth {
  std::vector<int> objects_in_workspace;  ///< true object ids still on the table
  std::vector<int> objects_out_of_workspace;  ///< pushed off the workspace (count as left)
  std::vector<int> lifted_last_attempt;   ///< ids lifted by the last grasp
  /// True object id under a table-frame point (x, y), or nullopt (ghost).
  std::function<std::optional<int>(double x, double y)> object_at;
};

/// A work cell: owns what its devices share (the simulated world, or the real cell's
/// transforms). Created once per run, before and destroyed after the devices.
class Cell : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::Cell;
  ~Cell() override;
  /// Table frame to robot base frame.
  [[nodiscard]] virtual Eigen::Isometry3d table_to_base() const = 0;
  /// Prepare a new episode (a new pile in simulation). Seeded.
  Status reset(std::uint64_t seed);
  /// Optional ground truth (benchmarks only).
  [[nodiscard]] virtual std::optional<GroundTruth> ground_truth() const { return std::nullopt; }
  /// Optional reachability check in the table frame (e.g. UR5 inverse kinematics).
  [[nodiscard]] virtual bool reachable(const Pose& tool_in_table) const { return true; }
  /// Where picked objects are dropped (table frame), if the cell has a bin.
  [[nodiscard]] virtual std::optional<Eigen::Vector3d> bin_position() const { return std::nullopt; }
 protected:
  virtual Status do_reset(std::uint64_t seed) { return Status::success(); }
};

class Camera : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::Camera;
  ~Camera() override;
  /// A frame, or Timeout if none arrives before `deadline`; never blocks past it by much.
  Result<RgbdFrame> grab(std::chrono::milliseconds deadline);
 protected:
  virtual Result<RgbdFrame> do_grab(std::chrono::milliseconds deadline) = 0;
};

struct ArmState {
  std::vector<double> joint_positions;  ///< rad
  Pose tool_pose;                       ///< base frame
  bool moving = false;
  bool fault = false;
  std::string mode;                     ///< e.g. "running", "protective_stop"
};

/// The arm. Every motion request is checked against the safety envelope in the framework
/// (this non-virtual wrapper) before the driver can send anything.
class Arm : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::Arm;
  ~Arm() override;
  void set_safety_envelope(const SafetyEnvelope& envelope) { envelope_ = envelope; }
  [[nodiscard]] const SafetyEnvelope& safety_envelope() const { return envelope_; }
  /// Linear move of the tool to `target` (base frame), speed m/s, acceleration m/s^2.
  /// Blocks until reached, faulted or timed out.
  Status move_to(const Pose& target, double speed, double acceleration);
  Status stop();
  Result<ArmState> state();
 protected:
  virtual Status do_move_to(const Pose& target, double speed, double acceleration) = 0;
  virtual Status do_stop() = 0;
  virtual Result<ArmState> do_state() = 0;
 private:
  SafetyEnvelope envelope_;
};

struct GripperStatus {
  bool activated = false;
  bool moving = false;
  bool object_detected = false;
  double width_m = 0.0;
  int fault_code = 0;       ///< device-specific, 0 = none
  std::string fault_text;
};

class Gripper : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::Gripper;
  ~Gripper() override;
  Status activate();
  /// Move to an opening `width` (m) with speed (m/s) and force (N); blocks until stopped.
  Status move(double width, double speed, double force);
  Result<GripperStatus> status();
 protected:
  virtual Status do_activate() = 0;
  virtual Status do_move(double width, double speed, double force) = 0;
  virtual Result<GripperStatus> do_status() = 0;
};

}  // namespace pilegrasp
