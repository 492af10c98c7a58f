#pragma once
// Algorithm interfaces. Each has configure (from PluginBase) and one non-virtual work method
// that checks its input, times the call and calls the protected virtual.
#include <pilegrasp/plugin.hpp>
#include <pilegrasp/types.hpp>

#include <functional>
#include <limits>
#include <optional>
#include <vector>

namespace pilegrasp {

/// What the grasp steps see of one frame.
struct Scene {
  const RgbdFrame* frame = nullptr;            ///< may be null for pure-geometry tests
  std::vector<DetectedObject> objects;
  GripperDescription gripper;
  /// Reachability of a tool pose in the table frame (inverse kinematics); null = all reachable.
  /// Filters may call it from several threads at once (Cell::reachable is a const query).
  std::function<bool(const Pose&)> reachable;
  [[nodiscard]] const DetectedObject* find(int object_id) const {
    for (const auto& o : objects) if (o.id == object_id) return &o;
    return nullptr;
  }
};

class Segmenter : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::Segmenter;
  ~Segmenter() override;
  /// Objects in the frame; an empty table gives an empty vector. Throws InputError if the
  /// frame's buffers do not match its intrinsics.
  std::vector<DetectedObject> segment(const RgbdFrame& frame);
  /// The camera-to-table transform the last segment() worked in: the frame's own, or the one
  /// the segmenter fitted when the frame had none (so grasps can be drawn in the image).
  [[nodiscard]] std::optional<Eigen::Matrix4d> camera_to_table_used() const { return camera_to_table_used_; }
 protected:
  virtual std::vector<DetectedObject> do_segment(const RgbdFrame& frame) = 0;
  /// Segmenters that fit the table frame report it here.
  void report_camera_to_table(const Eigen::Matrix4d& t) { camera_to_table_used_ = t; }
 private:
  std::optional<Eigen::Matrix4d> camera_to_table_used_;
};

struct ChangeReport {
  std::vector<int> changed_ids;   ///< objects of the current frame that need new hypotheses
  std::vector<int> kept_ids;      ///< objects matched to an unchanged previous object
  Mask changed_region;            ///< 255 where the frames differ beyond noise (read with at(u, v))
};

class ChangeDetector : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::ChangeDetector;
  ~ChangeDetector() override;
  /// Matches `current_objects` to `previous_objects` (renumbering ids so they stay stable)
  /// and sets each object's `changed` flag. With no previous frame everything is changed.
  ChangeReport detect(const RgbdFrame* previous, const std::vector<DetectedObject>& previous_objects,
                      const RgbdFrame& current, std::vector<DetectedObject>& current_objects);
 protected:
  virtual ChangeReport do_detect(const RgbdFrame* previous, const std::vector<DetectedObject>& previous_objects,
                                 const RgbdFrame& current, std::vector<DetectedObject>& current_objects) = 0;
};

class GraspSampler : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::GraspSampler;
  ~GraspSampler() override;
  /// Deterministic hypotheses for one object of the scene: the same object gives the same list
  /// whatever else was sampled before. The planner calls this from several threads at once, for
  /// different objects of one scene, so an implementation must not change shared state.
  std::vector<GraspHypothesis> sample(const Scene& scene, const DetectedObject& object);
 protected:
  virtual std::vector<GraspHypothesis> do_sample(const Scene& scene, const DetectedObject& object) = 0;
};

class GraspFilter : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::GraspFilter;
  ~GraspFilter() override;
  /// Sets `rejected_reason` on hypotheses it drops; already-rejected ones are left alone.
  void apply(const Scene& scene, std::vector<GraspHypothesis>& hypotheses);
 protected:
  virtual void do_apply(const Scene& scene, std::vector<GraspHypothesis>& hypotheses) = 0;
};

struct ObjectRanking {
  std::vector<int> object_ids;                     ///< scene order
  std::vector<std::vector<int>> interference;      ///< matrix (i, j) in scene order
  std::vector<double> global_scores;               ///< scene order
  std::vector<int> order;                          ///< object ids, best first
};

class ObjectRanker : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::ObjectRanker;
  ~ObjectRanker() override;
  /// Orders the scene's objects; may set `interference_score` on the hypotheses.
  ObjectRanking rank(const Scene& scene, std::vector<GraspHypothesis>& hypotheses);
 protected:
  virtual ObjectRanking do_rank(const Scene& scene, std::vector<GraspHypothesis>& hypotheses) = 0;
};

class RobustnessIndex : public PluginBase {
 public:
  static constexpr PluginKind kKind = PluginKind::RobustnessIndex;
  ~RobustnessIndex() override;
  /// Exact value. Throws InputError (naming the field) for NaN, non-normalisable normals,
  /// fewer than two contacts, or all contacts at the centroid.
  IndexResult evaluate(const GraspWrenchInput& grasp);
  /// Exact value when its score is at least `floor`; otherwise the index may stop as soon as it
  /// proves score < floor and return `proven_below` (a ranker that only needs to beat `floor`
  /// uses this). Indices without an early exit return evaluate(grasp).
  IndexResult evaluate_above(const GraspWrenchInput& grasp, double floor);
  /// Cheap upper bound on evaluate(grasp).score; +inf when the index has none.
  double score_upper_bound(const GraspWrenchInput& grasp);
  /// Starts a search over one set of candidates (the planner calls it before it bounds and
  /// scores one object's grasps). An index that carries state from call to call to speed its
  /// bounds and early exits up (recent binding facets, a cache) drops it here: which candidates
  /// a search evaluates exactly, and what it reports for them, then depend on that search's
  /// candidates only, never on what the process evaluated before (a frame planned again, or
  /// replayed with `pilegrasp plan`, gives the same plan.json).
  void begin_search();
  /// Index-specific identity, for reports.
  [[nodiscard]] virtual std::string unit() const = 0;
  [[nodiscard]] virtual Better better() const = 0;
 protected:
  virtual IndexResult do_evaluate(const GraspWrenchInput& grasp) = 0;
  virtual IndexResult do_evaluate_above(const GraspWrenchInput& grasp, double /*floor*/) { return do_evaluate(grasp); }
  virtual double do_score_upper_bound(const GraspWrenchInput& grasp) {
    return std::numeric_limits<double>::infinity();
  }
  /// Drop any state kept between calls (see begin_search); stateless indices keep the default.
  virtual void do_begin_search() {}
};

/// Shared input check used by RobustnessIndex::evaluate; returns "" or "field: problem".
std::string check_wrench_input(const GraspWrenchInput& grasp);

}  // namespace pilegrasp
