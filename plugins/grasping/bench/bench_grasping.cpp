// Sampling + filters + interference ranking for an 11-object pile (issue 5 target: <= 3 ms).
#include "pile_scene.hpp"

#include <benchmark/benchmark.h>
#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/grasping/reference.hpp>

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

}  // namespace

BENCHMARK(BM_Sample)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Filters)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Interference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_InterferenceReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleFilterInterference)->Args({5, 10})->Args({10, 20})->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
