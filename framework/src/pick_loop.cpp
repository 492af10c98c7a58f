#include <pilegrasp/pick_loop.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <set>

namespace pilegrasp {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::Cleared: return "cleared";
    case StopReason::NoObjects: return "no_objects";
    case StopReason::NoFeasibleGrasp: return "no_feasible_grasp";
    case StopReason::AttemptLimit: return "attempt_limit";
    case StopReason::Fault: return "fault";
    case StopReason::EndOfFrames: return "end_of_frames";
  }
  return "?";
}

const char* to_string(AttemptOutcome o) {
  switch (o) {
    case AttemptOutcome::Success: return "success";
    case AttemptOutcome::None: return "none";
    case AttemptOutcome::Double: return "double";
    case AttemptOutcome::Aborted: return "aborted";
  }
  return "?";
}

PickLoop::PickLoop(Pipeline& pipeline, Devices& devices, GripperDescription gripper, LoopConfig loop)
    : pipeline_(pipeline),
      devices_(devices),
      gripper_(std::move(gripper)),
      loop_(loop),
      planner_(pipeline, gripper_, planner_options(loop)) {
  if (pipeline.fallback) fallback_planner_.emplace(*pipeline.fallback, gripper_, planner_options(loop));
}

Status PickLoop::execute(const ChosenGrasp& chosen, AttemptRecord& record) {
  Arm& arm = *devices_.arm;
  Gripper& gripper = *devices_.gripper;
  const Eigen::Isometry3d table_to_base = devices_.cell->table_to_base();
  auto in_base = [&](const Pose& p) { return Pose::from_isometry(table_to_base * p.isometry()); };
  auto at_height = [](Pose p, double z) { p.position.z() = z; return p; };

  const Pose grasp = chosen.tool_in_table;
  // The fingers open opening_margin per side wider than where the planner placed the pads
  // (approach_clearance outside each contact): contours from a noisy depth image lie a few mm
  // inside the true outline. The finger-collision filter checks the pads out to that opening.
  const double open_width =
      std::min(gripper_.max_stroke, chosen.grasp.width_m + 2 * (gripper_.approach_clearance + gripper_.opening_margin));
  const double v = loop_.speed, a = loop_.acceleration;
  const double grip_speed = 0.1;

  if (auto s = gripper.move(open_width, grip_speed, gripper_.max_grip_force); !s) return s;
  if (auto s = arm.move_to(in_base(at_height(grasp, grasp.position.z() + loop_.approach_height)), v, a); !s) return s;
  // The descent is slow enough for a force-guarded stop (the cell or the robot program stops it
  // on first contact; a hard press is a protective stop): at most 0.1 m/s, 2 mm per 20 ms.
  if (auto s = arm.move_to(in_base(grasp), std::min(0.1, v * 0.5), a); !s) return s;
  if (auto st = arm.state(); st)
    record.descent_stop_above_m = (table_to_base.inverse() * st->tool_pose.isometry()).translation().z() - grasp.position.z();
  if (auto s = gripper.move(0.0, grip_speed, gripper_.max_grip_force); !s) return s;
  if (auto st = gripper.status(); st) record.closed_width_m = st->width_m;
  if (auto s = arm.move_to(in_base(at_height(grasp, loop_.lift_height)), v * 0.5, a); !s) return s;

  // What the grasp holds is judged after the lift: ground truth in simulation, the gripper's
  // object detection on hardware.
  // The planner may learn only from what a real robot knows: the gripper's object detection.
  if (auto st = gripper.status(); st) record.gripper_holding = st->object_detected;
  auto truth = devices_.cell->ground_truth();
  bool holding = false;
  if (truth) {
    record.lifted_ids = truth->lifted_last_attempt;
    holding = !record.lifted_ids.empty();
  } else {
    auto st = gripper.status();
    if (!st) return st.status();
    holding = st->object_detected;
  }
  if (holding) {
    Eigen::Vector3d bin = loop_.has_bin_position ? loop_.bin_position
                                                 : devices_.cell->bin_position().value_or(Eigen::Vector3d(0, 0.4, 0.3));
    Pose drop = grasp;
    drop.position = bin;
    drop.position.z() = std::max(bin.z(), loop_.lift_height);
    if (auto s = arm.move_to(in_base(drop), v, a); !s) return s;
    // An object that slipped out on the way has let the fingers close: the robot knows this
    // grasp failed (its planner then avoids it), as a real gripper's object detection tells.
    if (auto st = gripper.status(); st && !st->object_detected) record.gripper_holding = false;
    if (auto s = gripper.move(open_width, grip_speed, gripper_.max_grip_force); !s) return s;
    // Retreat upwards after the release: the object falls into the bin meanwhile, so the
    // outcome below sees it there and not in mid-air beside the workspace.
    if (auto s = arm.move_to(in_base(at_height(drop, drop.position.z() + 0.05)), v, a); !s) return s;
  } else {
    if (auto s = gripper.move(open_width, grip_speed, gripper_.max_grip_force); !s) return s;
  }
  if (truth) {
    // Objects released above the bin are counted by the cell; refresh what was lifted.
    auto after = devices_.cell->ground_truth();
    if (after && record.lifted_ids.empty()) record.lifted_ids = after->lifted_last_attempt;
    // An object counts as picked when it reached the bin: one that slipped out on the way (back
    // onto the pile, or beside the workspace) was lifted but not removed.
    if (after) {
      auto still_on_table = [&](int id) {
        return std::find(after->objects_in_workspace.begin(), after->objects_in_workspace.end(), id) != after->objects_in_workspace.end() ||
               std::find(after->objects_out_of_workspace.begin(), after->objects_out_of_workspace.end(), id) != after->objects_out_of_workspace.end();
      };
      std::erase_if(record.lifted_ids, still_on_table);
    }
  }
  const std::size_t n = record.lifted_ids.size();
  if (truth) record.outcome = n == 0 ? AttemptOutcome::None : (n == 1 ? AttemptOutcome::Success : AttemptOutcome::Double);
  else record.outcome = holding ? AttemptOutcome::Success : AttemptOutcome::None;
  return Status::success();
}

