// Segmentation time of a 640x480 frame of an 11-object pile (issue 4 target: <= 5 ms median;
// issue 5 asks the same of the segment stage of the plan), whole and stage by stage.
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

/// Times `segment` (frame -> objects) on the pile frame and reports the object count.
template <class Segment>
void run_segmenter(benchmark::State& state, Segment segment) {
  const auto& frame = pile_frame();
  std::size_t n = 0;
  for (auto _ : state) {
    auto objects = segment(frame);
    n = objects.size();
    benchmark::DoNotOptimize(objects);
  }
  state.counters["objects"] = static_cast<double>(n);
}

void run_table_watershed(benchmark::State& state, const pp::TableWatershedOptions& o) {
  run_segmenter(state, [&](const pilegrasp::RgbdFrame& f) { return pp::segment_table_watershed(f, o); });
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

// The main job's segmenter (configs/sim_paper.yaml: depth_clusters with concave-crease edges at
// 40 deg, the plugin's 75 deg tilt limit).
pp::DepthClusterOptions sim_paper_options() {
  pp::DepthClusterOptions o;
  o.plane_fit.max_tilt_deg = 75;
  o.clusters.crease_angle_deg = 40;
  return o;
}

void BM_DepthClustersCreases(benchmark::State& state) {
  const auto o = sim_paper_options();
  run_segmenter(state, [&](const pilegrasp::RgbdFrame& f) { return pp::segment_depth_clusters(f, o); });
}
BENCHMARK(BM_DepthClustersCreases)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The stages of both segmenters one by one (table view, object mask, labels, footprints), each
// on the previous stage's output for the pile frame, with the sim_paper options.
struct StageInputs {
  pp::TableView view;
  pilegrasp::Mask mask;
  pp::LabelImage clusters, watershed;
};
const StageInputs& stage_inputs() {
  static const StageInputs in = [] {
    const auto& frame = pile_frame();
    const auto o = sim_paper_options();
    StageInputs s;
    s.view = pp::make_table_view(frame, o.table, o.plane_fit);
    s.mask = pp::extract_object_mask(frame, s.view, o.extraction);
    s.clusters = pp::depth_clusters(frame, s.view, s.mask, o.clusters);
    s.watershed = pp::watershed_segments(frame, s.view, s.mask, pp::WatershedOptions{});
    return s;
  }();
  return in;
}

/// Times `step` (one stage call, returning something to keep alive) over the iterations.
template <class Step>
void run_stage(benchmark::State& state, Step step) {
  for (auto _ : state) benchmark::DoNotOptimize(step());
}

void BM_StageTableView(benchmark::State& state) {
  const auto o = sim_paper_options();
  pp::TableView view;
  run_stage(state, [&] { pp::fill_table_view(pile_frame(), o.table, o.plane_fit, view); return view.z.data(); });
}
BENCHMARK(BM_StageTableView)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_StageObjectMask(benchmark::State& state) {
  const auto o = sim_paper_options();
  pilegrasp::Mask mask;
  run_stage(state, [&] { pp::extract_object_mask(pile_frame(), stage_inputs().view, o.extraction, mask); return mask.data.data(); });
}
BENCHMARK(BM_StageObjectMask)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_StageClusterLabels(benchmark::State& state) {
  const auto o = sim_paper_options();
  const auto& in = stage_inputs();
  pp::LabelImage labels;
  run_stage(state, [&] { pp::depth_clusters(pile_frame(), in.view, in.mask, o.clusters, labels); return labels.data.data(); });
}
BENCHMARK(BM_StageClusterLabels)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_StageWatershedLabels(benchmark::State& state) {
  const auto& in = stage_inputs();
  pp::LabelImage labels;
  run_stage(state, [&] { pp::watershed_segments(pile_frame(), in.view, in.mask, pp::WatershedOptions{}, labels); return labels.data.data(); });
}
BENCHMARK(BM_StageWatershedLabels)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_StageFootprints(benchmark::State& state) {
  const bool watershed = state.range(0) == 1;
  const auto& labels = watershed ? stage_inputs().watershed : stage_inputs().clusters;
  run_stage(state, [&] { return pp::objects_from_labels(pile_frame(), stage_inputs().view, labels, pp::FootprintOptions{}); });
}
// Arg: 0 = on the depth clusters, 1 = on the watershed segments.
BENCHMARK(BM_StageFootprints)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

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
