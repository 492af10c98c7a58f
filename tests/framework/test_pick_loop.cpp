#include <catch2/catch.hpp>

#include "test_util.hpp"

#include <pilegrasp/host.hpp>

using namespace pilegrasp;
using test_util::TempDir;

namespace {

struct LoopRun {
  RunSummary summary;
  std::vector<AttemptRecord> attempts;
};

LoopRun run_loop(const std::vector<std::string>& sets) {
  TempDir d;
  const std::string cfg = d.write("loop.yaml", std::string("plugin_paths: [") + TEST_PLUGINS_GOOD + "]\n" + R"(
pipeline:
  segmenter: { plugin: test_segmenter }
  sampler: { plugin: test_sampler, params: { per_object: 3 } }
  filters: [ { plugin: test_width_filter } ]
  index: { plugin: test_index, params: { value: 10 } }
devices:
  cell: { plugin: test_cell, params: { objects: 3 } }
  camera: { plugin: test_camera }
  arm: { plugin: test_arm }
  gripper: { plugin: test_gripper }
safety:
  workspace_min: [-1, -1, -0.1]
  workspace_max: [1, 1, 1]
loop:
  max_attempts: 10
  wait_for_objects_s: 0.1
  max_empty_frames: 2
)");
  Host host = load_host(cfg, sets);
  Pipeline pipeline = build_pipeline(host, 1);
  Devices devices = build_devices(host, 1);
  PickLoop loop(pipeline, devices, host.config.gripper.value_or(GripperDescription{}), host.config.loop);
  LoopRun r;
  r.summary = loop.run();
  r.attempts = loop.attempts();
  return r;
}

/// One object with 20 hypotheses, planned with bounds and without, by the test index with
/// `index_params`.
std::pair<PlanResult, PlanResult> plan_with_and_without_bounds(const std::string& index_params) {
  TempDir d;
  const std::string cfg = d.write("p.yaml", std::string("plugin_paths: [") + TEST_PLUGINS_GOOD + "]\n" + R"(
pipeline:
  segmenter: { plugin: test_segmenter }
  sampler: { plugin: test_sampler, params: { per_object: 20 } }
  index: { plugin: test_index, params: )" + index_params + " }\n");
  Host host = load_host(cfg, {});
  Pipeline pipeline = build_pipeline(host, 1);
  RgbdFrame f;
  f.intrinsics = {16, 4, 10, 10, 8, 2};
  f.depth.assign(64, 1.0f);
  f.depth[0] = 0.5f;
  Planner with_bounds(pipeline, GripperDescription{}, PlannerOptions{0.0, true, 1e-9});
  PlanResult a = with_bounds.plan(f);
  Planner without(pipeline, GripperDescription{}, PlannerOptions{0.0, false, 1e-9});
  PlanResult b = without.plan(f);
  return {std::move(a), std::move(b)};
}

}  // namespace

TEST_CASE("pick loop: clears the pile and stops with 'cleared'") {
  auto r = run_loop({});
  CHECK(r.summary.stop_reason == StopReason::Cleared);
  CHECK(r.summary.cleared);
  CHECK(r.summary.objects == 3);
  CHECK(r.summary.removed == 3);
  CHECK(r.summary.attempts == 3);
  CHECK(r.summary.grasp_success == Approx(1.0));
  REQUIRE(r.attempts.size() == 3);
  for (const auto& a : r.attempts) {
    CHECK(a.outcome == AttemptOutcome::Success);
    REQUIRE(a.target_truth_id);
    CHECK(a.lifted_ids == std::vector<int>{*a.target_truth_id});
    // The index prefers the hypothesis through the centroid (offset 0).
    CHECK(a.grasp.grasp.index_in_object == 0);
  }
}

TEST_CASE("pick loop: objects remaining but not seen stop with 'no_objects'") {
  auto r = run_loop({"devices.cell.params.invisible=true"});
  CHECK(r.summary.stop_reason == StopReason::NoObjects);
  CHECK_FALSE(r.summary.cleared);
  CHECK(r.summary.attempts == 0);
}

