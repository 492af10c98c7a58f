// UR5 driver against the UR emulator: handshake, power-up, every arm fault of issue 8 §6 with
// a bounded-time assertion, and the locale-safe URScript formatting.
#include <catch2/catch.hpp>

#include "emulators/ur_emulator.hpp"

#include <pilegrasp/ur5/ur5_arm.hpp>

#include <chrono>
#include <clocale>
#include <future>
#include <locale>
#include <thread>

using namespace pilegrasp;
using namespace pilegrasp::ur5;
using pilegrasp::test::MoveFault;
using pilegrasp::test::UrEmulator;
using pilegrasp::test::UrEmulatorOptions;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Ur5Config config_for(const UrEmulator& emu) {
  Ur5Config c;
  c.host = "127.0.0.1";
  c.dashboard_port = emu.dashboard_port();
  c.rtde_port = emu.rtde_port();
  c.script_port = emu.realtime_port();
  c.connect_timeout_s = 1.0;
  c.dashboard_timeout_s = 1.0;
  c.rtde_silence_timeout_s = 0.3;
  c.power_on_timeout_s = 2.0;
  c.script_start_timeout_s = 1.0;
  c.ready_timeout_s = 0.5;
  c.move_timeout_s = 5.0;
  c.unlock_wait_s = 5.2;
  return c;
}

SafetyEnvelope test_envelope() {
  SafetyEnvelope e;
  e.workspace_min = Eigen::Vector3d(-0.8, -0.8, 0.0);
  e.workspace_max = Eigen::Vector3d(0.8, 0.8, 0.8);
  e.max_tool_speed = 1.0;
  e.max_tool_acceleration = 3.0;
  return e;
}

Pose pose(double x, double y, double z) { return Pose{Eigen::Vector3d(x, y, z), Eigen::Vector3d(3.14159, 0, 0)}; }

struct Rig {
  explicit Rig(UrEmulatorOptions o = {}) : emu(o) { arm.configure_for_test(config_for(emu), test_envelope()); }
  UrEmulator emu;
  Ur5Arm arm;
  Arm& base() { return arm; }
};
}  // namespace

TEST_CASE("URScript numbers are C-locale fixed precision and refuse non-finite values", "[ur5]") {
  // A decimal-comma locale must not leak into the script text.
  const char* previous = std::setlocale(LC_ALL, nullptr);
  const std::string saved = previous ? previous : "C";
  const bool have_comma_locale = std::setlocale(LC_ALL, "de_DE.UTF-8") != nullptr;
  CHECK(format_number(0.1) == "0.100000");
  CHECK(format_number(-1234.5678915) == "-1234.567892");
  CHECK(format_pose(pose(0.4, -0.2, 0.05)) == "p[0.400000,-0.200000,0.050000,3.141590,0.000000,0.000000]");
  std::setlocale(LC_ALL, saved.c_str());
  if (!have_comma_locale) WARN("de_DE.UTF-8 locale not installed; checked the C locale only");
  CHECK_THROWS_AS(format_number(std::nan("")), InputError);
  CHECK_THROWS_AS(format_number(INFINITY), InputError);
  CHECK_THROWS_AS(format_number(1e300), InputError);
  const auto script = control_script(RegisterLayout{});
  CHECK(script.rfind("def pilegrasp_control():\n", 0) == 0);
  CHECK(script.size() > 5);
  CHECK(script.substr(script.size() - 4) == "end\n");
  CHECK(script.find("read_input_integer_register(24)") != std::string::npos);
}

