#include <pilegrasp/ur5/ur5_arm.hpp>

#include <cmath>
#include <cstdio>

namespace pilegrasp::ur5 {

std::vector<double> ur5_joint_min() { return std::vector<double>(6, -2 * M_PI); }
std::vector<double> ur5_joint_max() { return std::vector<double>(6, 2 * M_PI); }

ParamSchema ur5_schema() {
  return {
      ParamBuilder("host").word("127.0.0.1").doc("controller IPv4/IPv6 address (numeric)"),
      ParamBuilder("dashboard_port").integer(29999).range(1, 65535).unit("1").doc("Dashboard server port"),
      ParamBuilder("rtde_port").integer(30004).range(1, 65535).unit("1").doc("RTDE port"),
      ParamBuilder("script_port").integer(30003).range(1, 65535).unit("1").doc("URScript port (30002 secondary or 30003 real-time)"),
      ParamBuilder("rtde_frequency").number(125).range(1, 500).unit("Hz").doc("RTDE output rate (CB3 max 125, e-Series 500)"),
      ParamBuilder("register_offset").integer(24).range(0, 24).unit("1").doc("first RTDE register of the handshake (24 = RTDE client range)"),
      ParamBuilder("power_on_at_start").boolean(true).doc("send 'power on' and 'brake release' when the robot is not running"),
      ParamBuilder("connect_timeout").number(2.0).range(0.01, 60).unit("s").doc("TCP connect deadline"),
      ParamBuilder("dashboard_timeout").number(2.0).range(0.01, 60).unit("s").doc("Dashboard reply deadline"),
      ParamBuilder("rtde_silence_timeout").number(0.5).range(0.01, 10).unit("s").doc("no RTDE package for this long = link dead"),
      ParamBuilder("power_on_timeout").number(30).range(0.1, 300).unit("s").doc("boot, power on and brake release deadline"),
      ParamBuilder("script_start_timeout").number(5).range(0.1, 120).unit("s").doc("uploaded script reaches PLAYING"),
      ParamBuilder("ready_timeout").number(3).range(0.05, 60).unit("s").doc("script ready-for-command deadline"),
      ParamBuilder("move_timeout").number(60).range(0.1, 600).unit("s").doc("one move's deadline"),
      ParamBuilder("unlock_wait").number(5.5).range(5, 60).unit("s").doc("wait after a protective stop before unlocking (controller refuses < 5 s)"),
      ParamBuilder("joint_min").numbers(ur5_joint_min(), 6).unit("rad").doc("lower joint limits"),
      ParamBuilder("joint_max").numbers(ur5_joint_max(), 6).unit("rad").doc("upper joint limits"),
  };
}

Ur5Config ur5_config_from(const Parameters& p) {
  Ur5Config c;
  c.host = p.get_string("host");
  c.dashboard_port = static_cast<int>(p.get_int("dashboard_port"));
  c.rtde_port = static_cast<int>(p.get_int("rtde_port"));
  c.script_port = static_cast<int>(p.get_int("script_port"));
  c.rtde_frequency_hz = p.get_double("rtde_frequency");
  c.registers.offset = static_cast<int>(p.get_int("register_offset"));
  c.power_on_at_start = p.get_bool("power_on_at_start");
  c.connect_timeout_s = p.get_double("connect_timeout");
  c.dashboard_timeout_s = p.get_double("dashboard_timeout");
  c.rtde_silence_timeout_s = p.get_double("rtde_silence_timeout");
  c.power_on_timeout_s = p.get_double("power_on_timeout");
  c.script_start_timeout_s = p.get_double("script_start_timeout");
  c.ready_timeout_s = p.get_double("ready_timeout");
  c.move_timeout_s = p.get_double("move_timeout");
  c.unlock_wait_s = p.get_double("unlock_wait");
  return c;
}

namespace {
SafetyEnvelope joint_envelope(const Parameters& p) {
  SafetyEnvelope e;
  e.joint_min = p.get_doubles("joint_min");
  e.joint_max = p.get_doubles("joint_max");
  for (std::size_t i = 0; i < 6; ++i)
    if (!(e.joint_min[i] < e.joint_max[i]))
      throw ConfigError("", "ur5: joint_min[" + std::to_string(i) + "] must be below joint_max[" + std::to_string(i) + "]");
  return e;
}

/// Joint request check: framework envelope (if it has joint limits), the driver's own limits,
/// and the ur_rtde client-side speed limits.
Status check_joint_request(const SafetyEnvelope& framework, const SafetyEnvelope& own, const std::vector<double>& q, double v, double a,
                           const std::string& who) {
  if (q.size() != 6) return Status::error(ErrorCode::SafetyViolation, who + ": movej needs 6 joints, got " + std::to_string(q.size()));
  Status s = check_joints(framework, q, v, a);
  if (s.ok()) s = check_joints(own, q, v, a);
  if (s.ok() && v > kMaxJointSpeed) s = Status::error(ErrorCode::SafetyViolation, "joint speed above 3.14 rad/s");
  if (s.ok() && a > kMaxJointAcceleration) s = Status::error(ErrorCode::SafetyViolation, "joint acceleration above 40 rad/s^2");
  if (!s.ok()) return Status::error(ErrorCode::SafetyViolation, who + ": " + s.message);
  return s;
}

std::string escape_newlines(const std::string& s) {
  std::string o;
  for (const char c : s) o += (c == '\n') ? std::string("\\n") : std::string(1, c);
  return o;
}
}  // namespace

// ---------------------------------------------------------------------------------------
void Ur5Arm::do_configure(const Parameters& params) {
  joint_limits_ = joint_envelope(params);
  controller_ = std::make_unique<Ur5Controller>(ur5_config_from(params));
}

void Ur5Arm::configure_for_test(const Ur5Config& config, const SafetyEnvelope& envelope) {
  set_safety_envelope(envelope);
  joint_limits_.joint_min = ur5_joint_min();
  joint_limits_.joint_max = ur5_joint_max();
  controller_ = std::make_unique<Ur5Controller>(config);
}

Status Ur5Arm::do_move_to(const Pose& target, double speed, double acceleration) {
  if (!controller_) return Status::error(ErrorCode::NotReady, "ur5: not configured");
  return controller_->move_linear(target, speed, acceleration);
}

Status Ur5Arm::move_joints(const std::vector<double>& q, double speed, double acceleration) {
  if (!controller_) return Status::error(ErrorCode::NotReady, "ur5: not configured");
  Status s = check_joint_request(safety_envelope(), joint_limits_, q, speed, acceleration, "ur5");
  if (!s.ok()) return s;
  return controller_->move_joints(q, speed, acceleration);
}

Status Ur5Arm::recover_protective_stop() {
  if (!controller_) return Status::error(ErrorCode::NotReady, "ur5: not configured");
  return controller_->recover_protective_stop();
}

Status Ur5Arm::do_stop() {
  if (!controller_) return Status::success();
  return controller_->stop();
}

Result<ArmState> Ur5Arm::do_state() {
  if (!controller_) return Status::error(ErrorCode::NotReady, "ur5: not configured");
  if (!controller_->snapshot().ok()) {
    Status s = controller_->connect();
    if (!s.ok() && s.code != ErrorCode::DeviceFault) return s;  // a fault is still a readable state
  }
  auto snap = controller_->snapshot();
  if (!snap.ok()) return snap.status();
  ArmState a;
  a.joint_positions.assign(snap->q.begin(), snap->q.end());
  a.tool_pose = snap->tcp;
  a.moving = controller_->moving();
  a.fault = snap->protective_stop() || snap->emergency_stop();
  if (snap->emergency_stop()) a.mode = "emergency_stop";
  else if (snap->protective_stop()) a.mode = "protective_stop";
  else if (snap->robot_mode != 7) a.mode = robot_mode_name(snap->robot_mode);
  else a.mode = snap->runtime_state == 2 ? "running" : "program_stopped";
  return a;
}

// ---------------------------------------------------------------------------------------
std::vector<std::string> dry_run_connect_lines(const Ur5Config& c) {
  const std::string rtde = std::to_string(c.rtde_port) + "\t";
  std::string outputs, inputs;
  for (const auto& n : output_recipe(c.registers)) outputs += (outputs.empty() ? "" : ",") + n;
  for (const auto& n : input_recipe(c.registers)) inputs += (inputs.empty() ? "" : ",") + n;
  std::vector<std::string> lines = {rtde + "V 2", rtde + "v", rtde + "O " + format_number(c.rtde_frequency_hz) + " " + outputs,
                                    rtde + "I " + inputs, rtde + "S"};
  // The command register is cleared before the script is uploaded.
  const auto clear = dry_run_command_lines(c, Command::None, 0, {});
  lines.push_back(clear.front());
  lines.push_back(std::to_string(c.script_port) + "\t" + escape_newlines(control_script(c.registers)));
  return lines;
}

std::vector<std::string> dry_run_command_lines(const Ur5Config& c, Command command, int sequence,
                                               const std::array<double, kArgumentCount>& args) {
  const auto names = input_recipe(c.registers);
  const auto render = [&](Command cmd) {
    const auto values = handshake_inputs(cmd, sequence, args);
    std::string s = std::to_string(c.rtde_port) + "\tU";
    for (std::size_t i = 0; i < names.size(); ++i)
      s += " " + names[i] + "=" + (i < 2 ? std::to_string(static_cast<long long>(values[i])) : format_number(values[i]));
    return s;
  };
  if (command == Command::None) return {render(Command::None)};
  return {render(command), render(Command::None)};
}

ParamSchema DryRunArm::schema() {
  ParamSchema s = ur5_schema();
  s.push_back(ParamBuilder("start_pose").numbers({0.0, -0.4, 0.4, M_PI, 0.0, 0.0}, 6).unit("m, rad").doc("simulated tool pose at start (x y z rx ry rz, base frame)"));
  s.push_back(ParamBuilder("start_joints").numbers({0.0, -1.571, 1.571, -1.571, -1.571, 0.0}, 6).unit("rad").doc("simulated joint positions at start"));
  return s;
}

void DryRunArm::do_configure(const Parameters& params) {
  config_ = ur5_config_from(params);
  joint_limits_ = joint_envelope(params);
  const auto& p = params.get_doubles("start_pose");
  state_.tool_pose.position = Eigen::Vector3d(p[0], p[1], p[2]);
  state_.tool_pose.rotation = Eigen::Vector3d(p[3], p[4], p[5]);
  state_.joint_positions = params.get_doubles("start_joints");
  state_.mode = "running";
}

void DryRunArm::configure_for_test(const Ur5Config& config, const SafetyEnvelope& envelope, const Pose& start) {
  config_ = config;
  set_safety_envelope(envelope);
  joint_limits_.joint_min = ur5_joint_min();
  joint_limits_.joint_max = ur5_joint_max();
  state_.tool_pose = start;
  state_.joint_positions = {0.0, -1.571, 1.571, -1.571, -1.571, 0.0};
  state_.mode = "running";
}

void DryRunArm::emit(const std::vector<std::string>& lines) {
  for (const auto& l : lines) {
    lines_.push_back(l);
    if (sink_) sink_(l);
    else std::printf("%s\n", l.c_str());
  }
  if (!sink_) std::fflush(stdout);
}

Status DryRunArm::do_move_to(const Pose& target, double speed, double acceleration) {
  std::vector<std::string> out;
  try {
    if (!connected_) out = dry_run_connect_lines(config_);
    const auto cmd = dry_run_command_lines(config_, Command::MoveL, sequence_ + 1,
                                           {target.position[0], target.position[1], target.position[2], target.rotation[0],
                                            target.rotation[1], target.rotation[2], speed, acceleration});
    out.insert(out.end(), cmd.begin(), cmd.end());
  } catch (const InputError& e) {
    return Status::error(ErrorCode::SafetyViolation, "ur5_dry_run: " + std::string(e.what()));
  }
  connected_ = true;
  ++sequence_;
  emit(out);
  state_.tool_pose = target;
  return Status::success();
}

Status DryRunArm::move_joints(const std::vector<double>& q, double speed, double acceleration) {
  Status s = check_joint_request(safety_envelope(), joint_limits_, q, speed, acceleration, "ur5_dry_run");
  if (!s.ok()) return s;
  std::vector<std::string> out;
  if (!connected_) out = dry_run_connect_lines(config_);
  const auto cmd = dry_run_command_lines(config_, Command::MoveJ, sequence_ + 1, {q[0], q[1], q[2], q[3], q[4], q[5], speed, acceleration});
  out.insert(out.end(), cmd.begin(), cmd.end());
  connected_ = true;
  ++sequence_;
  emit(out);
  state_.joint_positions = q;
  return Status::success();
}

Status DryRunArm::do_stop() { return Status::success(); }
Result<ArmState> DryRunArm::do_state() { return state_; }

}  // namespace pilegrasp::ur5

namespace pilegrasp::ur5 {
ParamSchema FixedCell::schema() {
  return {
      ParamBuilder("table_to_base").numbers({0.0, -0.5, 0.0, 0.0, 0.0, 0.0}, 6).unit("m, rad")
          .doc("table frame in the robot base frame: x y z rx ry rz (from the calibration)"),
      ParamBuilder("bin_position").numbers({}).unit("m").doc("drop point in the table frame (x y z); empty = none"),
  };
}
void FixedCell::do_configure(const Parameters& p) {
  const auto& t = p.get_doubles("table_to_base");
  table_to_base_ = Pose{Eigen::Vector3d(t[0], t[1], t[2]), Eigen::Vector3d(t[3], t[4], t[5])}.isometry();
  const auto& b = p.get_doubles("bin_position");
  if (b.size() == 3) bin_ = Eigen::Vector3d(b[0], b[1], b[2]);
  else if (!b.empty()) throw ConfigError("", "ur5_cell: bin_position needs 3 values (x y z), got " + std::to_string(b.size()));
}
}  // namespace pilegrasp::ur5
