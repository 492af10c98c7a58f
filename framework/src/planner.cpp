#include <pilegrasp/planner.hpp>

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>

namespace pilegrasp {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
}  // namespace

Pose grasp_tool_pose(const GraspHypothesis& g) {
  const Eigen::Vector3d x(std::cos(g.yaw_rad), std::sin(g.yaw_rad), 0.0);
  const Eigen::Vector3d z(0.0, 0.0, -1.0);
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = x;
  t.linear().col(1) = y;
  t.linear().col(2) = z;
  t.translation() = Eigen::Vector3d(g.centre.x(), g.centre.y(), g.approach_height_m);
  return Pose::from_isometry(t);
}

namespace {
/// Lowest score that still ties with `best` (increasing in `best`, so a bound below it for
/// the best so far stays below it for every later, higher best).
double tie_floor(double best, double tie_tolerance) { return best - tie_tolerance * std::max(1.0, std::abs(best)); }
}  // namespace

ObjectChoice choose_in_object(const std::vector<GraspHypothesis>& hypotheses, const std::vector<std::size_t>& candidates,
                              RobustnessIndex& index, const PlannerOptions& options, const Eigen::Vector2d& centroid,
                              std::map<std::size_t, IndexResult>& results) {
  ObjectChoice out;
  index.begin_search();  // this search's results depend on its candidates only
  std::vector<std::size_t> order = candidates;
  std::vector<double> bound(order.size(), std::numeric_limits<double>::infinity());
  if (options.use_bounds) {
    for (std::size_t k = 0; k < order.size(); ++k) bound[k] = index.score_upper_bound(hypotheses[order[k]].wrench_input());
    out.bounds_asked += static_cast<int>(order.size());
    std::vector<std::size_t> perm(order.size());
    std::iota(perm.begin(), perm.end(), 0);
    std::stable_sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return bound[a] > bound[b]; });
    std::vector<std::size_t> sorted_order(order.size());
    std::vector<double> sorted_bound(order.size());
    for (std::size_t k = 0; k < perm.size(); ++k) sorted_order[k] = order[perm[k]], sorted_bound[k] = bound[perm[k]];
    order = std::move(sorted_order);
    bound = std::move(sorted_bound);
  }
  double best_score = -std::numeric_limits<double>::infinity();
  std::vector<std::pair<std::size_t, double>> feasible;  // (position, score)
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    const bool have_best = !feasible.empty();
    if (options.use_bounds && have_best) {
      const double floor = tie_floor(best_score, options.tie_tolerance);
      if (bound[k] < floor) break;  // sorted: no later candidate can tie either
      if (options.rebound) {
        ++out.bounds_asked;
        if (std::min(bound[k], index.score_upper_bound(hypotheses[i].wrench_input())) < floor) continue;
      }
    }
    // Once a best exists, a candidate only matters if it reaches the tie window: let the index
    // stop as soon as it proves it cannot (the result is then not exact and is not kept).
    IndexResult res = options.use_bounds && have_best
                          ? index.evaluate_above(hypotheses[i].wrench_input(), tie_floor(best_score, options.tie_tolerance))
                          : index.evaluate(hypotheses[i].wrench_input());
    if (res.proven_below) {
      ++out.early_exits;
      continue;
    }
    ++out.exact_evaluations;
    // min_index_value applies to higher-is-better indices (the paper's s >= threshold).
    const bool ok = res.feasible && (res.better == Better::Lower || !std::isfinite(res.value) ||
                                     res.value >= options.min_index_value);
    if (ok) {
      feasible.emplace_back(i, res.score);
      best_score = std::max(best_score, res.score);
    }
    results[i] = std::move(res);
  }
  if (feasible.empty()) return out;
  const double floor = tie_floor(best_score, options.tie_tolerance);
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& [i, score] : feasible) {
    if (score < floor) continue;
    const double d = (hypotheses[i].centre.head<2>() - centroid).norm();
    if (!out.chosen || d < nearest || (d == nearest && i < *out.chosen)) {
      nearest = d;
      out.chosen = i;
    }
  }
  return out;
}

Planner::Planner(Pipeline& pipeline, GripperDescription gripper, PlannerOptions options)
    : pipeline_(pipeline), gripper_(std::move(gripper)), options_(options) {}

void Planner::reset() {
  previous_frame_.reset();
  previous_objects_.clear();
  previous_hypotheses_.clear();
  failed_grasps_.clear();
  recent_failures_.clear();
}

void Planner::note_failed_grasp(const GraspHypothesis& grasp) {
  failed_grasps_[grasp.object_id].push_back(grasp);
  if (options_.failure_memory > 0) recent_failures_.push_back({grasp.centre.head<2>(), grasp.yaw_rad, 0});
}

namespace {
/// Even-odd crossing test against the outer outline (holes do not matter here: a failed
/// grasp's centre over a ring's hole still belongs to the ring).
bool outline_contains(const Polygon2d& polygon, const Eigen::Vector2d& p) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()))
      inside = !inside;
  }
  return inside;
}
}  // namespace

