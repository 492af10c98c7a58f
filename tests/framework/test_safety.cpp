#include <catch2/catch.hpp>

#include <pilegrasp/safety.hpp>

#include <cmath>
#include <limits>
#include <random>

using namespace pilegrasp;

TEST_CASE("safety: finite, in-box, within-limit motions pass; everything else is refused") {
  SafetyEnvelope env;
  env.workspace_min = {-0.5, -0.5, 0.0};
  env.workspace_max = {0.5, 0.5, 0.6};
  env.max_tool_speed = 0.3;
  env.max_tool_acceleration = 1.0;
  Pose ok{{0.1, 0.2, 0.3}, {0, M_PI, 0}};
  CHECK(check_motion(env, ok, 0.2, 0.5).ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  CHECK(check_motion(env, Pose{{nan, 0, 0.3}, Eigen::Vector3d::Zero()}, 0.2, 0.5).code == ErrorCode::SafetyViolation);
  CHECK(check_motion(env, Pose{{0, 0, 0.3}, {0, inf, 0}}, 0.2, 0.5).code == ErrorCode::SafetyViolation);
  CHECK(check_motion(env, Pose{{0.6, 0, 0.3}, Eigen::Vector3d::Zero()}, 0.2, 0.5).message.find("outside the workspace") != std::string::npos);
  CHECK_FALSE(check_motion(env, ok, 0.31, 0.5).ok());
  CHECK_FALSE(check_motion(env, ok, 0.0, 0.5).ok());
  CHECK_FALSE(check_motion(env, ok, 0.2, 1.5).ok());
  CHECK_FALSE(check_motion(env, ok, nan, 0.5).ok());

  // Random hostile requests: whatever passes is inside the envelope.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2, 2);
  const double specials[] = {nan, inf, -inf, 1e300, -1e300};
  int passed = 0;
  for (int i = 0; i < 20000; ++i) {
    Pose p{{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}};
    if (i % 7 == 0) p.position[i % 3] = specials[i % 5];
    double v = std::abs(u(rng)) * 0.2, a = std::abs(u(rng));
    if (check_motion(env, p, v, a).ok()) {
      ++passed;
      REQUIRE(p.position.allFinite());
      REQUIRE((p.position.array() >= env.workspace_min.array()).all());
      REQUIRE((p.position.array() <= env.workspace_max.array()).all());
      REQUIRE(v <= env.max_tool_speed);
      REQUIRE(a <= env.max_tool_acceleration);
    }
  }
  CHECK(passed > 0);
}

TEST_CASE("safety: joint limits") {
  SafetyEnvelope env;
  env.joint_min = {-1, -1};
  env.joint_max = {1, 1};
  CHECK(check_joints(env, {0.5, -0.5}, 1, 1).ok());
  CHECK_FALSE(check_joints(env, {1.5, 0}, 1, 1).ok());
  CHECK_FALSE(check_joints(env, {std::nan(""), 0}, 1, 1).ok());
}