TEST_CASE("pick loop: no feasible grasp stops with its reason") {
  auto r = run_loop({"pipeline.index.params.value=-5"});
  CHECK(r.summary.stop_reason == StopReason::NoFeasibleGrasp);
  CHECK(r.summary.attempts == 0);
  CHECK(r.summary.stop_message.find("feasible") != std::string::npos);
  auto f = run_loop({"pipeline.filters.0.params.max_width=0.01"});
  CHECK(f.summary.stop_reason == StopReason::NoFeasibleGrasp);
  CHECK(f.summary.stop_message.find("rejected by a filter") != std::string::npos);
}

TEST_CASE("pick loop: the fallback segmentation is planned with only when the main one has no feasible grasp") {
  // Main segmentation: 10 cm footprints, every pinch wider than the 85 mm filter.
  const std::vector<std::string> wide = {"pipeline.segmenter.params.half_size=0.05"};
  auto alone = run_loop(wide);
  CHECK(alone.summary.stop_reason == StopReason::NoFeasibleGrasp);
  auto with_fallback = wide;
  with_fallback.push_back("pipeline.fallback_segmenter={plugin: test_segmenter, params: {half_size: 0.02}}");
  auto r = run_loop(with_fallback);
  CHECK(r.summary.stop_reason == StopReason::Cleared);
  CHECK(r.summary.removed == 3);
  REQUIRE(r.attempts.size() == 3);
  for (const auto& a : r.attempts) {
    CHECK(a.fallback_segmentation);
    CHECK(a.grasp.grasp.width_m == Approx(0.04));
  }
  // A main segmentation that works is used as it is, never the fallback.
  auto fine = run_loop({"pipeline.fallback_segmenter={plugin: test_segmenter, params: {half_size: 0.05}}"});
  CHECK(fine.summary.cleared);
  for (const auto& a : fine.attempts) CHECK_FALSE(a.fallback_segmentation);
  // Both fail: the stop message gives both reasons.
  auto none = run_loop({"pipeline.filters.0.params.max_width=0.01", "pipeline.fallback_segmenter={plugin: test_segmenter}"});
  CHECK(none.summary.stop_reason == StopReason::NoFeasibleGrasp);
  CHECK(none.summary.stop_message.find("fallback segmentation") != std::string::npos);
}

TEST_CASE("pick loop: failing grasps stop at the attempt limit") {
  auto r = run_loop({"devices.gripper.params.grasps_hold=false", "loop.max_attempts=4"});
  CHECK(r.summary.stop_reason == StopReason::AttemptLimit);
  CHECK(r.summary.attempts == 4);
  CHECK(r.summary.removed == 0);
  // Paper's success: successes / (attempts + objects left) = 0 / (4 + 3).
  CHECK(r.summary.grasp_success == Approx(0.0));
  for (const auto& a : r.attempts) CHECK(a.outcome == AttemptOutcome::None);
}

TEST_CASE("pick loop: a device fault stops the loop, keeping the attempt record") {
  // A successful attempt makes 5 arm moves (approach, descend, lift, bin, retreat): move 6 is
  // the second attempt's approach.
  auto r = run_loop({"devices.arm.params.fault_on_move=6"});
  CHECK(r.summary.stop_reason == StopReason::Fault);
  CHECK(r.summary.stop_message.find("protective stop") != std::string::npos);
  REQUIRE(r.attempts.size() == 2);
  CHECK(r.attempts[0].outcome == AttemptOutcome::Success);
  CHECK(r.attempts[1].outcome == AttemptOutcome::Aborted);
  auto c = run_loop({"devices.camera.params.fail_after=1"});
  CHECK(c.summary.stop_reason == StopReason::Fault);
  CHECK(c.summary.stop_message.find("camera") != std::string::npos);
}

TEST_CASE("pick loop: a recorded camera running out of frames ends the run without a fault") {
  auto r = run_loop({"devices.camera.params.end_after=2"});
  CHECK(r.summary.stop_reason == StopReason::EndOfFrames);
  CHECK(std::string(to_string(r.summary.stop_reason)) == "end_of_frames");
  CHECK(r.summary.stop_message.find("recording ended") != std::string::npos);
  CHECK(r.summary.attempts == 2);  // one attempt per frame
  CHECK_FALSE(r.summary.cleared);
}

TEST_CASE("pick loop: the safety envelope refuses moves before they reach the arm") {
  auto r = run_loop({"safety.workspace_max=[0.15, 1, 1]"});  // object 2 and 3 lie beyond x = 0.15
  CHECK(r.summary.stop_reason == StopReason::Fault);
  CHECK(r.summary.stop_message.find("outside the workspace") != std::string::npos);
}

