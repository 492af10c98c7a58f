#pragma once
// A UR controller emulator for tests, on 127.0.0.1 with ephemeral ports: Dashboard, RTDE v1/v2,
// two script ports with a 10 Hz dummy state stream, a trapezoidal motion model, the register
// handshake of the uploaded control script, and injectable faults (hardware-protocols.md §4.1).
// It is written from the protocol notes, not from the driver, and shares no code with it.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pilegrasp::test {

struct UrEmulatorOptions {
  int initial_robot_mode = 7;        ///< 7 RUNNING, 3 POWER_OFF, 2 BOOTING
  double boot_time_s = -1;           ///< BOOTING -> POWER_OFF after this (< 0: never)
  double power_on_delay_s = 0.2;     ///< power on -> IDLE
  double brake_release_delay_s = 0.2;///< brake release -> RUNNING
  double max_frequency_hz = 125;     ///< CB3
  bool e_series = false;             ///< controller version 5.11 instead of 3.15
  double protective_unlock_refusal_s = 5.0;  ///< the controller's 5 s rule
  int handshake_register_offset = 24;
  std::array<double, 6> start_tcp{0.1, -0.4, 0.3, 3.14159, 0.0, 0.0};
  std::array<double, 6> start_q{0.0, -1.571, 1.571, -1.571, -1.571, 0.0};
  std::uint64_t seed = 1;
};

enum class MoveFault { None, ProtectiveStop, EmergencyStop, RtdeSilent, TcpReset, ScriptDies };

class UrEmulator {
 public:
  explicit UrEmulator(UrEmulatorOptions options = {});
  ~UrEmulator();
  UrEmulator(const UrEmulator&) = delete;
  UrEmulator& operator=(const UrEmulator&) = delete;

  [[nodiscard]] int dashboard_port() const;
  [[nodiscard]] int rtde_port() const;
  [[nodiscard]] int secondary_port() const;  ///< like 30002
  [[nodiscard]] int realtime_port() const;   ///< like 30003

  // ---- faults
  /// Injects `fault` once a move has run for `after_s` seconds.
  void fault_during_next_move(MoveFault fault, double after_s);
  void trigger_protective_stop();
  void trigger_emergency_stop();
  void set_rtde_silent(bool silent);
  void reset_all_connections();   ///< TCP RST on every open connection
  void kill_script();             ///< program stops (runtime STOPPED)
  void set_never_ready(bool never);
  void set_segmentation(bool on); ///< split every outgoing stream into tiny random chunks
  void set_local_mode(bool on);   ///< script ports close the connection on any write

  // ---- observations
  [[nodiscard]] std::array<double, 6> tcp() const;
  [[nodiscard]] std::array<double, 6> q() const;
  [[nodiscard]] int robot_mode() const;
  [[nodiscard]] int safety_mode() const;
  [[nodiscard]] int runtime_state() const;
  [[nodiscard]] bool moving() const;
  [[nodiscard]] int commands_accepted() const;       ///< non-zero commands started by the handshake
  [[nodiscard]] int input_packages() const;          ///< U packages received from clients
  [[nodiscard]] int programs_received() const;       ///< def...end programs on the script ports
  [[nodiscard]] std::string last_program() const;
  [[nodiscard]] std::vector<std::string> dashboard_log() const;  ///< commands received
  [[nodiscard]] int last_command() const;
  [[nodiscard]] std::array<double, 8> last_command_arguments() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pilegrasp::test
