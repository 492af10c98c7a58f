// Property: >= 1e5 random and hostile motion requests (NaN, Inf, huge, outside the box, too
// fast, too hard) through the framework's Arm::move_to: every one is refused with
// SafetyViolation and none reaches the emulator.
#include <catch2/catch.hpp>

#include "emulators/ur_emulator.hpp"

#include <pilegrasp/ur5/ur5_arm.hpp>

#include <random>

using namespace pilegrasp;
using namespace pilegrasp::ur5;

TEST_CASE("no hostile motion request passes the safety envelope", "[ur5][property]") {
  test::UrEmulator emu;
  Ur5Config c;
  c.dashboard_port = emu.dashboard_port();
  c.rtde_port = emu.rtde_port();
  c.script_port = emu.realtime_port();
  SafetyEnvelope env;
  env.workspace_min = Eigen::Vector3d(-0.6, -0.7, 0.02);
  env.workspace_max = Eigen::Vector3d(0.6, -0.1, 0.6);
  env.max_tool_speed = 0.5;
  env.max_tool_acceleration = 1.5;
  Ur5Arm ur5;
  ur5.configure_for_test(c, env);
  Arm& arm = ur5;
  REQUIRE(arm.state().ok());  // connected: a request that passed would reach the emulator
  const int inputs_before = emu.input_packages();

  std::mt19937_64 rng(20240611);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<double> hostile = {nan, inf, -inf, 1e308, -1e308, 1e6, 7.0, -7.0, std::numeric_limits<double>::denorm_min(), -0.0};
  std::uniform_real_distribution<double> u01(0, 1);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(hostile.size()) - 1);
  const auto in_range = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  constexpr int kRequests = 100000;
  int refused = 0;
  for (int i = 0; i < kRequests; ++i) {
    Pose p;
    p.position = Eigen::Vector3d(in_range(-0.6, 0.6), in_range(-0.7, -0.1), in_range(0.02, 0.6));
    p.rotation = Eigen::Vector3d(in_range(-1.8, 1.8), in_range(-1.8, 1.8), in_range(-1.8, 1.8));
    double v = in_range(0.01, 0.5), a = in_range(0.01, 1.5);
    // Make at least one thing wrong; sometimes several.
    const int faults = 1 + static_cast<int>(u01(rng) * 3);
    for (int f = 0; f < faults; ++f) {
      const int what = static_cast<int>(u01(rng) * 6);
      const int k = static_cast<int>(u01(rng) * 3);
      switch (what) {
        case 0: p.position[k] = hostile[static_cast<std::size_t>(pick(rng))]; if (std::abs(p.position[k]) < 1) p.position[k] = nan; break;
        case 1: p.position[k] = u01(rng) < 0.5 ? env.workspace_min[k] - in_range(1e-9, 10) : env.workspace_max[k] + in_range(1e-9, 10); break;
        case 2: p.rotation[k] = u01(rng) < 0.5 ? nan : (u01(rng) < 0.5 ? inf : 1e300); break;
        case 3: v = u01(rng) < 0.3 ? hostile[static_cast<std::size_t>(pick(rng))] : env.max_tool_speed * in_range(1.0000001, 100); if (v <= 0.5 && v > 0) v = -v; break;
        case 4: a = u01(rng) < 0.3 ? nan : (u01(rng) < 0.5 ? -in_range(0, 10) : env.max_tool_acceleration * in_range(1.0000001, 100)); break;
        default: v = u01(rng) < 0.5 ? 0.0 : -inf; break;
      }
    }
    const Status s = arm.move_to(p, v, a);
    if (s.code == ErrorCode::SafetyViolation) ++refused;
    else FAIL("request " << i << " not refused: " << s.message);
  }
  CHECK(refused == kRequests);
  CHECK(emu.input_packages() == inputs_before);
  CHECK(emu.commands_accepted() == 0);
  // The same arm still moves when asked properly: the refusals above were the envelope's.
  const Pose ok{Eigen::Vector3d(0.1, -0.4, 0.25), Eigen::Vector3d(3.14159, 0, 0)};
  REQUIRE(arm.move_to(ok, 0.5, 1.5).ok());
  CHECK(emu.commands_accepted() == 1);
}
