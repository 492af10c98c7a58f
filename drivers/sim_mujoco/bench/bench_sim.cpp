// bench_sim: simulated camera frame, pile reset, and a scripted pick cycle (the physics cost
// of one attempt of the pick loop: approach, descend, close, lift, bin, open).
#include <benchmark/benchmark.h>
#include <pilegrasp/sim/sim_devices.hpp>

#include <cmath>

namespace {

using namespace pilegrasp;
using namespace pilegrasp::sim;

std::unique_ptr<SimCell> make_cell(const std::string& objects, std::uint64_t seed) {
  auto cell = std::make_unique<SimCell>();
  Parameters p = Parameters::defaults(SimCell::schema());
  p.set("objects", objects);
  PluginContext ctx;
  ctx.instance_name = "bench.cell";
  ctx.seed = seed;
  cell->configure(p, ctx);
  return cell;
}

Pose top_down(const Eigen::Vector3d& p, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
  t.translation() = p;
  return Pose::from_isometry(t);
}

void BM_CameraFrame(benchmark::State& state) {
  auto cell = make_cell("paper11", 3);
  SimKinect camera;
  Parameters p = Parameters::defaults(SimKinect::schema());
  p.set("threads", static_cast<std::int64_t>(state.range(0)));
  PluginContext ctx;
  ctx.cell = cell.get();
  ctx.seed = 1;
  camera.configure(p, ctx);
  for (auto _ : state) {
    auto frame = camera.grab(std::chrono::milliseconds(1000));
    benchmark::DoNotOptimize(frame.ok());
  }
}
BENCHMARK(BM_CameraFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PileReset(benchmark::State& state) {
  auto cell = make_cell("paper11", 1);
  std::uint64_t seed = 10;
  double settle = 0;
  for (auto _ : state) {
    (void)cell->reset(seed++);
    settle += cell->last_settle_time();
  }
  state.counters["settle_s"] = benchmark::Counter(settle, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_PileReset)->Unit(benchmark::kMillisecond)->Iterations(5);

/// One oracle pick per iteration: the highest object, pinched across its shorter side.
void BM_ScriptedPick(benchmark::State& state) {
  auto cell = make_cell("paper11", 7);
  int lifted = 0, attempts = 0;
  double sim_s = 0;
  for (auto _ : state) {
    auto gt = cell->ground_truth();
    if (gt->objects_in_workspace.empty()) {
      state.PauseTiming();
      (void)cell->reset(static_cast<std::uint64_t>(attempts) + 100);
      state.ResumeTiming();
      continue;
    }
    int best = gt->objects_in_workspace.front();
    for (int id : gt->objects_in_workspace)
      if (cell->object_pose(id).position.z() > cell->object_pose(best).position.z()) best = id;
    const Pose o = cell->object_pose(best);
    const double t0 = cell->sim_time();
    const Eigen::Vector3d above(o.position.x(), o.position.y(), 0.15);
    const double yaw = 0.0;
    (void)cell->gripper_move(0.085, 0.1, 40);
    (void)cell->move_tool(top_down(above, yaw), 0.5, 1.5);
    (void)cell->move_tool(top_down({above.x(), above.y(), std::max(0.01, o.position.z())}, yaw), 0.25, 1.0);
    (void)cell->gripper_move(0.0, 0.1, 40);
    (void)cell->move_tool(top_down(above, yaw), 0.25, 1.0);
    lifted += static_cast<int>(cell->ground_truth()->lifted_last_attempt.size() == 1);
    (void)cell->move_tool(top_down(*cell->bin_position(), 0.0), 0.5, 1.5);
    (void)cell->gripper_move(0.085, 0.1, 40);
    cell->step(0.3);
    sim_s += cell->sim_time() - t0;
    ++attempts;
  }
  state.counters["single_lifts"] = lifted;
  state.counters["sim_s_per_attempt"] = benchmark::Counter(sim_s, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ScriptedPick)->Unit(benchmark::kMillisecond)->Iterations(12);

}  // namespace

BENCHMARK_MAIN();
