#include <pilegrasp/ur5/controller.hpp>

#include <cmath>
#include <thread>

namespace pilegrasp::ur5 {

using Clock = std::chrono::steady_clock;

namespace {
enum Field { kTimestamp, kActualQ, kActualTcp, kRobotMode, kSafetyMode, kSafetyBits, kRuntimeState, kScriptState, kDoneSequence, kFieldCount };

const char* runtime_state_name(int s) {
  static const char* names[] = {"STOPPING", "STOPPED", "PLAYING", "PAUSING", "PAUSED", "RESUMING"};
  return s >= 0 && s <= 5 ? names[s] : "UNKNOWN";
}
std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", s);
  return buf;
}
bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }
}  // namespace

const char* robot_mode_name(int m) {
  static const char* names[] = {"NO_CONTROLLER", "DISCONNECTED", "CONFIRM_SAFETY", "BOOTING", "POWER_OFF",
                                "POWER_ON", "IDLE", "BACKDRIVE", "RUNNING", "UPDATING_FIRMWARE"};
  return m >= -1 && m <= 8 ? names[m + 1] : "UNKNOWN";
}
const char* safety_mode_name(int m) {
  static const char* names[] = {"NORMAL", "REDUCED", "PROTECTIVE_STOP", "RECOVERY", "SAFEGUARD_STOP", "SYSTEM_EMERGENCY_STOP",
                                "ROBOT_EMERGENCY_STOP", "VIOLATION", "FAULT", "VALIDATE_JOINT_ID", "UNDEFINED",
                                "AUTOMATIC_MODE_SAFEGUARD_STOP", "SYSTEM_THREE_POSITION_ENABLING_STOP"};
  return m >= 1 && m <= 13 ? names[m - 1] : "UNKNOWN";
}

std::vector<std::string> output_recipe(const RegisterLayout& r) {
  return {"timestamp", "actual_q", "actual_TCP_pose", "robot_mode", "safety_mode", "safety_status_bits", "runtime_state",
          "output_int_register_" + std::to_string(r.state_int()), "output_int_register_" + std::to_string(r.done_sequence_int())};
}
std::vector<std::string> input_recipe(const RegisterLayout& r) {
  std::vector<std::string> names = {"input_int_register_" + std::to_string(r.command_int()),
                                    "input_int_register_" + std::to_string(r.sequence_int())};
  for (int k = 0; k < kArgumentCount; ++k) names.push_back("input_double_register_" + std::to_string(r.argument_double(k)));
  return names;
}
std::vector<double> handshake_inputs(Command command, int sequence, const std::array<double, kArgumentCount>& args) {
  std::vector<double> v = {static_cast<double>(command), static_cast<double>(sequence)};
  v.insert(v.end(), args.begin(), args.end());
  return v;
}

Ur5Controller::Ur5Controller(Ur5Config config) : config_(std::move(config)) {}
Ur5Controller::~Ur5Controller() { disconnect(); }

void Ur5Controller::disconnect() {
  script_.close();
  rtde_.close();
  dashboard_.close();
  script_loaded_ = false;
}

Result<std::string> Ur5Controller::dashboard(const std::string& line) {
  std::lock_guard<std::mutex> lock(dashboard_mutex_);
  if (!dashboard_.connected()) {
    Status s = dashboard_.connect(config_.host, config_.dashboard_port, Seconds(config_.connect_timeout_s));
    if (!s.ok()) return s;
  }
  auto r = dashboard_.command(line, Seconds(config_.dashboard_timeout_s));
  if (!r.ok() && r.status().code == ErrorCode::Disconnected) {
    // The connection went stale (reset while idle): reconnect once and resend.
    Status s = dashboard_.connect(config_.host, config_.dashboard_port, Seconds(config_.connect_timeout_s));
    if (!s.ok()) return s;
    r = dashboard_.command(line, Seconds(config_.dashboard_timeout_s));
  }
  if (r.ok()) last_dashboard_reply_ = r.value();
  return r;
}

std::string Ur5Controller::last_dashboard_reply() const {
  std::lock_guard<std::mutex> lock(dashboard_mutex_);
  return last_dashboard_reply_;
}

