// bench_sim: simulated camera frame, pile reset, a scripted pick cycle (the physics cost
// of one attempt of the pick loop: approach, descend, close, lift, bin, open), and the whole
// one-frame plan of the main job on a rendered pile (issue 5's latency, per stage), and the
// grasp stages of that plan on the segmenter's pieces against the same pieces merged by truth.
#include <benchmark/benchmark.h>
#include <pilegrasp/host.hpp>
#include <pilegrasp/sim/sim_devices.hpp>
#include <pilegrasp_perception/perception.hpp>

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>
#include <vector>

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
    // Oracle: the object with the highest visible top, pinched across the narrow side of its
    // visible footprint at half its height.
    RenderSettings rs;
    rs.camera_to_table.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    rs.camera_to_table.translation() = Eigen::Vector3d(0, 0, 0.7);
    RenderBuffers clean;
    cell->render(rs, clean);
    const int n = cell->object_count();
    std::vector<Eigen::Vector2d> lo(n, Eigen::Vector2d::Constant(1e9)), hi(n, Eigen::Vector2d::Constant(-1e9));
    std::vector<double> top(n, 0);
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * 640 + u;
        const int id = clean.object_id[i];
        if (id < 0) continue;
        const double z = clean.depth[i];
        const Eigen::Vector2d q((u - 319.5) / 525 * z, -(v - 239.5) / 525 * z);
        lo[id] = lo[id].cwiseMin(q);
        hi[id] = hi[id].cwiseMax(q);
        top[id] = std::max(top[id], 0.7 - z);
      }
    int best = static_cast<int>(std::max_element(top.begin(), top.end()) - top.begin());
    const Eigen::Vector2d c = (lo[best] + hi[best]) / 2, extent = hi[best] - lo[best];
    const double t0 = cell->sim_time();
    const Eigen::Vector3d above(c.x(), c.y(), 0.15);
    const double yaw = extent.x() < extent.y() ? 0.0 : M_PI / 2;
    const double grasp_z = std::max(0.5 * top[best], top[best] - 0.03);
    (void)cell->gripper_move(0.085, 0.1, 40);
    (void)cell->move_tool(top_down(above, yaw), 0.25, 1.0);
    (void)cell->move_tool(top_down({above.x(), above.y(), grasp_z}, yaw), 0.125, 1.0);
    (void)cell->gripper_move(0.0, 0.1, static_cast<double>(state.range(0)));
    (void)cell->move_tool(top_down(above, yaw), 0.125, 1.0);
    lifted += static_cast<int>(cell->ground_truth()->lifted_last_attempt.size() == 1);
    (void)cell->move_tool(top_down(*cell->bin_position(), 0.0), 0.25, 1.0);
    (void)cell->gripper_move(0.085, 0.1, 40);
    cell->step(0.3);
    sim_s += cell->sim_time() - t0;
    ++attempts;
  }
  state.counters["single_lifts"] = lifted;
  state.counters["physics_steps"] = static_cast<double>(cell->step_count());
  state.counters["skipped_steps"] = static_cast<double>(cell->skipped_step_count());
  state.counters["sim_s_per_attempt"] = benchmark::Counter(sim_s, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ScriptedPick)->Arg(40)->Arg(200)->Unit(benchmark::kMillisecond)->Iterations(12);

}  // namespace

