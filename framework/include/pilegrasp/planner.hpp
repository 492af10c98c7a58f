#pragma once
// One-frame planning (paper Fig. 2 inner steps): segment -> (change detection) -> sample ->
// filter -> interference ranking -> robustness ranking -> choice. Written against the
// interfaces only; `pilegrasp plan` and the pick loop both use it.
// Order of the steps: every filter runs on the sampled hypotheses (setting rejected_reason),
// then the ranker sees ALL hypotheses, rejected ones included, so it can score the in-stroke
// hypotheses that the collision filter dropped (the paper's negative interference scores);
// then the index evaluates the survivors of the objects in ranking order.
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/loader.hpp>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp {

struct Pipeline {
  PluginHandle<Segmenter> segmenter;
  PluginHandle<ChangeDetector> change_detector;  ///< optional
  PluginHandle<GraspSampler> sampler;
  std::vector<PluginHandle<GraspFilter>> filters;
  PluginHandle<ObjectRanker> ranker;             ///< optional: without it, objects keep scene order
  PluginHandle<RobustnessIndex> index;
  std::string index_name;                        ///< plugin name, for reports
  /// Optional: the same steps with a coarser segmenter (`pipeline.fallback_segmenter`), which
  /// the pick loop plans with only when this pipeline finds no feasible grasp.
  std::shared_ptr<Pipeline> fallback;
};

struct ChosenGrasp {
  GraspHypothesis grasp;
  IndexResult index;
  Pose tool_in_table;       ///< top-down tool pose at the grasp
};

struct StageTimings {
  double segment = 0, change = 0, sample = 0, filter = 0, interference = 0, robustness = 0, total = 0;
};

struct PlanResult {
  Scene scene;
  std::vector<GraspHypothesis> hypotheses;
  std::map<std::size_t, IndexResult> index_results;  ///< by position in `hypotheses`
  ObjectRanking ranking;
  std::optional<ChosenGrasp> chosen;
  std::string reason;        ///< why nothing was chosen, when chosen is empty
  StageTimings timings_ms;
  /// The table frame the objects are in (the frame's, or the segmenter's fit); for drawing.
  std::optional<Eigen::Matrix4d> camera_to_table;
  int exact_evaluations = 0; ///< index evaluations (bounds save the others)
  int early_exits = 0;       ///< evaluations the index stopped once the grasp could not win
  std::vector<int> demoted_objects;  ///< objects tried last by the retry policy (failed there recently)
  int hypotheses_regenerated = 0;
  int hypotheses_reused = 0;
};

struct PlannerOptions {
  double min_index_value = 0.0;
  bool use_bounds = true;
  /// Tie tolerance when choosing within an object (relative above 1): nearer the centroid wins.
  double tie_tolerance = 1e-9;
  /// With use_bounds: ask the index for the candidate's bound again just before its exact
  /// evaluation (the index may have tightened it from the grasps evaluated since the sort, e.g.
  /// equilibrium_robustness's recent binding normals) and skip the candidate when it cannot win.
  bool rebound = true;
  /// Retry policy after a failed grasp (nothing lifted), for the next `failure_memory` plans:
  /// an object whose outline contains a failed grasp's centre is tried after every other
  /// object, and within it the grasps within `failure_radius` of a failed centre and
  /// `failure_yaw_rad` of its yaw are chosen only when none of its other grasps is feasible.
  /// 0 plans as if nothing had failed (only the exact same grasp on an unchanged object is
  /// excluded). A failed pinch usually leaves the object where it was, so the same best grasp
  /// would otherwise be tried again and again.
  int failure_memory = 0;
  double failure_radius = 0.02;
  double failure_yaw_rad = 20.0 * 3.14159265358979323846 / 180.0;
};

/// The choice within one object's candidates (positions in `hypotheses`, unrejected), written
/// so that bounds never change it: among the feasible results (index feasible and, for
/// higher-is-better indices, value >= min_index_value), the best score S; every feasible
/// result within tie_tolerance * max(1, |S|) of S ties, and the tied one nearest `centroid`
/// (then the lowest position) is chosen. With use_bounds, candidates are evaluated in
/// decreasing bound order and a candidate is skipped once its bound is below the tie window of
/// the best feasible score so far (it can neither win nor tie); with use_bounds false every
/// candidate is evaluated. Once a best exists, candidates go through evaluate_above with the
/// tie window's floor, so an index may stop early on a candidate that cannot tie. Exact results
/// are stored in `results`.
struct ObjectChoice {
  std::optional<std::size_t> chosen;
  int exact_evaluations = 0;
  int early_exits = 0;  ///< evaluate_above stopped: the candidate provably could not tie the best
  int bounds_asked = 0;
};
ObjectChoice choose_in_object(const std::vector<GraspHypothesis>& hypotheses, const std::vector<std::size_t>& candidates,
                              RobustnessIndex& index, const PlannerOptions& options, const Eigen::Vector2d& centroid,
                              std::map<std::size_t, IndexResult>& results);

/// Top-down tool pose at the grasp centre (table frame): tool z points down (-z of the table),
/// tool x is the closing direction (cos yaw, sin yaw, 0), tool y = z x x.
/// TCP convention: the tool pose is the pad tips (the bottom of the fingers, between the pads),
/// so its z is the grasp height `approach_height_m` = max(table + min_finger_clearance,
/// top - grasp_depth) as the sampler computes it. The arm's TCP must be set to the pad tips
/// (sim_mujoco: `tcp_above_tips: 0`; a real UR5: the TCP offset on the pendant).
/// The descent onto this pose is force guarded on the cell: it stops at first contact.
Pose grasp_tool_pose(const GraspHypothesis& g);

class Planner {
 public:
  Planner(Pipeline& pipeline, GripperDescription gripper, PlannerOptions options);
  /// Plans on `frame`. With change detection, hypotheses of unchanged objects from the
  /// previous call are reused.
  PlanResult plan(const RgbdFrame& frame, const std::function<bool(const Pose&)>& reachable = {});
  /// Forget the previous frame (e.g. a new pile).
  void reset();
  /// A grasp that failed without changing its object: it is not chosen again while the
  /// change detector keeps that object unchanged (otherwise the same best grasp repeats), and
  /// the retry policy (PlannerOptions::failure_memory) applies to it.
  void note_failed_grasp(const GraspHypothesis& grasp);

 private:
  Pipeline& pipeline_;
  GripperDescription gripper_;
  PlannerOptions options_;
  std::optional<RgbdFrame> previous_frame_;
  std::vector<DetectedObject> previous_objects_;
  std::map<int, std::vector<GraspHypothesis>> previous_hypotheses_;  ///< by object id, unfiltered
  std::map<int, std::vector<GraspHypothesis>> failed_grasps_;        ///< by object id, while unchanged
  struct RecentFailure {
    Eigen::Vector2d centre;
    double yaw_rad = 0.0;
    int age = 0;  ///< plans since the failure
  };
  std::vector<RecentFailure> recent_failures_;  ///< for the retry policy (PlannerOptions::failure_memory)
};

}  // namespace pilegrasp
