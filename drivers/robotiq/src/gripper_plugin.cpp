#include <pilegrasp/robotiq/gripper_plugin.hpp>

#include <cstdio>

namespace pilegrasp::robotiq {

GripperStatus to_gripper_status(const Status& s, const Calibration& c) {
  GripperStatus g;
  g.activated = s.gSTA == 3;
  g.moving = s.gGTO == 1 && s.gOBJ == 0;
  g.object_detected = s.object_detected();
  g.width_m = c.to_mm(s.gPO) / 1000.0;
  g.fault_code = s.gFLT;
  g.fault_text = s.gFLT ? fault_text(s.gFLT) : "";
  return g;
}

ParamSchema RobotiqGripperBase::common_schema() {
  return {
      ParamBuilder("activation_timeout").number(5.0).range(0.1, 60).unit("s").doc("activation (full stroke sweep) deadline"),
      ParamBuilder("move_timeout").number(5.0).range(0.1, 60).unit("s").doc("one move's deadline"),
      ParamBuilder("poll_interval").number(0.01).range(0.001, 1).unit("s").doc("status polling period"),
      ParamBuilder("open_position").integer(0).range(0, 255).unit("1").doc("gPO at the real open endpoint (calibration)"),
      ParamBuilder("closed_position").integer(255).range(0, 255).unit("1").doc("gPO at the real closed endpoint (calibration)"),
      ParamBuilder("stroke").number(0.085).range(0.001, 0.2).unit("m").doc("opening at open_position"),
      ParamBuilder("auto_activate").boolean(true).doc("activate on the first move if not active"),
  };
}

void RobotiqGripperBase::configure_common(const Parameters& p, std::unique_ptr<Transport> transport) {
  Calibration c;
  c.open_position = static_cast<int>(p.get_int("open_position"));
  c.closed_position = static_cast<int>(p.get_int("closed_position"));
  c.stroke_mm = p.get_double("stroke") * 1000.0;
  if (c.open_position >= c.closed_position) throw ConfigError("", "robotiq: open_position must be below closed_position");
  Timing t;
  t.activation_timeout_s = p.get_double("activation_timeout");
  t.move_timeout_s = p.get_double("move_timeout");
  t.poll_interval_s = p.get_double("poll_interval");
  client_ = std::make_unique<Gripper2F85>(std::move(transport), c, t);
  auto_activate_ = p.get_bool("auto_activate");
}

void RobotiqGripperBase::attach(std::unique_ptr<Gripper2F85> client, bool auto_activate) {
  client_ = std::move(client);
  auto_activate_ = auto_activate;
}

pilegrasp::Status RobotiqGripperBase::do_activate() {
  if (!client_) return pilegrasp::Status::error(ErrorCode::NotReady, "robotiq: not configured");
  return client_->activate();
}

pilegrasp::Status RobotiqGripperBase::do_move(double width, double speed, double force) {
  if (!client_) return pilegrasp::Status::error(ErrorCode::NotReady, "robotiq: not configured");
  if (auto_activate_) {
    auto s = client_->status();
    if (!s.ok()) return s.status();
    if (!s->active() && s->gFLT < 0x0A) {
      pilegrasp::Status a = client_->activate();
      if (!a.ok()) return a;
    }
  }
  return client_->move_mm(width * 1000.0, speed * 1000.0, force);
}

Result<GripperStatus> RobotiqGripperBase::do_status() {
  if (!client_) return pilegrasp::Status::error(ErrorCode::NotReady, "robotiq: not configured");
  auto s = client_->status();
  if (!s.ok()) return s.status();
  return to_gripper_status(s.value(), client_->calibration());
}

ParamSchema Robotiq2F85Rtu::schema() {
  ParamSchema s = common_schema();
  s.push_back(ParamBuilder("device").word("/dev/ttyUSB0").doc("serial device of the RS-485 adapter"));
  s.push_back(ParamBuilder("baud").integer(115200).range(9600, 115200).unit("1/s").doc("serial speed (8N1)"));
  s.push_back(ParamBuilder("slave").integer(9).range(1, 247).unit("1").doc("Modbus slave id"));
  s.push_back(ParamBuilder("read_function").word("input", {"input", "holding"}).doc("FC04 (input, 2F-85 manual) or FC03 (holding, older)"));
  s.push_back(ParamBuilder("response_timeout").number(0.5).range(0.01, 10).unit("s").doc("Modbus response deadline"));
  s.push_back(ParamBuilder("retries").integer(1).range(0, 10).unit("1").doc("extra attempts after a timeout"));
  return s;
}

void Robotiq2F85Rtu::do_configure(const Parameters& p) {
  RtuSettings r;
  r.device = p.get_string("device");
  r.baud = static_cast<int>(p.get_int("baud"));
  r.slave = static_cast<int>(p.get_int("slave"));
  r.read_holding = p.get_string("read_function") == "holding";
  r.response_timeout_s = p.get_double("response_timeout");
  r.retries = static_cast<int>(p.get_int("retries"));
  configure_common(p, make_rtu_transport(r));
}

ParamSchema Robotiq2F85Urcap::schema() {
  ParamSchema s = common_schema();
  s.push_back(ParamBuilder("host").word("127.0.0.1").doc("robot controller address (numeric)"));
  s.push_back(ParamBuilder("port").integer(63352).range(1, 65535).unit("1").doc("Robotiq URCap socket port"));
  s.push_back(ParamBuilder("timeout").number(1.0).range(0.01, 10).unit("s").doc("reply deadline"));
  return s;
}

void Robotiq2F85Urcap::do_configure(const Parameters& p) {
  UrcapSettings u;
  u.host = p.get_string("host");
  u.port = static_cast<int>(p.get_int("port"));
  u.timeout_s = p.get_double("timeout");
  configure_common(p, make_urcap_transport(u));
}

void print_dry_run_line(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

namespace {
ParamBuilder assume_object_param() {
  return ParamBuilder("assume_object").boolean(true).doc(
      "dry run: a close reports an object caught (gOBJ 2), so the loop goes on to the bin; false: it reports none (gOBJ 3)");
}
}  // namespace

ParamSchema Robotiq2F85RtuDryRun::schema() {
  ParamSchema s = Robotiq2F85Rtu::schema();
  s.push_back(assume_object_param());
  return s;
}

void Robotiq2F85RtuDryRun::do_configure(const Parameters& p) {
  DryRunSettings d;
  d.wire = DryRunWire::Rtu;
  d.port = p.get_string("device");
  d.slave = static_cast<int>(p.get_int("slave"));
  d.read_holding = p.get_string("read_function") == "holding";
  d.assume_object = p.get_bool("assume_object");
  configure_common(p, make_dry_run_transport(d, print_dry_run_line));
}

ParamSchema Robotiq2F85UrcapDryRun::schema() {
  ParamSchema s = Robotiq2F85Urcap::schema();
  s.push_back(assume_object_param());
  return s;
}

void Robotiq2F85UrcapDryRun::do_configure(const Parameters& p) {
  DryRunSettings d;
  d.wire = DryRunWire::Urcap;
  d.port = p.get_string("host") + ":" + std::to_string(p.get_int("port"));
  d.assume_object = p.get_bool("assume_object");
  configure_common(p, make_dry_run_transport(d, print_dry_run_line));
}

}  // namespace pilegrasp::robotiq