/// The round trip of a cache line between the first two CPUs this process may run on (ns,
/// median of 9 batches of 2,000; NaN with fewer than two CPUs). It tells which of this machine's
/// states a plan figure was measured in: the hypervisor places the two vCPUs on cores that share
/// a last-level cache (measured 78-91 ns, grasp stages 2.86-2.89 ms at 8c1081e) or on cores that
/// do not (280-436 ns, 3.38-3.46 ms), and the parallel stages pay every cross-core read.
double core_to_core_round_trip_ns() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0 || CPU_COUNT(&allowed) < 2) return NAN;
  std::array<int, 2> cpus{-1, -1};
  for (int c = 0, found = 0; c < CPU_SETSIZE && found < 2; ++c)
    if (CPU_ISSET(c, &allowed)) cpus[static_cast<std::size_t>(found++)] = c;
  const auto pin = [](int cpu) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    pthread_setaffinity_np(pthread_self(), sizeof one, &one);
  };
  constexpr int kBatches = 9, kTrips = 2000;
  alignas(64) std::atomic<int> ball{0};
  std::vector<double> batches;
  std::thread partner([&] {
    pin(cpus[1]);
    for (int i = 0; i < kBatches * kTrips; ++i) {
      while (ball.load(std::memory_order_acquire) != 2 * i + 1) {
      }
      ball.store(2 * i + 2, std::memory_order_release);
    }
  });
  std::thread server([&] {
    pin(cpus[0]);
    for (int b = 0; b < kBatches; ++b) {
      const auto start = std::chrono::steady_clock::now();
      for (int i = b * kTrips; i < (b + 1) * kTrips; ++i) {
        ball.store(2 * i + 1, std::memory_order_release);
        while (ball.load(std::memory_order_acquire) != 2 * i + 2) {
        }
      }
      batches.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count() / kTrips);
    }
  });
  server.join();
  partner.join();
  std::nth_element(batches.begin(), batches.begin() + kBatches / 2, batches.end());
  return batches[kBatches / 2];
}

/// The benchmark loop of the plan benchmarks: a fresh Planner per iteration (the first plan of
/// a pile, nothing reused) on `frame`, the cell's inverse kinematics as the reachability check.
/// Counters: the planner's own stage times averaged over the iterations (`grasp_stages_ms` =
/// sample + filter + interference; each filter's own time), the last plan's hypothesis and
/// evaluation counts, and the cross-core round trip measured after them (`xcore_rtt_ns`).
void plan_every_iteration(benchmark::State& state, Pipeline& pipeline, const Host& host, const RgbdFrame& frame,
                          const Cell& cell) {
  const auto reachable = [&](const Pose& p) { return cell.reachable(p); };
  StageTimings sum;
  int hypotheses = 0, exact = 0, early = 0;
  std::vector<double> filter_sum(pipeline.filters.size(), 0.0);
  for (auto _ : state) {
    Planner planner(pipeline, *host.config.gripper, planner_options(host.config.loop));
    const PlanResult r = planner.plan(frame, reachable);
    sum.segment += r.timings_ms.segment;
    sum.sample += r.timings_ms.sample;
    sum.filter += r.timings_ms.filter;
    sum.interference += r.timings_ms.interference;
    sum.robustness += r.timings_ms.robustness;
    sum.total += r.timings_ms.total;
    for (std::size_t f = 0; f < filter_sum.size(); ++f) filter_sum[f] += pipeline.filters[f]->last_call_ms();
    hypotheses = static_cast<int>(r.hypotheses.size());
    exact = r.exact_evaluations;
    early = r.early_exits;
    benchmark::DoNotOptimize(r.chosen.has_value());
  }
  auto avg = [&](double v) { return benchmark::Counter(v, benchmark::Counter::kAvgIterations); };
  state.counters["segment_ms"] = avg(sum.segment);
  state.counters["sample_ms"] = avg(sum.sample);
  state.counters["filter_ms"] = avg(sum.filter);
  state.counters["interference_ms"] = avg(sum.interference);
  state.counters["grasp_stages_ms"] = avg(sum.sample + sum.filter + sum.interference);
  state.counters["robustness_ms"] = avg(sum.robustness);
  state.counters["total_ms"] = avg(sum.total);
  // Each filter's share of filter_ms (its own call timer), by position and plugin name.
  for (std::size_t f = 0; f < filter_sum.size(); ++f)
    state.counters["filter" + std::to_string(f) + "_" + pipeline.filters[f].plugin_name() + "_ms"] = avg(filter_sum[f]);
  state.counters["hypotheses"] = hypotheses;
  state.counters["exact"] = exact;
  state.counters["early_exits"] = early;
  // Right after the timed plans: the machine's state can change within minutes.
  state.counters["xcore_rtt_ns"] = core_to_core_round_trip_ns();
}

