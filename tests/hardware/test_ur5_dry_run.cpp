// The dry-run arm prints exactly what the ur5 driver would send, and the real driver sends
// exactly that (compared field by field on the emulator).
#include <catch2/catch.hpp>

#include "emulators/ur_emulator.hpp"

#include <pilegrasp/ur5/ur5_arm.hpp>

using namespace pilegrasp;
using namespace pilegrasp::ur5;

TEST_CASE("dry-run arm prints PORT<TAB>payload lines with %.6f numbers", "[ur5][dry-run]") {
  DryRunArm dry;
  Ur5Config c;
  SafetyEnvelope env;
  env.max_tool_speed = 1.0;
  dry.configure_for_test(c, env, Pose{});
  std::vector<std::string> seen;
  dry.set_sink([&](const std::string& l) { seen.push_back(l); });
  Arm& arm = dry;
  const Pose target{Eigen::Vector3d(0.4, -0.25, 0.1), Eigen::Vector3d(3.141593, 0, 0)};
  REQUIRE(arm.move_to(target, 0.25, 1.2).ok());
  REQUIRE(seen == dry.lines());
  REQUIRE(seen.size() == 9);  // V, v, O, I, S, clear, script, command, clear
  CHECK(seen[0] == "30004\tV 2");
  CHECK(seen[2].rfind("30004\tO 125.000000 timestamp,actual_q,actual_TCP_pose,", 0) == 0);
  CHECK(seen[6].rfind("30003\tdef pilegrasp_control():\\n", 0) == 0);
  CHECK(seen[6].find('\n') == std::string::npos);
  CHECK(seen[7] == "30004\tU input_int_register_24=3 input_int_register_25=1 input_double_register_24=0.400000 "
                   "input_double_register_25=-0.250000 input_double_register_26=0.100000 input_double_register_27=3.141593 "
                   "input_double_register_28=0.000000 input_double_register_29=0.000000 input_double_register_30=0.250000 "
                   "input_double_register_31=1.200000");
  CHECK(seen[8].rfind("30004\tU input_int_register_24=0 input_int_register_25=1 ", 0) == 0);
  // Second move: only the command and its clear.
  REQUIRE(arm.move_to(target, 0.25, 1.2).ok());
  CHECK(seen.size() == 11);
  CHECK(seen[9].rfind("30004\tU input_int_register_24=3 input_int_register_25=2 ", 0) == 0);
  auto st = arm.state();
  REQUIRE(st.ok());
  CHECK(st->tool_pose.position.x() == Approx(0.4));
  // Refused requests print nothing.
  CHECK(arm.move_to(target, 2.0, 1.2).code == ErrorCode::SafetyViolation);
  CHECK(arm.move_to(Pose{Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d::Zero()}, 0.1, 0.1).code == ErrorCode::SafetyViolation);
  CHECK(seen.size() == 11);
}

TEST_CASE("the real driver sends what the dry run prints", "[ur5][dry-run]") {
  test::UrEmulator emu;
  Ur5Config c;
  c.dashboard_port = emu.dashboard_port();
  c.rtde_port = emu.rtde_port();
  c.script_port = emu.realtime_port();
  Ur5Arm ur5;
  ur5.configure_for_test(c, SafetyEnvelope{});
  Arm& arm = ur5;
  const Pose target{Eigen::Vector3d(0.15, -0.35, 0.28), Eigen::Vector3d(3.1, 0.1, -0.05)};
  REQUIRE(arm.move_to(target, 0.3, 1.2).ok());
  CHECK(emu.last_program() == control_script(RegisterLayout{}));
  const auto args = emu.last_command_arguments();
  const std::array<double, 8> expected{0.15, -0.35, 0.28, 3.1, 0.1, -0.05, 0.3, 1.2};
  for (std::size_t i = 0; i < 8; ++i) CHECK(args[i] == expected[i]);  // doubles travel bit-exact
}