Status Ur5Controller::connect_rtde() {
  const Seconds t(config_.connect_timeout_s);
  script_loaded_ = false;
  Status s = rtde_.connect(config_.host, config_.rtde_port, t);
  if (!s.ok()) return s;
  if (!(s = rtde_.negotiate_protocol(2, t)).ok()) return s;
  auto version = rtde_.controller_version(t);
  if (!version.ok()) return version.status();
  const auto outputs = output_recipe(config_.registers);
  if (!(s = rtde_.setup_outputs(outputs, config_.rtde_frequency_hz, t)).ok()) return s;
  for (int f = 0; f < kFieldCount; ++f) index_[static_cast<std::size_t>(f)] = rtde_.output_index(outputs[static_cast<std::size_t>(f)]);
  auto id = rtde_.setup_inputs(input_recipe(config_.registers), t);
  if (!id.ok()) return id.status();
  input_recipe_id_ = id.value();
  if (!(s = rtde_.start(t)).ok()) return s;
  if (!rtde_.wait_newer(0, Seconds(config_.rtde_silence_timeout_s)))
    return Status::error(ErrorCode::Timeout, "RTDE: no data package within " + seconds_text(config_.rtde_silence_timeout_s) + " s of start");
  return Status::success();
}

Status Ur5Controller::fresh_snapshot(RobotSnapshot& out) const {
  if (!rtde_.connected()) return Status::error(ErrorCode::Disconnected, "UR5: RTDE link lost (" + rtde_.disconnect_reason() + ")");
  const auto sample = rtde_.latest();
  if (!sample) return Status::error(ErrorCode::NotReady, "UR5: no RTDE data yet");
  const double age = std::chrono::duration<double>(Clock::now() - sample->received).count();
  if (age > config_.rtde_silence_timeout_s)
    return Status::error(ErrorCode::Timeout, "UR5: RTDE silent for " + seconds_text(age) + " s (limit " + seconds_text(config_.rtde_silence_timeout_s) + " s)");
  const auto& f = sample->fields;
  const auto field = [&](Field k) -> const std::vector<double>& { return f[static_cast<std::size_t>(index_[static_cast<std::size_t>(k)])]; };
  out.timestamp = field(kTimestamp)[0];
  for (std::size_t i = 0; i < 6; ++i) out.q[i] = field(kActualQ)[i];
  const auto& tcp = field(kActualTcp);
  out.tcp.position = Eigen::Vector3d(tcp[0], tcp[1], tcp[2]);
  out.tcp.rotation = Eigen::Vector3d(tcp[3], tcp[4], tcp[5]);
  out.robot_mode = static_cast<int>(field(kRobotMode)[0]);
  out.safety_mode = static_cast<int>(field(kSafetyMode)[0]);
  out.safety_status_bits = static_cast<std::uint32_t>(field(kSafetyBits)[0]);
  out.runtime_state = static_cast<int>(field(kRuntimeState)[0]);
  out.script_state = static_cast<int>(field(kScriptState)[0]);
  out.done_sequence = static_cast<int>(field(kDoneSequence)[0]);
  out.counter = sample->counter;
  out.received = sample->received;
  return Status::success();
}

Result<RobotSnapshot> Ur5Controller::snapshot() const {
  RobotSnapshot s;
  Status st = fresh_snapshot(s);
  if (!st.ok()) return st;
  return s;
}

Result<RobotSnapshot> Ur5Controller::wait_for(const std::function<bool(const RobotSnapshot&)>& pred, double timeout_s,
                                              const std::string& what) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(Seconds(timeout_s));
  while (true) {
    RobotSnapshot s;
    Status st = fresh_snapshot(s);
    if (!st.ok()) return st;
    if (pred(s)) return s;
    if (Clock::now() >= deadline)
      return Status::error(ErrorCode::Timeout, "UR5: " + what + " did not happen within " + seconds_text(timeout_s) + " s");
    if (!rtde_.wait_newer(s.counter, Seconds(config_.rtde_silence_timeout_s))) {
      if (!rtde_.connected()) return Status::error(ErrorCode::Disconnected, "UR5: RTDE link lost (" + rtde_.disconnect_reason() + ")");
      return Status::error(ErrorCode::Timeout, "UR5: RTDE silent for " + seconds_text(config_.rtde_silence_timeout_s) + " s while waiting for " + what);
    }
  }
}

