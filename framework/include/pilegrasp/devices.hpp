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

/// Ground-truth top view of one object (benchmarks only): table-frame outline, holes, top.
struct TrueFootprint {
  int object_id = 0;
  std::string name;
  Polygon2d outer;                 ///< counter-clockwise, table frame, m
  std::vector<Polygon2d> holes;    ///< clockwise
  double top_height_m = 0.0;       ///< highest point above the table
  Eigen::Vector3d centre_of_mass = Eigen::Vector3d::Zero();  ///< table frame
  double mass_kg = 0.0;
};

/// How a cell's physics probe loads a grasp (benchmark-only capability, see Cell::probe_grasp).
struct ProbeOptions {
  double grip_force_n = 0.0;       ///< per finger; 0 = the gripper description's max_grip_force
  double lift_height_m = 0.10;     ///< lift above the grasp height before the disturbance
  double hold_s = 0.2;             ///< hold after the lift before ramping
  /// Disturbance directions in the scaled wrench space (fx, fy, fz, tx/rho, ty/rho, tz/rho),
  /// table frame axes, applied at the object's centre of mass; normalised by the cell.
  std::vector<Eigen::Matrix<double, 6, 1>> directions;
  double torque_length_m = 0.025;  ///< rho: torque = magnitude * rho * direction.tail<3>()
  double max_magnitude_n = 500.0;  ///< ramp end; a direction that holds up to here is censored
  double ramp_rate_n_per_s = 150.0;
  double slip_distance_m = 0.002;  ///< object motion relative to the pads that counts as slip
  double slip_angle_rad = 0.035;   ///< object rotation relative to the pads that counts as slip
};

struct ProbeDirectionResult {
  double magnitude_n = 0.0;        ///< disturbance magnitude at slip (or max when censored)
  bool censored = false;           ///< held up to max_magnitude_n
  bool dropped = false;            ///< lost contact with the pads rather than slipping in them
  double slip_distance_m = 0.0;    ///< relative motion at the end of the ramp
};

struct ProbeResult {
  bool lifted = false;
  double lift_rise_m = 0.0;        ///< rise of the object's centre of mass during the lift
  std::vector<ProbeDirectionResult> directions;  ///< empty when not lifted
  double sim_seconds = 0.0;        ///< simulated time spent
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
  /// Optional reachability check in the table frame (e.g. UR5 inverse kinematics). The planner's
  /// filters call it from several threads at once: it must not change shared state.
  [[nodiscard]] virtual bool reachable(const Pose& tool_in_table) const { return true; }
  /// Where picked objects are dropped (table frame), if the cell has a bin.
  [[nodiscard]] virtual std::optional<Eigen::Vector3d> bin_position() const { return std::nullopt; }

  // Benchmark-only physics probe (index-study). Cells without physics keep the defaults.
  /// Replaces the scene by one object of `object_spec` at a random seeded pose, settled.
  virtual Status place_single_object(const std::string& object_spec, std::uint64_t seed);
  /// Ground-truth footprints of the objects on the table, or nullopt when unsupported.
  [[nodiscard]] virtual std::optional<std::vector<TrueFootprint>> true_footprints() const { return std::nullopt; }
  /// Executes `grasp` (close, lift) and ramps a disturbance wrench along each direction from a
  /// fresh lift; the scene is restored afterwards. NotSupported by default.
  virtual Result<ProbeResult> probe_grasp(const GraspHypothesis& grasp, const ProbeOptions& options);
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