TEST_CASE("ur5 connects, uploads the script and executes movel and movej through the handshake", "[ur5]") {
  Rig rig;
  auto st = rig.base().state();
  REQUIRE(st.ok());
  CHECK(st->mode == "running");
  CHECK(rig.emu.programs_received() == 1);
  CHECK(rig.emu.last_program() == control_script(RegisterLayout{}));

  const auto t0 = Clock::now();
  REQUIRE(rig.base().move_to(pose(0.2, -0.35, 0.25), 0.5, 2.0).ok());
  // ~0.14 m at 0.5 m/s, 2 m/s^2: 0.53 s of motion; 2 s leaves a >= 2x margin for polling.
  CHECK(since(t0) < 2.0);
  const auto tcp = rig.emu.tcp();
  CHECK(tcp[0] == Approx(0.2).margin(1e-9));
  CHECK(tcp[1] == Approx(-0.35).margin(1e-9));
  CHECK(tcp[2] == Approx(0.25).margin(1e-9));
  CHECK(rig.emu.last_command() == 3);
  CHECK(rig.emu.last_command_arguments()[6] == Approx(0.5));
  CHECK(rig.emu.last_command_arguments()[7] == Approx(2.0));
  auto after = rig.base().state();
  REQUIRE(after.ok());
  CHECK(after->tool_pose.position.x() == Approx(0.2).margin(1e-9));

  const std::vector<double> q = {0.1, -1.4, 1.4, -1.5, -1.571, 0.2};
  REQUIRE(rig.arm.move_joints(q, 1.0, 4.0).ok());
  CHECK(rig.emu.q()[0] == Approx(0.1).margin(1e-9));
  CHECK(rig.emu.last_command() == 1);
  CHECK(rig.emu.commands_accepted() == 2);
  CHECK(rig.emu.programs_received() == 1);  // one upload serves many moves
}

TEST_CASE("ur5 refuses joint targets outside the joint limits without sending", "[ur5]") {
  Rig rig;
  REQUIRE(rig.base().state().ok());
  const int before = rig.emu.input_packages();
  for (const auto& q : std::vector<std::vector<double>>{{7, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, std::nan("")}, {0, 0, 0}, {0, 0, 0, 0, 0, -6.4}}) {
    const Status s = rig.arm.move_joints(q, 1.0, 1.0);
    CHECK(s.code == ErrorCode::SafetyViolation);
  }
  CHECK(rig.arm.move_joints({0, -1.5, 1.5, -1.5, -1.5, 0}, 5.0, 1.0).code == ErrorCode::SafetyViolation);  // > 3.14 rad/s
  CHECK(rig.emu.input_packages() == before);
}

TEST_CASE("ur5 powers up a robot that starts powered off", "[ur5][fault]") {
  UrEmulatorOptions o;
  o.initial_robot_mode = 3;  // POWER_OFF
  Rig rig(o);
  const auto t0 = Clock::now();
  auto st = rig.base().state();
  REQUIRE(st.ok());
  CHECK(st->mode == "running");
  CHECK(since(t0) < 2.0);  // 0.2 s power on + 0.2 s brake release; 5x margin
  const auto log = rig.emu.dashboard_log();
  CHECK(std::find(log.begin(), log.end(), "power on") != log.end());
  CHECK(std::find(log.begin(), log.end(), "brake release") != log.end());
}

TEST_CASE("ur5 reports a robot stuck booting within the power-on deadline", "[ur5][fault]") {
  UrEmulatorOptions o;
  o.initial_robot_mode = 2;  // BOOTING forever
  Rig rig(o);
  const auto t0 = Clock::now();
  const Status s = rig.base().move_to(pose(0.2, -0.3, 0.3), 0.5, 1.0);
  const double t = since(t0);
  CHECK(s.code == ErrorCode::NotReady);
  CHECK_THAT(s.message, Catch::Contains("BOOTING"));
  CHECK(t >= 2.0 * 0.9);   // power_on_timeout 2 s
  CHECK(t < 2.0 * 2);      // 2x margin
  CHECK(rig.emu.commands_accepted() == 0);
}