Status Ur5Controller::power_up() {
  RobotSnapshot s;
  Status st = fresh_snapshot(s);
  if (!st.ok()) return st;
  if (s.robot_mode == static_cast<int>(RobotMode::Running)) return Status::success();
  if (!config_.power_on_at_start)
    return Status::error(ErrorCode::NotReady, std::string("UR5: robot mode is ") + robot_mode_name(s.robot_mode) +
                                                  " and power_on_at_start is off");
  const double t = config_.power_on_timeout_s;
  if (s.robot_mode < static_cast<int>(RobotMode::PowerOff)) {
    auto booted = wait_for([](const RobotSnapshot& x) { return x.robot_mode >= static_cast<int>(RobotMode::PowerOff); }, t,
                           std::string("leaving robot mode ") + robot_mode_name(s.robot_mode));
    if (!booted.ok()) return Status::error(ErrorCode::NotReady, booted.status().message);
    s = booted.value();
  }
  if (s.robot_mode == static_cast<int>(RobotMode::PowerOff)) {
    auto r = dashboard("power on");
    if (!r.ok()) return r.status();
    if (!starts_with(r.value(), "Powering on")) return Status::error(ErrorCode::DeviceFault, "UR5: 'power on' answered '" + r.value() + "'");
    auto idle = wait_for([](const RobotSnapshot& x) { return x.robot_mode == 5 || x.robot_mode == 7; }, t, "power on (Robotmode IDLE)");
    if (!idle.ok()) return Status::error(ErrorCode::NotReady, idle.status().message);
    s = idle.value();
  }
  if (s.robot_mode != static_cast<int>(RobotMode::Running)) {
    auto r = dashboard("brake release");
    if (!r.ok()) return r.status();
    if (!starts_with(r.value(), "Brake releasing")) return Status::error(ErrorCode::DeviceFault, "UR5: 'brake release' answered '" + r.value() + "'");
    auto running = wait_for([](const RobotSnapshot& x) { return x.robot_mode == 7; }, t, "brake release (Robotmode RUNNING)");
    if (!running.ok()) return Status::error(ErrorCode::NotReady, running.status().message);
  }
  return Status::success();
}

Status Ur5Controller::upload_script() {
  script_loaded_ = false;
  RobotSnapshot s;
  Status st = fresh_snapshot(s);
  if (!st.ok()) return st;
  if (s.runtime_state == static_cast<int>(RuntimeState::Playing)) {
    auto r = dashboard("stop");
    if (!r.ok()) return r.status();
    auto stopped = wait_for([](const RobotSnapshot& x) { return x.runtime_state == 1; }, config_.dashboard_timeout_s, "program stop");
    if (!stopped.ok()) return stopped.status();
  }
  // Clear the command register first so the new script does not run a stale command.
  st = rtde_.send_inputs(input_recipe_id_, handshake_inputs(Command::None, sequence_, {}), Seconds(config_.dashboard_timeout_s));
  if (!st.ok()) return st;
  if (!script_.connected()) {
    st = script_.connect(config_.host, config_.script_port, Seconds(config_.connect_timeout_s));
    if (!st.ok()) return st;
  }
  st = script_.send(control_script(config_.registers), Seconds(config_.dashboard_timeout_s));
  if (!st.ok()) return st;
  auto playing = wait_for([](const RobotSnapshot& x) { return x.runtime_state == 2; }, config_.script_start_timeout_s,
                          "control script start (runtime_state PLAYING)");
  if (!playing.ok()) return playing.status();
  auto ready = wait_for([](const RobotSnapshot& x) { return x.script_state == 1 || x.runtime_state != 2; }, config_.ready_timeout_s,
                        "control script ready signal");
  if (!ready.ok()) return ready.status();
  if (ready.value().runtime_state != 2) return Status::error(ErrorCode::DeviceFault, "UR5: control script stopped right after start");
  script_loaded_ = true;
  return Status::success();
}

