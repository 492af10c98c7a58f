// Segmentation time of a 640x480 frame of an 11-object pile (issue 4 target: <= 5 ms median).
#include <benchmark/benchmark.h>

#include "synthetic_scene.hpp"

#include <pilegrasp_perception/perception.hpp>

namespace {

namespace pp = pilegrasp::perception;

const pilegrasp::RgbdFrame& pile_frame() {
  static const auto scene = [] {
    pilegrasp::testing::RenderOptions ro;
    ro.depth_noise_sd = 0.001;
    ro.color_noise_sd = 2;
    ro.invalid_fraction = 0.01;
    return pilegrasp::testing::render(pilegrasp::testing::eleven_object_pile(), pilegrasp::testing::overhead_camera(), ro);
  }();
  return scene.frame;
}

void run_table_watershed(benchmark::State& state, const pp::TableWatershedOptions& o) {
  const auto& frame = pile_frame();
  std::size_t n = 0;
  for (auto _ : state) {
    auto objects = pp::segment_table_watershed(frame, o);
    n = objects.size();
    benchmark::DoNotOptimize(objects);
  }
  state.counters["objects"] = static_cast<double>(n);
}

void BM_TableWatershed(benchmark::State& state) { run_table_watershed(state, pp::TableWatershedOptions{}); }
BENCHMARK(BM_TableWatershed)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The watershed on 2x2 blocks (option downscale: 2; outlines stay full resolution).
void BM_TableWatershedHalfRes(benchmark::State& state) {
  pp::TableWatershedOptions o;
  o.watershed.downscale = 2;
  run_table_watershed(state, o);
}
BENCHMARK(BM_TableWatershedHalfRes)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// As the pick loop calls it: the previous frame's objects (kept for change detection) are still
// alive while the next frame is segmented, so their freed masks are reused by the heap instead
// of being returned to the kernel and faulted in again.
void BM_TableWatershedPreviousKept(benchmark::State& state) {
  const auto& frame = pile_frame();
  pp::TableWatershedOptions o;
  std::vector<pilegrasp::DetectedObject> previous = pp::segment_table_watershed(frame, o);
  for (auto _ : state) {
    auto objects = pp::segment_table_watershed(frame, o);
    benchmark::DoNotOptimize(objects);
    previous = std::move(objects);
  }
}
BENCHMARK(BM_TableWatershedPreviousKept)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_TableWatershedFittedPlane(benchmark::State& state) {
  auto frame = pile_frame();
  frame.has_camera_to_table = false;
  pp::TableWatershedOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(pp::segment_table_watershed(frame, o));
}
BENCHMARK(BM_TableWatershedFittedPlane)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_DepthClusters(benchmark::State& state) {
  const auto& frame = pile_frame();
  pp::DepthClusterOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(pp::segment_depth_clusters(frame, o));
}
BENCHMARK(BM_DepthClusters)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_FrameDifference(benchmark::State& state) {
  const auto& frame = pile_frame();
  pp::TableWatershedOptions o;
  auto prev = pp::segment_table_watershed(frame, o);
  int next_id = 1;
  pp::detect_changes(nullptr, {}, frame, prev, {}, next_id);
  for (auto _ : state) {
    auto cur = prev;
    benchmark::DoNotOptimize(pp::detect_changes(&frame, prev, frame, cur, {}, next_id));
  }
}
BENCHMARK(BM_FrameDifference)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