TEST_CASE("ur5 protective stop mid-move: reported, stays stopped, unlock refused for 5 s, recovers", "[ur5][fault]") {
  Rig rig;
  REQUIRE(rig.base().state().ok());
  rig.emu.fault_during_next_move(MoveFault::ProtectiveStop, 0.2);
  const auto t0 = Clock::now();
  const Status s = rig.base().move_to(pose(0.1, -0.4, 0.0), 0.25, 1.0);  // 0.3 m: ~1.4 s if uninterrupted
  const double t = since(t0);
  CHECK(s.code == ErrorCode::DeviceFault);
  CHECK_THAT(s.message, Catch::Contains("protective stop"));
  // Stop at 0.2 s + one RTDE period; 0.6 s is a 2x margin over stop + silence timeout.
  CHECK(t < 0.2 + 2 * 0.3);
  const auto frozen = rig.emu.tcp();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  CHECK(rig.emu.tcp() == frozen);
  CHECK(frozen[2] > 0.05);  // halted on the way, not at the target
  auto st = rig.base().state();
  REQUIRE(st.ok());
  CHECK(st->fault);
  CHECK(st->mode == "protective_stop");
  // Within 5 s the controller refuses with the exact text.
  auto reply = rig.arm.controller()->dashboard("unlock protective stop");
  REQUIRE(reply.ok());
  CHECK(reply.value() == "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of protective stop before unlocking");
  // A new move is refused (nothing sent) while stopped.
  const int before = rig.emu.commands_accepted();
  CHECK(rig.base().move_to(pose(0.1, -0.4, 0.2), 0.25, 1.0).code == ErrorCode::DeviceFault);
  CHECK(rig.emu.commands_accepted() == before);
  const auto t1 = Clock::now();
  REQUIRE(rig.arm.recover_protective_stop().ok());
  CHECK(since(t1) < 2 * 5.2);
  CHECK(rig.emu.safety_mode() == 1);
  CHECK(rig.emu.programs_received() == 2);  // re-uploaded after the unlock
  REQUIRE(rig.base().move_to(pose(0.1, -0.4, 0.2), 0.5, 2.0).ok());
}

TEST_CASE("ur5 emergency stop mid-move is reported and later moves are refused", "[ur5][fault]") {
  Rig rig;
  REQUIRE(rig.base().state().ok());
  rig.emu.fault_during_next_move(MoveFault::EmergencyStop, 0.15);
  const auto t0 = Clock::now();
  const Status s = rig.base().move_to(pose(0.1, -0.4, 0.0), 0.25, 1.0);
  CHECK(s.code == ErrorCode::DeviceFault);
  CHECK_THAT(s.message, Catch::Contains("emergency stop"));
  CHECK(since(t0) < 0.15 + 2 * 0.3);
  CHECK_FALSE(rig.emu.moving());
  const int before = rig.emu.commands_accepted();
  const Status again = rig.base().move_to(pose(0.1, -0.4, 0.2), 0.25, 1.0);
  CHECK(again.code == ErrorCode::DeviceFault);
  CHECK(rig.emu.commands_accepted() == before);
  auto st = rig.base().state();
  REQUIRE(st.ok());
  CHECK(st->mode == "emergency_stop");
}

TEST_CASE("ur5 RTDE silence mid-move times out and stops the program", "[ur5][fault]") {
  Rig rig;
  REQUIRE(rig.base().state().ok());
  rig.emu.fault_during_next_move(MoveFault::RtdeSilent, 0.1);
  const auto t0 = Clock::now();
  const Status s = rig.base().move_to(pose(0.1, -0.4, 0.0), 0.25, 1.0);
  const double t = since(t0);
  CHECK(s.code == ErrorCode::Timeout);
  CHECK_THAT(s.message, Catch::Contains("RTDE silent"));
  CHECK(t >= 0.1 + 0.3 * 0.9);
  CHECK(t < 0.1 + 2 * 0.3 + 0.2);  // silence timeout with a 2x margin, plus the dashboard stop
  CHECK(rig.emu.runtime_state() == 1);  // the driver stopped the program: the arm is not left moving
  CHECK_FALSE(rig.emu.moving());
}

TEST_CASE("ur5 TCP reset mid-move reports a disconnect, then reconnects", "[ur5][fault]") {
  Rig rig;
  REQUIRE(rig.base().state().ok());
  rig.emu.fault_during_next_move(MoveFault::TcpReset, 0.1);
  const auto t0 = Clock::now();
  const Status s = rig.base().move_to(pose(0.1, -0.4, 0.05), 0.25, 1.0);
  CHECK(s.code == ErrorCode::Disconnected);
  CHECK(since(t0) < 0.1 + 2 * 0.3 + 1.0);  // RST is immediate; the best-effort dashboard stop reconnects (<= 1 s)
  CHECK_FALSE(rig.emu.moving());
  // The next request reconnects every link and re-uploads the script.
  REQUIRE(rig.base().move_to(pose(0.1, -0.4, 0.2), 0.5, 2.0).ok());
  CHECK(rig.emu.programs_received() == 2);
}

