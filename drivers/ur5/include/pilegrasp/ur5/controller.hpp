#pragma once
// The UR5 controller client: brings the robot up through the Dashboard, streams its state
// over RTDE, uploads the control script and runs movel / movej / stopl through the register
// handshake, turning every fault it can see into a bounded-time Status.
#include <pilegrasp/types.hpp>
#include <pilegrasp/ur5/clients.hpp>
#include <pilegrasp/ur5/urscript.hpp>

#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp::ur5 {

// Controller enums (URCL ur/datatypes.h).
enum class RobotMode : int { NoController = -1, Disconnected = 0, ConfirmSafety = 1, Booting = 2, PowerOff = 3, PowerOn = 4, Idle = 5, Backdrive = 6, Running = 7, UpdatingFirmware = 8 };
enum class SafetyMode : int { Normal = 1, Reduced = 2, ProtectiveStop = 3, Recovery = 4, SafeguardStop = 5, SystemEmergencyStop = 6, RobotEmergencyStop = 7, Violation = 8, Fault = 9 };
enum class RuntimeState : int { Stopping = 0, Stopped = 1, Playing = 2, Pausing = 3, Paused = 4, Resuming = 5 };
inline constexpr std::uint32_t kSafetyBitProtectiveStop = 1u << 2;
inline constexpr std::uint32_t kSafetyBitEmergencyStopped = 1u << 7;
const char* robot_mode_name(int mode);
const char* safety_mode_name(int mode);

struct Ur5Config {
  std::string host = "127.0.0.1";
  int dashboard_port = 29999;
  int rtde_port = 30004;
  int script_port = 30003;
  double rtde_frequency_hz = 125.0;
  RegisterLayout registers;
  bool power_on_at_start = true;     ///< send `power on` / `brake release` if needed
  double connect_timeout_s = 2.0;
  double dashboard_timeout_s = 2.0;
  double rtde_silence_timeout_s = 0.5;  ///< no package for this long = link dead
  double power_on_timeout_s = 30.0;
  double script_start_timeout_s = 5.0;  ///< until runtime_state PLAYING
  double ready_timeout_s = 3.0;         ///< until the script says ready (ur_rtde: 3 s)
  double move_timeout_s = 60.0;         ///< until the script says done
  double unlock_wait_s = 6.0;           ///< protective stop: wait before unlocking (>= 5 s)
};

/// The state the driver reads from RTDE.
struct RobotSnapshot {
  double timestamp = 0;
  std::array<double, 6> q{};
  Pose tcp;
  int robot_mode = 0;
  int safety_mode = 0;
  std::uint32_t safety_status_bits = 0;
  int runtime_state = 0;
  int script_state = 0;     ///< output_int_register[offset]
  int done_sequence = 0;    ///< output_int_register[offset + 1]
  std::uint64_t counter = 0;
  std::chrono::steady_clock::time_point received;
  [[nodiscard]] bool protective_stop() const { return safety_mode == 3 || (safety_status_bits & kSafetyBitProtectiveStop); }
  [[nodiscard]] bool emergency_stop() const {
    return safety_mode == 6 || safety_mode == 7 || (safety_status_bits & kSafetyBitEmergencyStopped);
  }
};

/// The RTDE recipes the driver uses (exact names, in order).
std::vector<std::string> output_recipe(const RegisterLayout& r);
std::vector<std::string> input_recipe(const RegisterLayout& r);
/// Values of one handshake input package, in input_recipe() order.
std::vector<double> handshake_inputs(Command command, int sequence, const std::array<double, kArgumentCount>& args);

class Ur5Controller {
 public:
  explicit Ur5Controller(Ur5Config config);
  ~Ur5Controller();
  /// Dashboard + RTDE + power up + script upload. Idempotent; reconnects what was lost.
  Status connect();
  void disconnect();
  /// Linear tool move (blocks until done, faulted or timed out).
  Status move_linear(const Pose& target, double speed, double acceleration);
  /// Joint move; `q` has 6 finite values (the caller checks the joint limits).
  Status move_joints(const std::vector<double>& q, double speed, double acceleration);
  /// Decelerates a running move (dashboard `stop`) or sends STOPL when idle.
  Status stop(double deceleration = 1.5);
  /// Waits out the 5 s rule, unlocks the protective stop and re-uploads the script.
  Status recover_protective_stop();
  Result<RobotSnapshot> snapshot() const;
  [[nodiscard]] bool moving() const { return moving_; }
  [[nodiscard]] const Ur5Config& config() const { return config_; }
  /// Last dashboard reply (for diagnostics and tests).
  [[nodiscard]] std::string last_dashboard_reply() const;
  [[nodiscard]] bool script_running() const { return script_loaded_; }
  /// Dashboard command with the configured timeout.
  Result<std::string> dashboard(const std::string& line);

 private:
  Status connect_rtde();
  Status power_up();
  Status upload_script();
  Status run_command(Command command, const std::array<double, kArgumentCount>& args, double timeout_s);
  Status fresh_snapshot(RobotSnapshot& out) const;
  Status check_ready_for_motion(const RobotSnapshot& s) const;
  Status fail_motion(Status why);
  Result<RobotSnapshot> wait_for(const std::function<bool(const RobotSnapshot&)>& pred, double timeout_s, const std::string& what);

  Ur5Config config_;
  DashboardClient dashboard_;
  RtdeClient rtde_;
  ScriptClient script_;
  int input_recipe_id_ = -1;
  std::array<int, 10> index_{};  ///< output field indices
  int sequence_ = 0;
  std::atomic<bool> script_loaded_{false};
  std::atomic<bool> moving_{false};
  std::optional<std::chrono::steady_clock::time_point> protective_stop_seen_;
  mutable std::mutex dashboard_mutex_;
  std::string last_dashboard_reply_;
};

}  // namespace pilegrasp::ur5