PlanResult Planner::plan(const RgbdFrame& frame, const std::function<bool(const Pose&)>& reachable) {
  const auto t_start = Clock::now();
  PlanResult r;
  auto t = Clock::now();
  std::vector<DetectedObject> objects = pipeline_.segmenter->segment(frame);
  r.timings_ms.segment = ms_since(t);
  r.camera_to_table = pipeline_.segmenter->camera_to_table_used();

  t = Clock::now();
  if (pipeline_.change_detector) {
    pipeline_.change_detector->detect(previous_frame_ ? &*previous_frame_ : nullptr, previous_objects_, frame, objects);
  } else {
    for (auto& o : objects) o.changed = true;
  }
  r.timings_ms.change = ms_since(t);

  // The filters and the ranker see the frame (e.g. the field-of-view filter projects into it),
  // with the camera-to-table transform the segmenter used; the result does not keep it: the
  // caller sets it again if it keeps the frame alive.
  std::optional<RgbdFrame> frame_with_table;
  if (!frame.has_camera_to_table && r.camera_to_table) {
    frame_with_table = frame;  // rare: an uncalibrated camera whose table plane was fitted
    frame_with_table->camera_to_table = *r.camera_to_table;
    frame_with_table->has_camera_to_table = true;
  }
  r.scene.frame = frame_with_table ? &*frame_with_table : &frame;
  r.scene.objects = std::move(objects);
  r.scene.gripper = gripper_;
  r.scene.reachable = reachable;

  t = Clock::now();
  // Each object's hypotheses: reused from the previous plan when it did not change, else
  // sampled afresh. The returned list gets one copy of each (the filters edit it); the sampler's
  // own vectors are kept, unfiltered, for the next plan's change detection.
  std::vector<std::vector<GraspHypothesis>> fresh;
  fresh.reserve(r.scene.objects.size());
  struct Part {
    int object_id;
    const std::vector<GraspHypothesis>* hypotheses;
    bool reused;
  };
  std::vector<Part> parts;  // scene order
  std::vector<const DetectedObject*> to_sample;
  for (const auto& o : r.scene.objects) {
    auto prev = previous_hypotheses_.find(o.id);
    if (!o.changed && prev != previous_hypotheses_.end()) {
      parts.push_back({o.id, &prev->second, true});
      r.hypotheses_reused += static_cast<int>(prev->second.size());
    } else {
      if (o.polygon_m.size() < 3) continue;  // degenerate contour: no hypotheses, logged below
      parts.push_back({o.id, nullptr, false});
      to_sample.push_back(&o);
    }
  }
  // The objects are sampled in parallel (GraspSampler::sample's contract allows it), each into
  // its own slot; a failure is reported for the first failing object in scene order, as a
  // serial loop would.
  fresh.resize(to_sample.size());
  {
    std::vector<std::exception_ptr> errors(to_sample.size());
    tbb::parallel_for(std::size_t{0}, to_sample.size(), [&](std::size_t k) {
      try {
        fresh[k] = pipeline_.sampler->sample(r.scene, *to_sample[k]);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    });
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
  }
  std::size_t total = 0;
  for (std::size_t k = 0, f = 0; k < parts.size(); ++k) {
    if (!parts[k].reused) {
      parts[k].hypotheses = &fresh[f++];
      r.hypotheses_regenerated += static_cast<int>(parts[k].hypotheses->size());
    }
    total += parts[k].hypotheses->size();
  }
  r.hypotheses.reserve(total);
  for (const Part& p : parts) r.hypotheses.insert(r.hypotheses.end(), p.hypotheses->begin(), p.hypotheses->end());
  for (auto& h : r.hypotheses) {
    h.rejected_reason.clear();
    h.interference_score = kNaN;
  }
  // The vectors kept for the next plan, by object id (the last object of an id wins). Reused
  // ones move over from previous_hypotheses_ at the end, so that a plan that throws before
  // then leaves it as it was.
  std::map<int, std::vector<GraspHypothesis>> sampled;
  std::vector<int> reused_ids;
  for (std::size_t k = 0, f = 0; k < parts.size(); ++k) {
    const int id = parts[k].object_id;
    std::erase(reused_ids, id);
    if (parts[k].reused) {
      sampled.erase(id);
      reused_ids.push_back(id);
    } else {
      sampled.insert_or_assign(id, std::move(fresh[f++]));
    }
  }
  r.timings_ms.sample = ms_since(t);

  // Failed grasps stay excluded only while their object is unchanged.
  for (auto it = failed_grasps_.begin(); it != failed_grasps_.end();) {
    const DetectedObject* o = r.scene.find(it->first);
    if (!o || o->changed) it = failed_grasps_.erase(it);
    else ++it;
  }
  for (auto& h : r.hypotheses) {
    auto f = failed_grasps_.find(h.object_id);
    if (f == failed_grasps_.end()) continue;
    for (const auto& bad : f->second) {
      const double dyaw = std::abs(std::remainder(h.yaw_rad - bad.yaw_rad, M_PI));
      if ((h.centre.head<2>() - bad.centre.head<2>()).norm() < 0.004 && dyaw < 0.09) {
        h.rejected_reason = "failed_before: this grasp failed on the unchanged object";
        break;
      }
    }
  }

  t = Clock::now();
  for (auto& f : pipeline_.filters) f->apply(r.scene, r.hypotheses);
  r.timings_ms.filter = ms_since(t);

  t = Clock::now();
  if (pipeline_.ranker) {
    r.ranking = pipeline_.ranker->rank(r.scene, r.hypotheses);
  } else {
    for (const auto& o : r.scene.objects) {
      r.ranking.object_ids.push_back(o.id);
      r.ranking.order.push_back(o.id);
    }
  }
  r.timings_ms.interference = ms_since(t);

  t = Clock::now();
  // Retry policy: objects with a recent failure go last, their failed-like grasps last within.
  for (auto& f : recent_failures_) ++f.age;
  std::erase_if(recent_failures_, [&](const RecentFailure& f) { return f.age > options_.failure_memory; });
  auto failed_here = [&](const DetectedObject* obj) {
    return obj && obj->polygon_m.size() >= 3 &&
           std::any_of(recent_failures_.begin(), recent_failures_.end(),
                       [&](const RecentFailure& f) { return outline_contains(obj->polygon_m, f.centre); });
  };
  auto like_a_failure = [&](const GraspHypothesis& h) {
    return std::any_of(recent_failures_.begin(), recent_failures_.end(), [&](const RecentFailure& f) {
      return (h.centre.head<2>() - f.centre).norm() < options_.failure_radius &&
             std::abs(std::remainder(h.yaw_rad - f.yaw_rad, M_PI)) < options_.failure_yaw_rad;
    });
  };
  std::vector<int> order;
  for (int object_id : r.ranking.order)
    if (!failed_here(r.scene.find(object_id))) order.push_back(object_id);
  for (int object_id : r.ranking.order)
    if (failed_here(r.scene.find(object_id))) order.push_back(object_id), r.demoted_objects.push_back(object_id);
  for (int object_id : order) {
    const DetectedObject* obj = r.scene.find(object_id);
    const bool demoted = std::find(r.demoted_objects.begin(), r.demoted_objects.end(), object_id) != r.demoted_objects.end();
    std::vector<std::size_t> fresh, like_failed;
    for (std::size_t i = 0; i < r.hypotheses.size(); ++i)
      if (r.hypotheses[i].object_id == object_id && !r.hypotheses[i].rejected())
        (demoted && like_a_failure(r.hypotheses[i]) ? like_failed : fresh).push_back(i);
    const Eigen::Vector2d centroid = obj ? Eigen::Vector2d(obj->centroid_m.head<2>()) : Eigen::Vector2d::Zero();
    ObjectChoice choice;
    for (const auto* candidates : {&fresh, &like_failed}) {
      if (candidates->empty()) continue;
      const ObjectChoice tier = choose_in_object(r.hypotheses, *candidates, *pipeline_.index, options_, centroid, r.index_results);
      choice.exact_evaluations += tier.exact_evaluations;
      choice.early_exits += tier.early_exits;
      choice.chosen = tier.chosen;
      if (choice.chosen) break;
    }
    r.exact_evaluations += choice.exact_evaluations;
    r.early_exits += choice.early_exits;
    if (choice.chosen) {
      ChosenGrasp c;
      c.grasp = r.hypotheses[*choice.chosen];
      c.index = r.index_results[*choice.chosen];
      c.tool_in_table = grasp_tool_pose(c.grasp);
      r.chosen = c;
      break;
    }
  }
  r.timings_ms.robustness = ms_since(t);
  r.scene.frame = nullptr;
  if (!r.chosen) {
    if (r.scene.objects.empty()) r.reason = "no objects detected";
    else {
      std::size_t survivors = 0;
      for (const auto& h : r.hypotheses) survivors += h.rejected() ? 0 : 1;
      r.reason = survivors == 0 ? "every hypothesis was rejected by a filter (" + std::to_string(r.hypotheses.size()) + " sampled)"
                                : "no surviving grasp is feasible for the index (" + std::to_string(survivors) + " evaluated)";
    }
  }
  previous_frame_ = frame;
  previous_objects_ = r.scene.objects;
  for (int id : reused_ids) sampled.insert_or_assign(id, std::move(previous_hypotheses_.at(id)));
  previous_hypotheses_ = std::move(sampled);
  r.timings_ms.total = ms_since(t_start);
  spdlog::debug("plan: {} objects, {} hypotheses ({} regenerated, {} reused), {} exact index evaluations, {:.2f} ms",
                r.scene.objects.size(), r.hypotheses.size(), r.hypotheses_regenerated, r.hypotheses_reused,
                r.exact_evaluations, r.timings_ms.total);
  return r;
}

}  // namespace pilegrasp