TEST_CASE("planner: bounds skip exact evaluations that cannot change the choice") {
  const auto [a, b] = plan_with_and_without_bounds("{ value: 10, bound_slack: 0 }");
  REQUIRE(a.chosen);
  REQUIRE(b.chosen);
  CHECK(a.chosen->grasp.index_in_object == b.chosen->grasp.index_in_object);
  CHECK(b.exact_evaluations == 20);
  // The bounds are tight here: hypothesis 0 attains its bound and no other bound beats it.
  CHECK(a.exact_evaluations == 1);
}

TEST_CASE("planner: an index's early exit skips grasps that cannot tie, choosing the same grasp") {
  const auto [a, b] = plan_with_and_without_bounds("{ value: 10, bound_slack: 100, early_exit: true }");
  REQUIRE(a.chosen);
  REQUIRE(b.chosen);
  CHECK(a.chosen->grasp.index_in_object == b.chosen->grasp.index_in_object);
  CHECK(a.chosen->index.value == b.chosen->index.value);
  // The bounds are 100 N loose, so they skip nothing: the first (best-bounded) grasp is exact,
  // every other one is stopped early and not kept as a result.
  CHECK(a.exact_evaluations == 1);
  CHECK(a.early_exits == 19);
  CHECK(a.index_results.size() == 1);
  CHECK(b.exact_evaluations == 20);
  CHECK(b.early_exits == 0);
}

TEST_CASE("pick loop: after a failed grasp the retry policy tries another object first") {
  // The first close slips. With the policy the second attempt goes to the next object and the
  // failed one is picked last; without it the same object (and grasp) is tried again.
  auto with_policy = run_loop({"devices.gripper.params.fail_first=1", "loop.failure_memory=4"});
  REQUIRE(with_policy.attempts.size() == 4);
  CHECK(with_policy.attempts[0].outcome == AttemptOutcome::None);
  CHECK(with_policy.attempts[1].target_object != with_policy.attempts[0].target_object);
  CHECK(with_policy.attempts[3].target_object == with_policy.attempts[0].target_object);
  CHECK(with_policy.summary.cleared);
  auto without = run_loop({"devices.gripper.params.fail_first=1", "loop.failure_memory=0"});
  REQUIRE(without.attempts.size() == 4);
  CHECK(without.attempts[1].target_object == without.attempts[0].target_object);
  CHECK(without.attempts[1].grasp.grasp.index_in_object == without.attempts[0].grasp.grasp.index_in_object);
  CHECK(without.summary.cleared);
  // Memory 1: the failure is forgotten after one plan, so only attempt 2 avoids the object.
  auto short_memory = run_loop({"devices.gripper.params.fail_first=1", "loop.failure_memory=1"});
  REQUIRE(short_memory.attempts.size() == 4);
  CHECK(short_memory.attempts[1].target_object != short_memory.attempts[0].target_object);
  CHECK(short_memory.attempts[2].target_object == short_memory.attempts[0].target_object);
}

TEST_CASE("pick loop: an object lost on the way to the bin is a failed grasp the planner knows of") {
  // The first lifted object slips out above the bin (the gripper's object detection says so) and
  // falls back. The attempt fails; with the retry policy the next attempt goes to another object,
  // as after a grasp that lifted nothing.
  auto r = run_loop({"devices.gripper.params.drop_first=1", "loop.failure_memory=4"});
  REQUIRE(r.attempts.size() == 4);
  CHECK(r.attempts[0].outcome == AttemptOutcome::None);
  CHECK_FALSE(r.attempts[0].gripper_holding);
  CHECK(r.attempts[1].target_object != r.attempts[0].target_object);
  CHECK(r.attempts[3].target_object == r.attempts[0].target_object);
  CHECK(r.summary.removed == 3);
  CHECK(r.summary.cleared);
}

TEST_CASE("pick loop: objects beside the workspace are picked before the run counts as cleared") {
  auto r = run_loop({"devices.cell.params.beside_workspace=1"});
  CHECK(r.summary.stop_reason == StopReason::Cleared);
  CHECK(r.summary.objects == 3);
  CHECK(r.summary.removed == 3);
  CHECK(r.summary.attempts == 3);
  CHECK(r.summary.cleared);
}
