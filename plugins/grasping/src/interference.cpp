// §4.3 / Fig. 4: interference matrix, hypothesis interference scores and global scores.
#include "geos_util.hpp"

#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/grasping/reference.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <string>

namespace pilegrasp::grasping {

namespace {

struct PadInterference {
  double score = 0.0;
  int nearest_object_id = -1;  ///< -1 when no object is nearer than the cap
};

}  // namespace

double object_distance(const DetectedObject& a, const DetectedObject& b) {
  detail::Geos geos;
  const detail::ObjectShape sa = detail::make_object_shape(geos, a);
  const detail::ObjectShape sb = detail::make_object_shape(geos, b);
  return geos.distance(sa.prepared.get(), sb.polygon.get());
}

namespace {

/// Hypothesis scores: the two search variants share everything but the per-pad query.
ObjectRanking rank(const Scene& scene, std::vector<GraspHypothesis>& hypotheses, const InterferenceOptions& options,
                   bool optimised) {
  if (!(options.max_clearance_score > 0))
    throw InputError("interference: max_clearance_score must be > 0, is " + std::to_string(options.max_clearance_score));
  const GripperDescription& gripper = scene.gripper;
  if (!(gripper.interference_distance >= 0))
    throw InputError("interference: gripper.interference_distance must be >= 0");
  detail::Geos geos;
  const detail::SceneShapes shapes = detail::make_scene_shapes(geos, scene);
  const std::size_t n = shapes.shapes.size();
  const double reach = detail::pad_reach(gripper);
  const double cap = options.max_clearance_score;
  detail::PadDistance pad_distance(geos, shapes);

  // Other objects by increasing bounding-box gap; per pad, the search for the nearest stops
  // once the pad's own box gap passes the best signed distance found so far.
  std::vector<std::vector<std::size_t>> by_gap(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j)
      if (j != i) by_gap[i].push_back(j);
    std::stable_sort(by_gap[i].begin(), by_gap[i].end(),
                     [&](std::size_t a, std::size_t b) { return shapes.gap[i][a] < shapes.gap[i][b]; });
  }

