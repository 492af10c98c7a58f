// §4.3 / Fig. 4: interference matrix, hypothesis interference scores and global scores.
#include "geos_util.hpp"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/squared_distance_2.h>

#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/grasping/reference.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <string>

namespace pilegrasp::grasping {

double object_distance(const DetectedObject& a, const DetectedObject& b) {
  detail::Geos geos;
  const detail::ObjectShape sa = detail::make_object_shape(geos, a);
  const detail::ObjectShape sb = detail::make_object_shape(geos, b);
  return geos.distance(sa.prepared.get(), sb.polygon.get());
}

namespace {

// Plain double arithmetic: the distances are only asked between a pad and an object GEOS says
// are apart (no crossing decision near degeneracy), and the kernel needs no -frounding-math.
using Kernel = CGAL::Simple_cartesian<double>;

/// Slack on every envelope lower bound before it prunes an exact query: the grasp-frame
/// envelopes are rotated coordinates (a few ulps of 0.5 m off), the exact distances are taken
/// in the table frame; 1e-12 m is ~1e4 times that rounding, so no pair that could attain the
/// minimum is ever skipped.
constexpr double kBoundSlack = 1e-12;

/// An object's boundary segments (CGAL, table frame) in chunk order: chunk c owns segments
/// [first[c], first[c + 1]).
struct ObjectSegments {
  std::vector<Kernel::Segment_2> segments;
  std::vector<std::size_t> first;
  /// The (valid) boundary's rings, open (CGAL's point-in-polygon wants no closing duplicate).
  std::vector<std::vector<Kernel::Point_2>> rings;
};

ObjectSegments object_segments(const detail::ObjectShape& shape) {
  ObjectSegments out;
  for (const auto& chunk : shape.chunks) {
    out.first.push_back(out.segments.size());
    for (std::size_t k = 0; k + 1 < chunk.vertices.size(); ++k)
      out.segments.emplace_back(Kernel::Point_2(chunk.vertices[k].x(), chunk.vertices[k].y()),
                                Kernel::Point_2(chunk.vertices[k + 1].x(), chunk.vertices[k + 1].y()));
  }
  out.first.push_back(out.segments.size());
  for (const auto& ring : shape.rings) {
    auto& r = out.rings.emplace_back();
    for (std::size_t k = 0; k + 1 < ring.size(); ++k) r.emplace_back(ring[k].x(), ring[k].y());
  }
  return out;
}

/// Inside or on the boundary of the object (a valid (multi)polygon: its rings do not cross, so
/// a point is in its material when it lies inside an odd number of rings).
bool in_material(const ObjectSegments& object, const Kernel::Point_2& p) {
  bool inside = false;
  for (const auto& ring : object.rings) {
    if (ring.size() < 3) continue;
    const CGAL::Bounded_side side = CGAL::bounded_side_2(ring.begin(), ring.end(), p, Kernel());
    if (side == CGAL::ON_BOUNDARY) return true;
    if (side == CGAL::ON_BOUNDED_SIDE) inside = !inside;
  }
  return inside;
}

/// Envelopes in one grasp direction's frame (x along the closing direction), where a pad is
/// exactly its envelope, so envelope gaps are tight lower bounds (rotation keeps distances).
struct GraspFrame {
  double c = 1, s = 0;
  std::vector<detail::Bounds> objects;                ///< [object]
  std::vector<std::vector<detail::Bounds>> chunks;    ///< [object][chunk]
  std::vector<std::vector<detail::Bounds>> segments;  ///< [object][segment], ObjectSegments order
  std::vector<std::vector<Eigen::Vector2d>> starts;   ///< [object][segment]: its first vertex, grasp frame
  std::vector<std::vector<detail::Bounds>> groups;    ///< [object][group]: envelope of kGroupChunks consecutive chunks
  [[nodiscard]] Eigen::Vector2d local(const Eigen::Vector2d& p) const {
    return {p.x() * c + p.y() * s, -p.x() * s + p.y() * c};
  }
};

/// Chunks per group: a second envelope level, so that the search skips far runs of an object's
/// boundary with one gap instead of one per chunk.
constexpr std::size_t kGroupChunks = 4;

GraspFrame make_grasp_frame(const detail::SceneShapes& shapes, double yaw) {
  GraspFrame f;
  f.c = std::cos(yaw);
  f.s = std::sin(yaw);
  f.objects.reserve(shapes.shapes.size());
  f.chunks.reserve(shapes.shapes.size());
  f.segments.reserve(shapes.shapes.size());
  f.starts.reserve(shapes.shapes.size());
  for (const auto& shape : shapes.shapes) {
    detail::Bounds all{INFINITY, INFINITY, -INFINITY, -INFINITY};
    auto& chunk_bounds = f.chunks.emplace_back();
    auto& segment_bounds = f.segments.emplace_back();
    auto& starts = f.starts.emplace_back();
    chunk_bounds.reserve(shape.chunks.size());
    segment_bounds.reserve(detail::kChunkSegments * shape.chunks.size());
    starts.reserve(detail::kChunkSegments * shape.chunks.size());
    for (const auto& chunk : shape.chunks) {
      detail::Bounds cb{INFINITY, INFINITY, -INFINITY, -INFINITY};
      Eigen::Vector2d prev = f.local(chunk.vertices.front());
      for (std::size_t k = 1; k < chunk.vertices.size(); ++k) {
        const Eigen::Vector2d next = f.local(chunk.vertices[k]);
        const detail::Bounds sb{std::min(prev.x(), next.x()), std::min(prev.y(), next.y()),
                                std::max(prev.x(), next.x()), std::max(prev.y(), next.y())};
        segment_bounds.push_back(sb);
        starts.push_back(prev);
        cb = {std::min(cb.xmin, sb.xmin), std::min(cb.ymin, sb.ymin), std::max(cb.xmax, sb.xmax), std::max(cb.ymax, sb.ymax)};
        prev = next;
      }
      chunk_bounds.push_back(cb);
      all = {std::min(all.xmin, cb.xmin), std::min(all.ymin, cb.ymin), std::max(all.xmax, cb.xmax), std::max(all.ymax, cb.ymax)};
    }
    f.objects.push_back(all);
    auto& groups = f.groups.emplace_back();
    for (std::size_t c = 0; c < chunk_bounds.size(); c += kGroupChunks) {
      detail::Bounds gb{INFINITY, INFINITY, -INFINITY, -INFINITY};
      for (std::size_t e = c; e < std::min(chunk_bounds.size(), c + kGroupChunks); ++e) {
        const detail::Bounds& cb = chunk_bounds[e];
        gb = {std::min(gb.xmin, cb.xmin), std::min(gb.ymin, cb.ymin), std::max(gb.xmax, cb.xmax), std::max(gb.ymax, cb.ymax)};
      }
      groups.push_back(gb);
    }
  }
  return f;
}

/// One pad prepared for the search: its sides as CGAL segments (table frame, in the order of
/// GEOS's closed outline) and the envelopes of pad and sides in the grasp frame.
struct PadQuery {
  std::array<Kernel::Segment_2, 4> sides;
  detail::Bounds local;
  std::array<detail::Bounds, 4> side_local;
  std::array<Eigen::Vector2d, 4> corners_local;
  /// The sides facing -x, +x, -y, +y in the grasp frame (indices into `sides`).
  std::size_t left = 0, right = 0, bottom = 0, top = 0;
};

PadQuery make_pad_query(const std::array<Eigen::Vector2d, 4>& corners, const GraspFrame& frame) {
  PadQuery q;
  std::array<Eigen::Vector2d, 4> local;
  for (std::size_t k = 0; k < 4; ++k) local[k] = frame.local(corners[k]);
  q.local = detail::Bounds::of(local);
  q.corners_local = local;
  for (std::size_t k = 0; k < 4; ++k) {
    const std::size_t l = (k + 1) % 4;
    q.sides[k] = Kernel::Segment_2(Kernel::Point_2(corners[k].x(), corners[k].y()), Kernel::Point_2(corners[l].x(), corners[l].y()));
    q.side_local[k] = {std::min(local[k].x(), local[l].x()), std::min(local[k].y(), local[l].y()),
                       std::max(local[k].x(), local[l].x()), std::max(local[k].y(), local[l].y())};
  }
  const auto mid_x = [&](std::size_t k) { return q.side_local[k].xmin + q.side_local[k].xmax; };
  const auto mid_y = [&](std::size_t k) { return q.side_local[k].ymin + q.side_local[k].ymax; };
  for (std::size_t k = 1; k < 4; ++k) {
    if (mid_x(k) < mid_x(q.left)) q.left = k;
    if (mid_x(k) > mid_x(q.right)) q.right = k;
    if (mid_y(k) < mid_y(q.bottom)) q.bottom = k;
    if (mid_y(k) > mid_y(q.top)) q.top = k;
  }
  return q;
}

/// Squared envelope gap (Bounds::gap without its square root: the hot loop compares squares).
[[gnu::always_inline]] inline double gap2(const detail::Bounds& a, const detail::Bounds& b) {
  const double dx = std::max(0.0, std::max(a.xmin - b.xmax, b.xmin - a.xmax));
  const double dy = std::max(0.0, std::max(a.ymin - b.ymax, b.ymin - a.ymax));
  return dx * dx + dy * dy;
}

/// The best score of a pad so far and the squared envelope gap from which a query cannot
/// beat it (gap >= best + kBoundSlack).
struct Best {
  double value = 0, prune2 = 0;
  bool prunes_all = false;
  /// The boundary segment that gave `value`, when one did.
  std::size_t object = SIZE_MAX, segment = 0;
  explicit Best(double v) { set(v); }
  void set(double v) {
    value = v;
    const double t = v + kBoundSlack;
    prunes_all = !(t > 0);
    prune2 = t * t;
  }
  void lower(double d, std::size_t j, std::size_t k) {
    if (d < value) {
      set(d);
      object = j;
      segment = k;
    }
  }
  [[nodiscard]] bool pruned(double squared_gap) const { return prunes_all || squared_gap >= prune2; }
};

/// Lowers `best` to the distance between the pad and boundary segment `k` of an object it does
/// not overlap, when that is smaller: CGAL segment-segment distances to the pad's sides, in
/// increasing order of their grasp-frame envelope gap, while a gap could still beat `best`.
void visit_segment(const PadQuery& pad, const ObjectSegments& object, const detail::Bounds& segment_local,
                   std::size_t j, std::size_t k, Best& best) {
  // A segment wholly beyond one side of the pad (in the grasp frame, where the pad is its
  // envelope) is nearest to that side: for a point beyond x = xmax the nearest pad point is
  // (xmax, clamped y), on the +x side; likewise for the others.
  const detail::Bounds& box = pad.local;
  std::size_t only = 4;
  if (segment_local.xmin > box.xmax) only = pad.right;
  else if (segment_local.xmax < box.xmin) only = pad.left;
  else if (segment_local.ymin > box.ymax) only = pad.top;
  else if (segment_local.ymax < box.ymin) only = pad.bottom;
  if (only < 4) {
    if (!best.pruned(gap2(pad.side_local[only], segment_local)))
      best.lower(std::sqrt(CGAL::squared_distance(pad.sides[only], object.segments[k])), j, k);
    return;
  }
  std::array<double, 4> gaps;
  for (std::size_t side = 0; side < 4; ++side) gaps[side] = gap2(pad.side_local[side], segment_local);
  // Nearest side first (selection over four; a sort of pairs cost more than the distances).
  for (int visited = 0; visited < 4; ++visited) {
    std::size_t side = 0;
    for (std::size_t t = 1; t < 4; ++t)
      if (gaps[t] < gaps[side]) side = t;
    if (best.pruned(gaps[side])) break;
    gaps[side] = INFINITY;
    best.lower(std::sqrt(CGAL::squared_distance(pad.sides[side], object.segments[k])), j, k);
  }
}

/// Squared distance from a point to an envelope (0 inside): a lower bound for anything in it.
[[gnu::always_inline]] inline double point_gap2(const Eigen::Vector2d& p, const detail::Bounds& b) {
  const double dx = std::max(0.0, std::max(b.xmin - p.x(), p.x() - b.xmax));
  const double dy = std::max(0.0, std::max(b.ymin - p.y(), p.y() - b.ymax));
  return dx * dx + dy * dy;
}

/// Penetration depth of a pad into object `j`, which GEOS says it overlaps: the quantity
/// PadDistance::signed_distance takes from GEOS's clip (the deepest vertex of pad ∩ object),
/// from the two kinds of vertex that region has besides points on the pad's sides (depth 0):
/// object vertices inside the pad (depth: distance to the pad's sides, in the grasp frame the
/// smallest coordinate margin to the pad's envelope) and pad corners inside the object
/// (depth: CGAL point-segment distance to the nearest boundary segment, envelope-culled).
double penetration_depth(const PadQuery& pad, const std::array<Eigen::Vector2d, 4>& corners, const ObjectSegments& object,
                         const GraspFrame& frame, std::size_t j) {
  const detail::Bounds& box = pad.local;
  const auto& chunk_bounds = frame.chunks[j];
  const auto& segment_bounds = frame.segments[j];
  const auto& starts = frame.starts[j];
  double depth = 0.0;
  for (std::size_t c = 0; c < chunk_bounds.size(); ++c) {
    if (gap2(box, chunk_bounds[c]) > 0) continue;
    for (std::size_t k = object.first[c]; k < object.first[c + 1]; ++k) {
      const Eigen::Vector2d& v = starts[k];  // every ring vertex starts one segment
      if (v.x() < box.xmin || v.x() > box.xmax || v.y() < box.ymin || v.y() > box.ymax) continue;
      depth = std::max(depth, std::min({v.x() - box.xmin, box.xmax - v.x(), v.y() - box.ymin, box.ymax - v.y()}));
    }
  }
  for (std::size_t corner = 0; corner < 4; ++corner) {
    const Kernel::Point_2 p(corners[corner].x(), corners[corner].y());
    if (!in_material(object, p)) continue;
    const Eigen::Vector2d& local = pad.corners_local[corner];
    double nearest2 = INFINITY;
    for (std::size_t c = 0; c < chunk_bounds.size(); ++c) {
      if (point_gap2(local, chunk_bounds[c]) > nearest2) continue;
      for (std::size_t k = object.first[c]; k < object.first[c + 1]; ++k)
        if (!(point_gap2(local, segment_bounds[k]) > nearest2))
          nearest2 = std::min(nearest2, CGAL::squared_distance(p, object.segments[k]));
    }
    depth = std::max(depth, std::sqrt(nearest2));
  }
  return depth;
}

/// Hypothesis scores, the matrix and the order. `reference`: one GEOS query per candidate pad
/// and object (prepared intersects, then the prepared-boundary distance or the penetration
/// depth), as first written. Otherwise the same minimum, searched nearest envelope first with
/// exact queries only where an envelope could beat the best score so far.
ObjectRanking rank(const Scene& scene, std::vector<GraspHypothesis>& hypotheses, const InterferenceOptions& options,
                   bool reference) {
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
  std::vector<ObjectSegments> segments;
  if (!reference) {
    segments.reserve(n);
    for (const auto& shape : shapes.shapes) segments.push_back(object_segments(shape));
  }
  std::map<double, GraspFrame> frames;  // one per sampled direction, built on first use
  const GraspFrame* frame = nullptr;
  double frame_yaw = kNaN;

  // Hypothesis scores, for every in-stroke hypothesis whatever later filters said: the
  // global score must see colliding grasps too (the paper defines negative scores).
  std::vector<double> score_sum(n, 0.0);
  std::vector<int> score_count(n, 0);
  std::vector<double> grasp_height(n, 0.0);  // table level when an object has no hypothesis
  std::vector<bool> height_known(n, false);
  struct Candidate {
    double gap;  ///< squared envelope gap: a lower bound on the squared distance to the pad
    std::size_t index;
  };
  struct SegmentCandidate {
    double gap;  ///< squared
    std::size_t object, segment;
  };
  struct NearestMemo {
    std::size_t row = SIZE_MAX;
    double yaw = kNaN;
    std::size_t object = SIZE_MAX, segment = 0;
  };
  std::array<NearestMemo, 2> memos;  // per finger
  std::vector<Candidate> near_objects;  // reused: no allocation per pad after the first few
  std::vector<SegmentCandidate> near_segments;
  near_objects.reserve(n);
  std::size_t row = 0;
  for (auto& g : hypotheses) {
    if (row >= n || shapes.shapes[row].id != g.object_id) row = shapes.row(g.object_id, "interference", g.index_in_object);
    if (!height_known[row]) {
      grasp_height[row] = g.approach_height_m;
      height_known[row] = true;
    }
    if (!within_stroke(g, gripper)) {
      g.interference_score = kNaN;
      continue;
    }
    double best = cap;
    const double bottom_z = g.approach_height_m;
    const detail::PadCorners pads = detail::pad_corners(g, gripper);
    if (!reference && !(g.yaw_rad == frame_yaw)) {
      auto it = frames.find(g.yaw_rad);
      if (it == frames.end()) it = frames.emplace(g.yaw_rad, make_grasp_frame(shapes, g.yaw_rad)).first;
      frame = &it->second;
      frame_yaw = g.yaw_rad;
    }
    for (const auto& corners : pads) {
      const detail::Bounds pad_bounds = detail::Bounds::of(corners);
      detail::GeometryPtr pad;  // built only when some object is near enough to matter
      if (reference) {
        for (const std::size_t j : by_gap[row]) {
          const detail::ObjectShape& s = shapes.shapes[j];
          // The pad lies within `reach` of object `row`, so it is at least gap - reach from j.
          // A positive bound rules out an overlap too; otherwise j may still be penetrated
          // deeper than the best so far (the score is minus the largest penetration).
          const double apart_by = shapes.gap[row][j] - reach;
          if (apart_by > 0 && apart_by >= best) break;
          if (!(s.top_height > bottom_z)) continue;  // below the fingers: cannot be hit
          const double box_gap = detail::Bounds::gap(pad_bounds, s.bounds);
          if (box_gap > 0 && box_gap >= best) continue;
          if (!pad) pad = detail::pad_geometry(geos, corners);
          best = std::min(best, pad_distance.signed_distance(pad.get(), corners, g.yaw_rad, j));
        }
        continue;
      }
      // Candidate objects by their envelope gap (the larger of the table-frame and the
      // grasp-frame one), nearest first, so that the first exact distances make `best` small
      // and the envelopes of the others rule them out. Gaps are compared squared.
      Best pad_best(best);
      const PadQuery query = make_pad_query(corners, *frame);
      // The segment nearest to this finger's pad in the previous grasp of the same object and
      // direction (usually the neighbouring line) is usually nearest again: its exact distance
      // bounds the search from the start. Any exact distance to an object above the fingers
      // is a valid bound: the score is the minimum over all of them.
      NearestMemo& memo = memos[&corners == &pads[0] ? 0 : 1];
      const bool seeded = memo.object != SIZE_MAX && memo.row == row && memo.yaw == g.yaw_rad &&
                          shapes.shapes[memo.object].top_height > bottom_z;
      if (seeded)
        visit_segment(query, segments[memo.object], frame->segments[memo.object][memo.segment], memo.object, memo.segment,
                      pad_best);
      near_objects.clear();
      for (const std::size_t j : by_gap[row]) {
        const detail::ObjectShape& s = shapes.shapes[j];
        const double apart_by = shapes.gap[row][j] - reach - kBoundSlack;
        if (apart_by > 0 && apart_by >= pad_best.value) break;
        if (!(s.top_height > bottom_z)) continue;
        const double table_gap2 = gap2(pad_bounds, s.bounds);
        const double grasp_gap2 = gap2(query.local, frame->objects[j]);
        const double larger = std::max(table_gap2, grasp_gap2);
        // A positive table-frame gap is exact (envelopes from the same coordinates), so only
        // table_gap == 0 can mean an overlap; a grasp-frame gap within the slack may be rounding.
        const bool may_overlap = !(table_gap2 > 0 || grasp_gap2 > kBoundSlack * kBoundSlack);
        // A possible overlap is never pruned: it may be deeper than the best so far.
        if (!may_overlap && pad_best.pruned(larger)) continue;
        near_objects.push_back({may_overlap ? 0.0 : larger, j});
      }
      // Overlaps first: the pad's score is minus its largest penetration over every object it
      // overlaps (no distance and no envelope gap beats a penetration). With `best` <= 0
      // already (the other pad overlaps) only a deeper overlap can lower it.
      bool overlapping = false;
      for (const Candidate& o : near_objects) {
        if (o.gap != 0) continue;
        if (!pad) pad = detail::pad_geometry(geos, corners);
        if (geos.intersects(shapes.shapes[o.index].prepared.get(), pad.get())) {
          best = std::min(best, -penetration_depth(query, corners, segments[o.index], *frame, o.index));
          overlapping = true;
        }
      }
      if (overlapping || !(best > 0)) continue;
      if (near_objects.empty()) {
        best = pad_best.value;
        continue;
      }
      std::sort(near_objects.begin(), near_objects.end(), [](const Candidate& a, const Candidate& b) {
        return a.gap < b.gap || (a.gap == b.gap && a.index < b.index);
      });
      // Apart: the nearest boundary segment. A first exact distance, to the nearest segment of
      // the nearest chunk of the nearest object, makes `best` small; then every other segment
      // whose envelope could still beat it is collected and visited nearest envelope first.
      std::size_t seed_object = memo.object, seed_segment = memo.segment;
      if (!seeded) {
        seed_object = near_objects.front().index;
        const auto& chunk_bounds = frame->chunks[seed_object];
        std::size_t nearest_chunk = 0;
        double nearest = INFINITY;
        for (std::size_t c = 0; c < chunk_bounds.size(); ++c) {
          const double d2 = gap2(query.local, chunk_bounds[c]);
          if (d2 < nearest) nearest = d2, nearest_chunk = c;
        }
        const ObjectSegments& object = segments[seed_object];
        seed_segment = object.first[nearest_chunk];
        nearest = INFINITY;
        for (std::size_t k = object.first[nearest_chunk]; k < object.first[nearest_chunk + 1]; ++k) {
          const double d2 = gap2(query.local, frame->segments[seed_object][k]);
          if (d2 < nearest) nearest = d2, seed_segment = k;
        }
        visit_segment(query, object, frame->segments[seed_object][seed_segment], seed_object, seed_segment, pad_best);
      }
      near_segments.clear();
      for (const Candidate& o : near_objects) {
        if (pad_best.pruned(o.gap)) break;
        const std::size_t j = o.index;
        const auto& chunk_bounds = frame->chunks[j];
        const auto& segment_bounds = frame->segments[j];
        const auto& group_bounds = frame->groups[j];
        const ObjectSegments& object = segments[j];
        for (std::size_t group = 0; group < group_bounds.size(); ++group) {
          if (pad_best.pruned(gap2(query.local, group_bounds[group]))) continue;
          const std::size_t c_end = std::min(chunk_bounds.size(), (group + 1) * kGroupChunks);
          for (std::size_t c = group * kGroupChunks; c < c_end; ++c) {
            if (pad_best.pruned(gap2(query.local, chunk_bounds[c]))) continue;
            for (std::size_t k = object.first[c]; k < object.first[c + 1]; ++k) {
              const double d2 = gap2(query.local, segment_bounds[k]);
              if (!pad_best.pruned(d2) && !(j == seed_object && k == seed_segment)) near_segments.push_back({d2, j, k});
            }
          }
        }
      }
      std::sort(near_segments.begin(), near_segments.end(),
                [](const SegmentCandidate& a, const SegmentCandidate& b) { return a.gap < b.gap; });
      for (const SegmentCandidate& q : near_segments) {
        if (pad_best.pruned(q.gap)) break;
        visit_segment(query, segments[q.object], frame->segments[q.object][q.segment], q.object, q.segment, pad_best);
      }
      best = pad_best.value;
      if (pad_best.object != SIZE_MAX) memo = {row, g.yaw_rad, pad_best.object, pad_best.segment};
    }
    g.interference_score = best;
    score_sum[row] += best;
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
  return rank(scene, hypotheses, options, false);
}

namespace detail {
ObjectRanking rank_by_interference_reference(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                             const InterferenceOptions& options) {
  return rank(scene, hypotheses, options, true);
}
}  // namespace detail

}  // namespace pilegrasp::grasping