Status Ur5Controller::connect() {
  if (!dashboard_.connected()) {
    std::lock_guard<std::mutex> lock(dashboard_mutex_);
    Status s = dashboard_.connect(config_.host, config_.dashboard_port, Seconds(config_.connect_timeout_s));
    if (!s.ok()) return s;
  }
  if (!rtde_.connected()) {
    Status s = connect_rtde();
    if (!s.ok()) return s;
  }
  Status s = power_up();
  if (!s.ok()) return s;
  RobotSnapshot snap;
  if (!(s = fresh_snapshot(snap)).ok()) return s;
  if (snap.emergency_stop())
    return Status::error(ErrorCode::DeviceFault, std::string("UR5: emergency stop active (") + safety_mode_name(snap.safety_mode) + ")");
  if (snap.protective_stop()) {
    if (!protective_stop_seen_) protective_stop_seen_ = Clock::now();
    return Status::error(ErrorCode::DeviceFault, "UR5: protective stop active; recover_protective_stop() unlocks it");
  }
  if (!script_loaded_ || snap.runtime_state != 2 || !script_.connected()) return upload_script();
  return Status::success();
}

Status Ur5Controller::check_ready_for_motion(const RobotSnapshot& s) const {
  if (s.emergency_stop())
    return Status::error(ErrorCode::DeviceFault, std::string("UR5: emergency stop (") + safety_mode_name(s.safety_mode) + ")");
  if (s.protective_stop()) return Status::error(ErrorCode::DeviceFault, "UR5: protective stop");
  if (s.safety_mode != 1 && s.safety_mode != 2)
    return Status::error(ErrorCode::DeviceFault, std::string("UR5: safety mode ") + safety_mode_name(s.safety_mode));
  if (s.robot_mode != 7) return Status::error(ErrorCode::NotReady, std::string("UR5: robot mode ") + robot_mode_name(s.robot_mode));
  if (s.runtime_state != 2)
    return Status::error(ErrorCode::DeviceFault, std::string("UR5: control script not running (runtime_state ") +
                                                     runtime_state_name(s.runtime_state) + ")");
  return Status::success();
}

Status Ur5Controller::fail_motion(Status why) {
  // Leave the robot stopped: if the link to RTDE is gone or silent the arm may still be
  // executing the move, so stop the program through the dashboard (best effort).
  moving_ = false;
  script_loaded_ = false;
  RobotSnapshot s;
  const bool stopped_by_safety = fresh_snapshot(s).ok() && (s.protective_stop() || s.emergency_stop());
  if (s.protective_stop() && !protective_stop_seen_) protective_stop_seen_ = Clock::now();
  if (!stopped_by_safety) (void)dashboard("stop");
  if (rtde_.connected())
    (void)rtde_.send_inputs(input_recipe_id_, handshake_inputs(Command::None, sequence_, {}), Seconds(config_.dashboard_timeout_s));
  return why;
}

Status Ur5Controller::run_command(Command command, const std::array<double, kArgumentCount>& args, double timeout_s) {
  for (const double a : args)
    if (!std::isfinite(a)) return Status::error(ErrorCode::SafetyViolation, "UR5: non-finite command argument");
  Status st = connect();
  if (!st.ok()) return st;
  RobotSnapshot s;
  if (!(st = fresh_snapshot(s)).ok()) return st;
  if (!(st = check_ready_for_motion(s)).ok()) return st;
  auto ready = wait_for([](const RobotSnapshot& x) { return x.script_state == 1 || x.runtime_state != 2 || x.protective_stop() || x.emergency_stop(); },
                        config_.ready_timeout_s, "control script ready signal");
  if (!ready.ok()) return fail_motion(ready.status());
  if (!(st = check_ready_for_motion(ready.value())).ok()) return fail_motion(st);

  const int seq = ++sequence_;
  moving_ = true;
  st = rtde_.send_inputs(input_recipe_id_, handshake_inputs(command, seq, args), Seconds(config_.dashboard_timeout_s));
  if (!st.ok()) return fail_motion(st);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(Seconds(timeout_s));
  std::uint64_t counter = ready.value().counter;
  while (true) {
    if (!rtde_.wait_newer(counter, Seconds(config_.rtde_silence_timeout_s))) {
      if (!rtde_.connected())
        return fail_motion(Status::error(ErrorCode::Disconnected, "UR5: RTDE link lost during a move (" + rtde_.disconnect_reason() + ")"));
      return fail_motion(Status::error(ErrorCode::Timeout, "UR5: RTDE silent for " + seconds_text(config_.rtde_silence_timeout_s) + " s during a move"));
    }
    if (!(st = fresh_snapshot(s)).ok()) return fail_motion(st);
    counter = s.counter;
    if (s.protective_stop()) {
      protective_stop_seen_ = Clock::now();
      return fail_motion(Status::error(ErrorCode::DeviceFault, "UR5: protective stop during a move; wait 5 s, inspect the cause, then recover"));
    }
    if (s.emergency_stop())
      return fail_motion(Status::error(ErrorCode::DeviceFault, std::string("UR5: emergency stop during a move (") + safety_mode_name(s.safety_mode) + ")"));
    if (s.runtime_state != 2)
      return fail_motion(Status::error(ErrorCode::DeviceFault, std::string("UR5: control script stopped (runtime_state ") +
                                                                   runtime_state_name(s.runtime_state) + ") while a command was pending"));
    if (s.script_state == 2 && s.done_sequence == seq) break;
    if (Clock::now() >= deadline)
      return fail_motion(Status::error(ErrorCode::Timeout, "UR5: move not done within " + seconds_text(timeout_s) + " s"));
  }
  moving_ = false;
  return rtde_.send_inputs(input_recipe_id_, handshake_inputs(Command::None, seq, args), Seconds(config_.dashboard_timeout_s));
}

