#pragma once
// The pick loop of paper Fig. 2: detect -> (none: wait) -> plan -> execute -> repeat, until no
// objects remain, no feasible grasp exists, the attempt limit is hit, or a device faults.
#include <pilegrasp/config.hpp>
#include <pilegrasp/devices.hpp>
#include <pilegrasp/planner.hpp>

#include <functional>
#include <string>
#include <vector>

namespace pilegrasp {

/// Members are destroyed in reverse order: gripper, arm, camera, then the cell they share.
struct Devices {
  PluginHandle<Cell> cell;
  PluginHandle<Camera> camera;
  PluginHandle<Arm> arm;
  PluginHandle<Gripper> gripper;
};

/// EndOfFrames: a recorded camera (replay, dry run) has no frame left; not a fault.
enum class StopReason { Cleared, NoObjects, NoFeasibleGrasp, AttemptLimit, Fault, EndOfFrames };
const char* to_string(StopReason r);

enum class AttemptOutcome { Success, None, Double, Aborted };
const char* to_string(AttemptOutcome o);

struct AttemptRecord {
  int number = 0;
  int target_object = 0;
  std::optional<int> target_truth_id;
  std::vector<int> lifted_ids;
  std::vector<int> pushed_out;
  ChosenGrasp grasp;
  std::string index_name;
  AttemptOutcome outcome = AttemptOutcome::Aborted;
  double plan_ms = 0.0;
  double execute_s = 0.0;
  std::string message;  ///< fault text for Aborted
  bool gripper_holding = false;  ///< the gripper's own object detection after the lift and at the drop point
  int hypotheses_regenerated = 0;
  int hypotheses_reused = 0;
  /// Planned with `pipeline.fallback_segmenter`: the main segmentation left no feasible grasp.
  bool fallback_segmentation = false;
  /// Diagnostics of the execution: how far above the planned grasp height the force-guarded
  /// descent stopped (a pad met something on the way down), and the gripper's width once
  /// closed (about 0: it closed on nothing). NaN when the devices do not report them.
  double descent_stop_above_m = kNaN;
  double closed_width_m = kNaN;
};

struct RunSummary {
  int objects = 0;        ///< true objects at start (ground truth), or detected at start
  int removed = 0;
  int attempts = 0;
  double grasp_success = 0.0;  ///< successes / (attempts + objects left), paper §5
  bool cleared = false;
  StopReason stop_reason = StopReason::NoObjects;
  std::string stop_message;
};

struct RunObserver {
  std::function<void(const AttemptRecord&, const PlanResult&)> on_attempt;
  std::function<void(const PlanResult&)> on_plan;
};

class PickLoop {
 public:
  PickLoop(Pipeline& pipeline, Devices& devices, GripperDescription gripper, LoopConfig loop);
  /// Runs one episode on the devices as they are (the caller resets the cell first).
  RunSummary run(const RunObserver& observer = {});
  [[nodiscard]] const std::vector<AttemptRecord>& attempts() const { return attempts_; }

 private:
  Status execute(const ChosenGrasp& grasp, AttemptRecord& record);
  Pipeline& pipeline_;
  Devices& devices_;
  GripperDescription gripper_;
  LoopConfig loop_;
  Planner planner_;
  std::optional<Planner> fallback_planner_;  ///< with pipeline.fallback, its own state
  std::vector<AttemptRecord> attempts_;
};

}  // namespace pilegrasp