/// Planner::plan on one rendered 11-object pile (the simulated Kinect's noisy frame), with the
/// plugins and parameters of a shipped config: the first plan of a pile, where every object is
/// new (a fresh Planner each iteration, so nothing is reused). Stage times are the planner's own
/// (steady clock), averaged over the iterations; the cell's inverse kinematics is the
/// reachability check, as in the pick loop. Arg: 0 = configs/sim_paper.yaml (the main job),
/// 1 = configs/plan_paper.yaml (the paper's colour watershed).
void BM_PlanRenderedPile(benchmark::State& state) {
  const std::string config = std::string(PILEGRASP_SOURCE_DIR) + (state.range(0) == 0 ? "/configs/sim_paper.yaml" : "/configs/plan_paper.yaml");
  const std::string cell_config = std::string(PILEGRASP_SOURCE_DIR) + "/configs/sim_paper.yaml";
  Host cell_host = load_host(cell_config, {}, {PILEGRASP_PLUGIN_BUILD_DIR});
  Devices devices = build_devices(cell_host, 7);
  auto frame = devices.camera->grab(std::chrono::milliseconds(5000));
  if (!frame) {
    state.SkipWithError("no frame from the simulated camera");
    return;
  }
  Host host = load_host(config, {}, {PILEGRASP_PLUGIN_BUILD_DIR});
  Pipeline pipeline = build_pipeline(host, 7);
  plan_every_iteration(state, pipeline, host, frame.value(), *devices.cell);
}
BENCHMARK(BM_PlanRenderedPile)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

/// A segmenter that returns a fixed list of objects (the benchmark's input).
class FixedSegmenter final : public Segmenter {
 public:
  std::vector<DetectedObject> objects;
 protected:
  void do_configure(const Parameters&) override {}
  std::vector<DetectedObject> do_segment(const RgbdFrame&) override { return objects; }
};

/// How much of the grasp stages' time the over-segmentation costs: BM_PlanRenderedPile's pile
/// and sim_paper.yaml pipeline, with the segmentation done once up front. Arg 0: the segmenter's
/// own segments (20 for the 11 objects of this pile); Arg 1: the same pixels relabelled by the
/// cell's ground truth (each segment joins the true object under its centroid; a segment over
/// no object stays alone), then footprinted as the segmenter does. Counters as
/// BM_PlanRenderedPile's (segment_ms is the fixed list's copy); `objects` is the scene's size.
void BM_PlanTruthMergedPile(benchmark::State& state) {
  const std::string config = std::string(PILEGRASP_SOURCE_DIR) + "/configs/sim_paper.yaml";
  Host host = load_host(config, {}, {PILEGRASP_PLUGIN_BUILD_DIR});
  Devices devices = build_devices(host, 7);
  auto grabbed = devices.camera->grab(std::chrono::milliseconds(5000));
  auto truth = devices.cell->ground_truth();
  if (!grabbed || !truth || !truth->object_at) {
    state.SkipWithError("no frame or no ground truth from the simulated cell");
    return;
  }
  const RgbdFrame& frame = grabbed.value();
  Pipeline pipeline = build_pipeline(host, 7);
  std::vector<DetectedObject> objects = pipeline.segmenter->segment(frame);
  if (state.range(0) == 1) {
    namespace pp = pilegrasp::perception;
    pp::LabelImage labels = pp::labels_from_objects(objects, frame.intrinsics.width, frame.intrinsics.height);
    std::map<int, int> label_of_segment, label_of_truth;
    for (const auto& o : objects) {
      const auto t = truth->object_at(o.centroid_m.x(), o.centroid_m.y());
      const int key = t ? *t : -1 - o.id;  // no true object under it: a region of its own
      const auto [it, added] = label_of_truth.emplace(key, static_cast<int>(label_of_truth.size()) + 1);
      label_of_segment[o.id] = it->second;
    }
    for (auto& v : labels.data)
      if (v != 0) v = label_of_segment.at(v);
    labels.count = static_cast<int>(label_of_truth.size());
    labels.bounds = {0, 0, -1, -1};
    const pp::TableView view = pp::make_table_view(frame, pp::TableSource::Auto, pp::PlaneFitOptions{});
    objects = pp::objects_from_labels(frame, view, labels, pp::FootprintOptions{});
  }
  auto fixed = std::make_unique<FixedSegmenter>();
  fixed->objects = objects;
  pipeline.segmenter = PluginHandle<Segmenter>(nullptr, std::unique_ptr<Segmenter>(std::move(fixed)), "fixed");
  plan_every_iteration(state, pipeline, host, frame, *devices.cell);
  state.counters["objects"] = static_cast<double>(objects.size());
}
BENCHMARK(BM_PlanTruthMergedPile)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

BENCHMARK_MAIN();
