// Sampling + filters + interference ranking for an 11-object pile (issue 5 target: <= 3 ms).
#include "pile_scene.hpp"

#include <benchmark/benchmark.h>
#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/grasping/reference.hpp>
#include <pilegrasp/loader.hpp>
#include <pilegrasp/planner.hpp>

#include <map>

namespace {

using namespace pilegrasp;
namespace g = pilegrasp::grasping;

std::vector<GraspHypothesis> sample(const Scene& scene, const g::ParallelLinesOptions& options = {}) {
  std::vector<GraspHypothesis> all;
  for (const auto& o : scene.objects) {
    auto h = g::sample_parallel_lines(o, options);
    all.insert(all.end(), h.begin(), h.end());
  }
  return all;
}

void filter(const Scene& scene, std::vector<GraspHypothesis>& h) {
  g::apply_stroke_filter(scene.gripper, h);
  g::apply_finger_collision_filter(scene, h);
  g::apply_reachability_filter(scene, h);
}

void count(benchmark::State& state, const std::vector<GraspHypothesis>& h) {
  int kept = 0;
  for (const auto& x : h) kept += x.rejected() ? 0 : 1;
  state.counters["hypotheses"] = static_cast<double>(h.size());
  state.counters["kept"] = kept;
}

void BM_Sample(benchmark::State& state) {
  const Scene scene = g::bench::pile_scene();
  std::vector<GraspHypothesis> h;
  for (auto _ : state) {
    h = sample(scene);
    benchmark::DoNotOptimize(h.data());
  }
  count(state, h);
}

void BM_Filters(benchmark::State& state) {
  const Scene scene = g::bench::pile_scene();
  const auto sampled = sample(scene);
  std::vector<GraspHypothesis> h;
  for (auto _ : state) {
    state.PauseTiming();
    h = sampled;
    g::detail::release_scene_geometry();  // as after a plan's ranking: each iteration builds it
    state.ResumeTiming();
    filter(scene, h);
  }
  count(state, h);
}

void BM_Interference(benchmark::State& state) {
  const Scene scene = g::bench::pile_scene();
  auto h = sample(scene);
  filter(scene, h);
  for (auto _ : state) {
    ObjectRanking r = g::rank_by_interference(scene, h);
    benchmark::DoNotOptimize(r.order.data());
  }
  count(state, h);
}

// The unoptimised path (one GEOS query per candidate pad and object), for the speed-up ratio.
void BM_InterferenceReference(benchmark::State& state) {
  const Scene scene = g::bench::pile_scene();
  auto h = sample(scene);
  filter(scene, h);
  for (auto _ : state) {
    ObjectRanking r = g::detail::rank_by_interference_reference(scene, h);
    benchmark::DoNotOptimize(r.order.data());
  }
  count(state, h);
}

// Args: line spacing in mm, angle step in degrees (the defaults are 5 mm and 10 deg).
void BM_SampleFilterInterference(benchmark::State& state) {
  const Scene scene = g::bench::pile_scene();
  g::ParallelLinesOptions options;
  options.line_spacing = static_cast<double>(state.range(0)) * 1e-3;
  options.angle_step_deg = static_cast<double>(state.range(1));
  std::vector<GraspHypothesis> h;
  for (auto _ : state) {
    h = sample(scene, options);
    filter(scene, h);
    ObjectRanking r = g::rank_by_interference(scene, h);
    benchmark::DoNotOptimize(r.order.data());
  }
  count(state, h);
}

// The planner's robustness stage on this pile: objects in interference order, the paper's index
// (equilibrium_robustness plugin, wrench box in the grasp frame as configs/plan_paper.yaml),
// bounded choice until the first object with a feasible grasp (framework/src/planner.cpp).
// Arg: 0 = bounds only, 1 = re-bounding before each exact evaluation. Skipped when the quality
// plugin is not in this build.
void BM_Robustness(benchmark::State& state) {
  PluginRegistry registry({PILEGRASP_PLUGIN_BUILD_DIR});
  registry.scan();
  const DiscoveredPlugin* info = nullptr;
  for (const auto& p : registry.plugins())
    if (p.entry.kind == PluginKind::RobustnessIndex && p.entry.name == "equilibrium_robustness") info = &p;
  if (!info) {
    state.SkipWithError("equilibrium_robustness plugin not built");
    return;
  }
  Parameters params = Parameters::defaults(info->entry.schema);
  params.set("wrench_box_frame", std::string("grasp"));
  const Scene scene = g::bench::pile_scene();
  auto h = sample(scene);
  filter(scene, h);
  g::apply_friction_cone_filter(scene, h);
  const ObjectRanking ranking = g::rank_by_interference(scene, h);
  PlannerOptions options;
  options.rebound = state.range(0) != 0;
  int exact = 0, objects = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto index = registry.create<RobustnessIndex>("equilibrium_robustness", params, PluginContext{});
    std::map<std::size_t, IndexResult> results;
    state.ResumeTiming();
    exact = objects = 0;
    for (int id : ranking.order) {
      std::vector<std::size_t> candidates;
      for (std::size_t i = 0; i < h.size(); ++i)
        if (h[i].object_id == id && !h[i].rejected()) candidates.push_back(i);
      if (candidates.empty()) continue;
      ++objects;
      const ObjectChoice c = choose_in_object(h, candidates, *index, options, h[candidates.front()].object_centroid.head<2>(), results);
      exact += c.exact_evaluations;
      if (c.chosen) break;
    }
  }
  state.counters["exact_evaluations"] = exact;
  state.counters["objects_ranked"] = objects;
}

}  // namespace

BENCHMARK(BM_Robustness)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sample)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Filters)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Interference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_InterferenceReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleFilterInterference)->Args({5, 10})->Args({10, 20})->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