TEST_CASE("ur5 script dying while a command is pending is reported; the next move re-uploads", "[ur5][fault]") {
  Rig rig;
  REQUIRE(rig.base().state().ok());
  rig.emu.fault_during_next_move(MoveFault::ScriptDies, 0.1);
  const auto t0 = Clock::now();
  const Status s = rig.base().move_to(pose(0.1, -0.4, 0.0), 0.25, 1.0);
  CHECK(s.code == ErrorCode::DeviceFault);
  CHECK_THAT(s.message, Catch::Contains("control script stopped"));
  CHECK(since(t0) < 0.1 + 2 * 0.3);
  REQUIRE(rig.base().move_to(pose(0.1, -0.4, 0.2), 0.5, 2.0).ok());
  CHECK(rig.emu.programs_received() == 2);
}

TEST_CASE("ur5 reports a script whose ready signal never comes within the ready deadline", "[ur5][fault]") {
  Rig rig;
  rig.emu.set_never_ready(true);
  const auto t0 = Clock::now();
  const Status s = rig.base().move_to(pose(0.1, -0.4, 0.2), 0.5, 1.0);
  const double t = since(t0);
  CHECK(s.code == ErrorCode::Timeout);
  CHECK_THAT(s.message, Catch::Contains("ready"));
  CHECK(t >= 0.5 * 0.9);
  CHECK(t < 2 * 0.5 + 0.5);  // ready_timeout 0.5 s, 2x margin, plus connection set-up
  CHECK(rig.emu.commands_accepted() == 0);
}

TEST_CASE("ur5 works with every stream split into tiny chunks and coalesced", "[ur5][fault]") {
  Rig rig;
  rig.emu.set_segmentation(true);
  REQUIRE(rig.base().state().ok());
  for (int i = 0; i < 3; ++i) {
    const double z = 0.2 + 0.03 * i;
    const Status s = rig.base().move_to(pose(0.1, -0.4, z), 0.5, 2.0);
    INFO(s.message);
    REQUIRE(s.ok());
    CHECK(rig.emu.tcp()[2] == Approx(z).margin(1e-9));
  }
}

TEST_CASE("ur5 stop() during a move halts the arm", "[ur5]") {
  Rig rig;
  REQUIRE(rig.base().state().ok());
  auto move = std::async(std::launch::async, [&] { return rig.base().move_to(pose(0.1, -0.4, 0.0), 0.25, 1.0); });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto t0 = Clock::now();
  REQUIRE(rig.base().stop().ok());
  const Status s = move.get();
  CHECK_FALSE(s.ok());
  CHECK(since(t0) < 2 * 0.3);
  CHECK_FALSE(rig.emu.moving());
}

TEST_CASE("RTDE set-up errors from the controller are named", "[ur5][rtde]") {
  UrEmulator emu;
  RtdeClient c;
  REQUIRE(c.connect("127.0.0.1", emu.rtde_port(), Seconds(1)).ok());
  REQUIRE(c.negotiate_protocol(2, Seconds(1)).ok());
  const Status bad = c.setup_outputs({"timestamp", "no_such_variable"}, 125, Seconds(1));
  CHECK(bad.code == ErrorCode::DeviceFault);
  CHECK_THAT(bad.message, Catch::Contains("no_such_variable") && Catch::Contains("NOT_FOUND"));
  CHECK_FALSE(c.setup_outputs({"timestamp"}, 500, Seconds(1)).ok());  // CB3 maximum is 125 Hz
  REQUIRE(c.setup_inputs({"input_int_register_24"}, Seconds(1)).ok());
  RtdeClient other;
  REQUIRE(other.connect("127.0.0.1", emu.rtde_port(), Seconds(1)).ok());
  REQUIRE(other.negotiate_protocol(2, Seconds(1)).ok());
  auto in_use = other.setup_inputs({"input_int_register_24"}, Seconds(1));
  REQUIRE_FALSE(in_use.ok());
  CHECK_THAT(in_use.status().message, Catch::Contains("IN_USE"));
  auto version = c.controller_version(Seconds(1));
  REQUIRE(version.ok());
  CHECK(version.value()[0] == 3);
}

TEST_CASE("ur5 connection refused is reported within the connect deadline", "[ur5][fault]") {
  Ur5Config c;
  c.dashboard_port = 1;  // nothing listens on port 1 of loopback
  c.connect_timeout_s = 0.5;
  Ur5Controller ctl(c);
  const auto t0 = Clock::now();
  const Status s = ctl.connect();
  CHECK(s.code == ErrorCode::Disconnected);
  CHECK(since(t0) < 2 * 0.5);
}