Status Ur5Controller::move_linear(const Pose& target, double speed, double acceleration) {
  std::array<double, kArgumentCount> args{target.position[0], target.position[1], target.position[2],
                                          target.rotation[0], target.rotation[1], target.rotation[2], speed, acceleration};
  return run_command(Command::MoveL, args, config_.move_timeout_s);
}

Status Ur5Controller::move_joints(const std::vector<double>& q, double speed, double acceleration) {
  if (q.size() != 6) return Status::error(ErrorCode::InvalidInput, "UR5: movej needs 6 joint values, got " + std::to_string(q.size()));
  std::array<double, kArgumentCount> args{q[0], q[1], q[2], q[3], q[4], q[5], speed, acceleration};
  return run_command(Command::MoveJ, args, config_.move_timeout_s);
}

Status Ur5Controller::stop(double deceleration) {
  if (moving_) {
    // The script is blocked inside movel: stopping the program halts the arm.
    auto r = dashboard("stop");
    script_loaded_ = false;
    if (!r.ok()) return r.status();
    if (r.value() != "Stopped") return Status::error(ErrorCode::DeviceFault, "UR5: 'stop' answered '" + r.value() + "'");
    return Status::success();
  }
  if (!script_loaded_) return Status::success();
  return run_command(Command::StopL, {0, 0, 0, 0, 0, 0, 0, deceleration}, config_.ready_timeout_s);
}

Status Ur5Controller::recover_protective_stop() {
  RobotSnapshot s;
  Status st = fresh_snapshot(s);
  if (!st.ok()) return st;
  if (s.emergency_stop()) return Status::error(ErrorCode::DeviceFault, "UR5: emergency stop: release it on the pendant first");
  if (s.protective_stop()) {
    const auto seen = protective_stop_seen_.value_or(Clock::now());
    std::this_thread::sleep_until(seen + std::chrono::duration_cast<Clock::duration>(Seconds(config_.unlock_wait_s)));
    // The controller refuses for 5 s after the stop; retry a few times in case our clock
    // started late. Bounded: unlock_wait_s + 5 s overall.
    const auto deadline = Clock::now() + std::chrono::seconds(5);
    while (true) {
      auto r = dashboard("unlock protective stop");
      if (!r.ok()) return r.status();
      if (r.value() == "Protective stop releasing") break;
      if (!starts_with(r.value(), "Cannot unlock protective stop until 5s after occurrence"))
        return Status::error(ErrorCode::DeviceFault, "UR5: 'unlock protective stop' answered '" + r.value() + "'");
      if (Clock::now() >= deadline) return Status::error(ErrorCode::Timeout, "UR5: protective stop unlock still refused");
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    (void)dashboard("close safety popup");
    auto normal = wait_for([](const RobotSnapshot& x) { return !x.protective_stop(); }, config_.dashboard_timeout_s, "protective stop release");
    if (!normal.ok()) return normal.status();
    protective_stop_seen_.reset();
  }
  return upload_script();
}

}  // namespace pilegrasp::ur5