RunSummary PickLoop::run(const RunObserver& observer) {
  RunSummary summary;
  attempts_.clear();
  planner_.reset();
  if (fallback_planner_) fallback_planner_->reset();
  auto truth0 = devices_.cell->ground_truth();
  bool counted_objects = false;
  if (truth0) {
    // Every object on the table counts, also one the pile drop threw past the workspace edge
    // (it is still seen, reachable and picked, and counts as left if it stays).
    summary.objects = static_cast<int>(truth0->objects_in_workspace.size() + truth0->objects_out_of_workspace.size());
    counted_objects = true;
  }
  std::set<int> pushed_before;
  if (truth0) pushed_before.insert(truth0->objects_out_of_workspace.begin(), truth0->objects_out_of_workspace.end());

  const auto deadline = std::chrono::milliseconds(static_cast<long>(std::max(1.0, loop_.wait_for_objects_s * 1000.0)));
  int successes = 0;
  int empty_frames = 0;
  // The table is clear when no object is left on it, inside the workspace or beside it (an
  // object pushed past the edge is still seen and picked, and counts as left if it stays).
  auto table_clear = [](const GroundTruth& t) { return t.objects_in_workspace.empty() && t.objects_out_of_workspace.empty(); };
  auto finish = [&](StopReason reason, std::string message) {
    summary.stop_reason = reason;
    summary.stop_message = std::move(message);
    return summary;
  };
  for (;;) {
    if (summary.attempts >= loop_.max_attempts) {
      finish(StopReason::AttemptLimit, "attempt limit " + std::to_string(loop_.max_attempts) + " reached");
      break;
    }
    auto frame = devices_.camera->grab(deadline);
    if (!frame && frame.status().code == ErrorCode::EndOfStream) {
      finish(StopReason::EndOfFrames, std::string("camera: ") + frame.status().message);
      break;
    }
    if (!frame) {
      devices_.arm->stop();
      finish(StopReason::Fault, std::string("camera: ") + frame.status().message);
      break;
    }
    const auto t_plan = Clock::now();
    const auto reachable = [this](const Pose& p) { return devices_.cell->reachable(p); };
    PlanResult plan = planner_.plan(frame.value(), reachable);
    bool used_fallback = false;
    if (!plan.chosen && !plan.scene.objects.empty() && fallback_planner_) {
      // Coarse-to-fine: pieces of one rigid object can block each other's fingers; planning
      // on the coarser segmentation gives them one footprint. Its own planner remembers its
      // own failed grasps, so a failing merged grasp is not repeated while nothing changes.
      PlanResult coarse = fallback_planner_->plan(frame.value(), reachable);
      if (coarse.chosen) {
        spdlog::info("main segmentation: {}; planning on the fallback segmentation ({} objects)", plan.reason, coarse.scene.objects.size());
        plan = std::move(coarse);
        used_fallback = true;
      } else {
        plan.reason += "; the fallback segmentation: " + coarse.reason;
      }
    }
    plan.scene.frame = &frame.value();
    const double plan_ms = seconds_since(t_plan) * 1000.0;
    if (!counted_objects) {
      summary.objects = static_cast<int>(plan.scene.objects.size());
      counted_objects = true;
    }
    if (observer.on_plan) observer.on_plan(plan);
    if (plan.scene.objects.empty()) {
      if (++empty_frames < loop_.max_empty_frames) continue;
      auto truth = devices_.cell->ground_truth();
      const bool nothing_left = !truth || table_clear(*truth);
      finish(nothing_left ? StopReason::Cleared : StopReason::NoObjects,
             nothing_left ? "no objects remain" : "objects remain but none is detected");
      break;
    }
    empty_frames = 0;
    if (!plan.chosen) {
      finish(StopReason::NoFeasibleGrasp, plan.reason);
      break;
    }
    AttemptRecord rec;
    rec.number = summary.attempts + 1;
    rec.grasp = *plan.chosen;
    rec.target_object = plan.chosen->grasp.object_id;
    rec.index_name = pipeline_.index_name;
    rec.plan_ms = plan_ms;
    rec.hypotheses_regenerated = plan.hypotheses_regenerated;
    rec.hypotheses_reused = plan.hypotheses_reused;
    rec.fallback_segmentation = used_fallback;
    if (auto truth = devices_.cell->ground_truth(); truth && truth->object_at)
      rec.target_truth_id = truth->object_at(plan.chosen->grasp.centre.x(), plan.chosen->grasp.centre.y());
    const auto t_exec = Clock::now();
    Status s = execute(*plan.chosen, rec);
    rec.execute_s = seconds_since(t_exec);
    if (auto truth = devices_.cell->ground_truth()) {
      for (int id : truth->objects_out_of_workspace)
        if (!pushed_before.count(id)) { rec.pushed_out.push_back(id); pushed_before.insert(id); }
    }
    ++summary.attempts;
    if (!s) {
      rec.outcome = AttemptOutcome::Aborted;
      rec.message = s.message;
      devices_.arm->stop();
      attempts_.push_back(rec);
      if (observer.on_attempt) observer.on_attempt(rec, plan);
      finish(StopReason::Fault, s.message);
      break;
    }
    if (!rec.gripper_holding) (used_fallback ? *fallback_planner_ : planner_).note_failed_grasp(rec.grasp.grasp);
    if (rec.outcome == AttemptOutcome::Success) ++successes;
    summary.removed += static_cast<int>(rec.lifted_ids.size());
    if (!devices_.cell->ground_truth() && rec.outcome == AttemptOutcome::Success) summary.removed += 1;
    spdlog::info("attempt {}: object {} yaw {:.3f} rad width {:.4f} m {} = {:.3f} -> {}", rec.number, rec.target_object,
                 rec.grasp.grasp.yaw_rad, rec.grasp.grasp.width_m, rec.index_name, rec.grasp.index.value, to_string(rec.outcome));
    attempts_.push_back(rec);
    if (observer.on_attempt) observer.on_attempt(rec, plan);
    if (auto truth = devices_.cell->ground_truth(); truth && table_clear(*truth)) {
      finish(StopReason::Cleared, "no objects remain");
      break;
    }
  }
  int left = std::max(0, summary.objects - summary.removed);
  if (auto truth = devices_.cell->ground_truth())
    left = static_cast<int>(truth->objects_in_workspace.size() + truth->objects_out_of_workspace.size());
  summary.cleared = left == 0 && summary.stop_reason == StopReason::Cleared;
  const int denom = summary.attempts + left;
  summary.grasp_success = denom > 0 ? static_cast<double>(successes) / denom : 0.0;
  return summary;
}

}  // namespace pilegrasp