  // Hypothesis scores, for every in-stroke hypothesis whatever later filters said: the
  // global score must see colliding grasps too (the paper defines negative scores).
  std::vector<double> score_sum(n, 0.0);
  std::vector<int> score_count(n, 0);
  std::vector<double> grasp_height(n, 0.0);  // table level when an object has no hypothesis
  std::vector<bool> height_known(n, false);
  struct ChunkCandidate {
    double gap;  ///< envelope gap: a lower bound on the chunk's distance to the pad
    std::size_t object, chunk;
  };
  std::vector<ChunkCandidate> chunk_queue;
  // Envelopes of every object and boundary chunk in each grasp direction's frame, built on
  // first use (one per sampled direction).
  struct GraspFrameBounds {
    double c = 1, s = 0;
    std::vector<detail::Bounds> objects;
    std::vector<std::vector<detail::Bounds>> chunks;
  };
  std::map<double, GraspFrameBounds> frames;
  const auto to_grasp_frame = [](const auto& points, double c, double s) {
    detail::Bounds b{INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (const Eigen::Vector2d& p : points) {
      const double u = p.x() * c + p.y() * s, v = -p.x() * s + p.y() * c;
      b.xmin = std::min(b.xmin, u); b.xmax = std::max(b.xmax, u);
      b.ymin = std::min(b.ymin, v); b.ymax = std::max(b.ymax, v);
    }
    return b;
  };
  const auto grasp_frame_bounds = [&](double yaw) -> const GraspFrameBounds& {
    auto it = frames.find(yaw);
    if (it != frames.end()) return it->second;
    GraspFrameBounds f;
    f.c = std::cos(yaw);
    f.s = std::sin(yaw);
    for (const auto& shape : shapes.shapes) {
      detail::Bounds all{INFINITY, INFINITY, -INFINITY, -INFINITY};
      auto& row_bounds = f.chunks.emplace_back();
      for (const auto& chunk : shape.chunks) {
        const detail::Bounds b = to_grasp_frame(chunk.vertices, f.c, f.s);
        row_bounds.push_back(b);
        all = {std::min(all.xmin, b.xmin), std::min(all.ymin, b.ymin), std::max(all.xmax, b.xmax), std::max(all.ymax, b.ymax)};
      }
      f.objects.push_back(all);
    }
    return frames.emplace(yaw, std::move(f)).first->second;
  };
  for (auto& g : hypotheses) {
    const std::size_t row = shapes.row(g.object_id, "interference", g.index_in_object);
    if (!height_known[row]) {
      grasp_height[row] = g.approach_height_m;
      height_known[row] = true;
    }
    if (!within_stroke(g, gripper)) {
      g.interference_score = kNaN;
      continue;
    }
    PadInterference best{cap, -1};
    const double bottom_z = g.approach_height_m;
    const FingerPads pads = finger_pads(g, gripper);
    for (int f = 0; f < 2; ++f) {
      const Polygon2d& footprint = pads.footprints[static_cast<std::size_t>(f)];
      const detail::Bounds pad_bounds = detail::Bounds::of(footprint);
      detail::GeometryPtr pad;  // built only when some object is near enough to matter
      if (!optimised) {
        for (const std::size_t j : by_gap[row]) {
          const detail::ObjectShape& s = shapes.shapes[j];
          // The pad lies within `reach` of object `row`, so it is at least gap - reach from j.
          if (shapes.gap[row][j] - reach >= best.score) break;
          if (!(s.top_height > bottom_z)) continue;  // below the fingers: cannot be hit
          if (detail::Bounds::gap(pad_bounds, s.bounds) >= best.score) continue;
          if (!pad) pad = detail::pad_geometry(geos, footprint);
          const double d = pad_distance.signed_distance(pad.get(), footprint, g.yaw_rad, j);
          if (d < best.score) best = PadInterference{d, s.id};
        }
        continue;
      }
      // Optimised: the same objects, but overlaps are tested only where the envelopes meet,
      // and the outside distance is the smallest GEOS distance to the objects' boundary
      // chunks, visited nearest envelope first across all objects, stopping at the first
      // envelope gap that cannot beat the best score. The envelopes are taken in the grasp
      // frame (x along the closing direction), where the pad is exactly its envelope, so the
      // gaps are tight lower bounds (rotation keeps distances).
      const GraspFrameBounds& frame = grasp_frame_bounds(g.yaw_rad);
      const detail::Bounds pad_local = to_grasp_frame(footprint, frame.c, frame.s);
      chunk_queue.clear();
      for (const std::size_t j : by_gap[row]) {
        const detail::ObjectShape& s = shapes.shapes[j];
        if (shapes.gap[row][j] - reach >= best.score) break;
        if (!(s.top_height > bottom_z)) continue;
        const double box_gap = std::max(detail::Bounds::gap(pad_bounds, s.bounds),
                                        detail::Bounds::gap(pad_local, frame.objects[j]));
        if (box_gap >= best.score) continue;
        if (box_gap == 0) {
          if (!pad) pad = detail::pad_geometry(geos, footprint);
          if (geos.intersects(s.prepared.get(), pad.get())) {
            const double d = pad_distance.signed_distance(pad.get(), footprint, g.yaw_rad, j);
            if (d < best.score) best = PadInterference{d, s.id};
            continue;
          }
        }
        for (std::size_t c = 0; c < s.chunks.size(); ++c) {
          const double chunk_gap = detail::Bounds::gap(pad_local, frame.chunks[j][c]);
          if (chunk_gap < best.score) chunk_queue.push_back({chunk_gap, j, c});
        }
      }
      if (chunk_queue.empty()) continue;
      std::sort(chunk_queue.begin(), chunk_queue.end(),
                [](const ChunkCandidate& l, const ChunkCandidate& r) { return l.gap < r.gap; });
      detail::GeometryPtr outline = detail::pad_outline(geos, footprint);
      for (const ChunkCandidate& q : chunk_queue) {
        if (q.gap >= best.score) break;
        const double d = geos.distance(outline.get(), shapes.shapes[q.object].chunks[q.chunk].line.get());
        if (d < best.score) best = PadInterference{d, shapes.shapes[q.object].id};
      }
    }
    g.interference_score = best.score;
    score_sum[row] += best.score;
    ++score_count[row];
  }

  ObjectRanking ranking;
  ranking.object_ids.reserve(n);
  for (const auto& o : scene.objects) ranking.object_ids.push_back(o.id);
  // (i, j) = 1 when j is within the interference distance of i (GEOS polygon distance, the
  // exact equivalent of testing j against i's round offset) and rises above the bottom of
  // the fingers at i's grasp height. Not symmetric in general: the height test uses i's
  // grasp height (docs/results.md).
  ranking.interference.assign(n, std::vector<int>(n, 0));
  for (std::size_t i = 0; i < n; ++i) {
    ranking.interference[i][i] = 1;
    for (std::size_t j = 0; j < n; ++j)
      if (i != j && shapes.shapes[j].top_height > grasp_height[i] &&
          shapes.gap[i][j] <= gripper.interference_distance &&
          geos.distance_within(shapes.shapes[i].prepared.get(), shapes.shapes[j].polygon.get(),
                               gripper.interference_distance))
        ranking.interference[i][j] = 1;
  }
  ranking.global_scores.assign(n, kNaN);
  for (std::size_t i = 0; i < n; ++i) {
    if (score_count[i] == 0) continue;
    const int row_sum = std::accumulate(ranking.interference[i].begin(), ranking.interference[i].end(), 0);
    ranking.global_scores[i] = score_sum[i] / score_count[i] * row_sum;
  }
  std::vector<std::size_t> rows(n);
  std::iota(rows.begin(), rows.end(), 0);
  std::stable_sort(rows.begin(), rows.end(), [&](std::size_t a, std::size_t b) {
    const double sa = ranking.global_scores[a], sb = ranking.global_scores[b];
    if (std::isnan(sa) || std::isnan(sb)) return !std::isnan(sa) && std::isnan(sb);
    return sa > sb;
  });
  for (std::size_t r : rows) ranking.order.push_back(scene.objects[r].id);
  return ranking;
}

}  // namespace

ObjectRanking rank_by_interference(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                   const InterferenceOptions& options) {
  return rank(scene, hypotheses, options, true);
}

namespace detail {
ObjectRanking rank_by_interference_reference(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                             const InterferenceOptions& options) {
  return rank(scene, hypotheses, options, false);
}
}  // namespace detail

}  // namespace pilegrasp::grasping
