// bench_kinematics: the simulated cell's reachability test, which the planner's reachability
// filter runs on every surviving hypothesis (about 1400 on the rendered pile, issue 5's latency).
// Poses like the planner's: top-down tool poses over the table, yaw 0..170 deg.
#include <benchmark/benchmark.h>
#include <pilegrasp/sim/sim_devices.hpp>

#include <cmath>
#include <numbers>

namespace {

using namespace pilegrasp;
using namespace pilegrasp::sim;

/// The planner's tool pose convention (grasp_tool_pose): x along the closing direction, z down.
Pose top_down(double x, double y, double z, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0.0);
  t.linear().col(1) = Eigen::Vector3d(0.0, 0.0, -1.0).cross(t.linear().col(0));
  t.linear().col(2) = Eigen::Vector3d(0.0, 0.0, -1.0);
  t.translation() = Eigen::Vector3d(x, y, z);
  return Pose::from_isometry(t);
}

/// Tool poses over the 0.5 m workspace (range 0), or past the arm's reach beyond the far
/// table edge (range 1), 5 cm grid, three grasp heights, yaw in 10 deg steps.
std::vector<Pose> table_poses(bool beyond_reach) {
  std::vector<Pose> poses;
  const double x0 = beyond_reach ? 0.45 : -0.25;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (double z : {0.005, 0.03, 0.06})
        for (int yaw = 0; yaw < 180; yaw += 10)
          poses.push_back(top_down(x0 + 0.05 * i, -0.25 + 0.05 * j, z, yaw * std::numbers::pi / 180.0));
  return poses;
}

/// One cell with the default settings for every case: its arm and table layout are all that
/// reachable() uses.
const SimCell& default_cell() {
  static const std::unique_ptr<SimCell> configured = [] {
    auto cell = std::make_unique<SimCell>();
    cell->configure(Parameters::defaults(SimCell::schema()), PluginContext{});
    return cell;
  }();
  return *configured;
}

/// The same poses as UR5 flange poses in the base frame (SimCell::flange_in_base).
std::vector<Eigen::Isometry3d> flange_poses(const SimCell& cell, const std::vector<Pose>& tool_poses) {
  Eigen::Isometry3d tcp_to_flange = Eigen::Isometry3d::Identity();
  tcp_to_flange.translation() = Eigen::Vector3d(0, 0, -cell.settings().tool_length);
  std::vector<Eigen::Isometry3d> flanges;
  for (const Pose& p : tool_poses) flanges.push_back(cell.table_to_base() * p.isometry() * tcp_to_flange);
  return flanges;
}

template <class Reachable>
void run(benchmark::State& state, std::size_t pose_count, Reachable&& reachable) {
  std::size_t reached = 0;
  for (auto _ : state) {
    reached = 0;
    for (std::size_t i = 0; i < pose_count; ++i) reached += reachable(i) ? 1 : 0;
    benchmark::DoNotOptimize(reached);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * pose_count));
  state.counters["poses"] = static_cast<double>(pose_count);
  state.counters["reachable"] = static_cast<double>(reached);
}

void BM_Ur5InverseNotEmpty(benchmark::State& state) {
  const auto flanges = flange_poses(default_cell(), table_poses(state.range(0) != 0));
  const Ur5Limits limits = default_cell().settings().ur5_limits;
  run(state, flanges.size(), [&](std::size_t i) { return !ur5_inverse(flanges[i], limits).empty(); });
}
BENCHMARK(BM_Ur5InverseNotEmpty)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_Ur5HasSolution(benchmark::State& state) {
  const auto flanges = flange_poses(default_cell(), table_poses(state.range(0) != 0));
  const Ur5Limits limits = default_cell().settings().ur5_limits;
  run(state, flanges.size(), [&](std::size_t i) { return ur5_has_solution(flanges[i], limits); });
}
BENCHMARK(BM_Ur5HasSolution)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// What the planner's filter calls (Scene::reachable).
void BM_SimCellReachable(benchmark::State& state) {
  const SimCell& cell = default_cell();
  const auto poses = table_poses(state.range(0) != 0);
  run(state, poses.size(), [&](std::size_t i) { return cell.reachable(poses[i]); });
}
BENCHMARK(BM_SimCellReachable)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// The same test with the reason text of an unreachable pose (move_tool's check).
void BM_SimCellReachProblem(benchmark::State& state) {
  const SimCell& cell = default_cell();
  const auto poses = table_poses(state.range(0) != 0);
  run(state, poses.size(), [&](std::size_t i) { return cell.reach_problem(poses[i]).empty(); });
}
BENCHMARK(BM_SimCellReachProblem)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
