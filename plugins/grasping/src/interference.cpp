// §4.3 / Fig. 4: interference matrix, hypothesis interference scores and global scores.
#include "parallel.hpp"
#include "scene_geometry.hpp"

#include <CGAL/squared_distance_2.h>
#include <tbb/enumerable_thread_specific.h>

#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/grasping/reference.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>

namespace pilegrasp::grasping {

double object_distance(const DetectedObject& a, const DetectedObject& b) {
  detail::Geos geos;
  const detail::ObjectShape sa = detail::make_object_shape(geos, a);
  const detail::ObjectShape sb = detail::make_object_shape(geos, b);
  return geos.distance(sa.prepared.get(), sb.polygon.get());
}

namespace {

using detail::gap2;
using detail::GraspFrame;
using detail::Kernel;
using detail::kBoundSlack;
using detail::kGroupChunks;
using detail::ObjectSegments;
using detail::point_gap2;
using detail::ShapeFrame;

/// One pad prepared for the search: its sides as CGAL segments (table frame, in the order of
/// GEOS's closed outline) and the envelopes of pad and sides in the grasp frame.
struct PadQuery {
  std::array<Kernel::Segment_2, 4> sides;
  detail::Bounds local;
  std::array<detail::Bounds, 4> side_local;
  std::array<Eigen::Vector2d, 4> corners_local;
  /// The sides facing -x, +x, -y, +y in the grasp frame (indices into `sides`): pad_corners lists
  /// both pads' corners counter-clockwise from the pad's (-x, -y) corner in the grasp frame, whose
  /// x is the closing direction, so side 0 faces -y, 1 faces +x, 2 faces +y and 3 faces -x.
  static constexpr std::size_t left = 3, right = 1, bottom = 0, top = 2;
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
    q.side_local[k] = detail::segment_bounds(local[k], local[l]);
  }
  return q;
}

/// The best score of a pad so far and the squared envelope gap from which a query cannot
/// beat it (gap >= best + kBoundSlack).
struct Best {
  double value = 0, prune2 = 0;
  /// The boundary segment that gave `value`, when one did.
  std::size_t object = SIZE_MAX, segment = 0;
  explicit Best(double v) { set(v); }
  void set(double v) {
    value = v;
    const double t = v + kBoundSlack;
    // With t <= 0 (or NaN) every gap prunes: squared gaps are >= 0 (gap2 and point_gap2 never
    // give NaN), so a threshold of 0 says so without a second branch per test.
    prune2 = t > 0 ? t * t : 0.0;
  }
  void lower(double d, std::size_t j, std::size_t k) {
    if (d < value) {
      set(d);
      object = j;
      segment = k;
    }
  }
  [[nodiscard]] bool pruned(double squared_gap) const { return squared_gap >= prune2; }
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

/// Penetration depth of a pad into object `j`, which GEOS says it overlaps: the quantity
/// PadDistance::signed_distance takes from GEOS's clip (the deepest vertex of pad ∩ object),
/// from the two kinds of vertex that region has besides points on the pad's sides (depth 0):
/// object vertices inside the pad (depth: distance to the pad's sides, in the grasp frame the
/// smallest coordinate margin to the pad's envelope) and pad corners inside the object
/// (depth: CGAL point-segment distance to the nearest boundary segment, envelope-culled).
/// Exact when the depth exceeds `floor`; otherwise some value <= floor (a caller that already
/// has a penetration of `floor` needs no more).
/// The chunks [begin, end) of a group.
std::pair<std::size_t, std::size_t> chunks_of(const ShapeFrame& shape, std::size_t group) {
  return {group * kGroupChunks, std::min(shape.chunks.size(), (group + 1) * kGroupChunks)};
}

/// The first kind: object vertices inside the pad's grasp-frame box.
struct VertexDepth {
  double depth = 0.0;
  bool inside = false;         ///< some vertex lies in the pad's box
  bool deep_inside = false;    ///< some vertex lies deeper than kBoundSlack in it: pad and object overlap
  /// [corner]: squared grasp-frame distance from the pad corner to the nearest of those vertices
  /// (infinite without one): each vertex starts a boundary segment, so the corner is at most
  /// this far from the boundary (up to rounding), which bounds its search in penetration_depth.
  std::array<double, 4> corner_vertex2{INFINITY, INFINITY, INFINITY, INFINITY};
};

VertexDepth vertex_depth(const PadQuery& pad, const ShapeFrame& shape, const ObjectSegments& object) {
  const detail::Bounds& box = pad.local;
  VertexDepth out;
  for (std::size_t group = 0; group < shape.groups.size(); ++group) {
    if (gap2(box, shape.groups[group]) > 0) continue;
    const auto [c_begin, c_end] = chunks_of(shape, group);
    for (std::size_t c = c_begin; c < c_end; ++c) {
      if (gap2(box, shape.chunks[c]) > 0) continue;
      for (std::size_t k = object.first[c]; k < object.first[c + 1]; ++k) {
        const Eigen::Vector2d& v = shape.starts[k];  // every ring vertex starts one segment
        // (One branch, not four: whether a vertex lies in the pad is not predictable.)
        if (!detail::in_box(v, box)) continue;
        out.inside = true;
        const double margin = std::min({v.x() - box.xmin, box.xmax - v.x(), v.y() - box.ymin, box.ymax - v.y()});
        out.deep_inside = out.deep_inside || margin > kBoundSlack;
        out.depth = std::max(out.depth, margin);
        for (std::size_t corner = 0; corner < 4; ++corner)
          out.corner_vertex2[corner] = std::min(out.corner_vertex2[corner], (v - pad.corners_local[corner]).squaredNorm());
      }
    }
  }
  return out;
}

/// An upper bound on the penetration depth of the pad into an object whose grasp-frame envelope
/// is `envelope`, without looking at its boundary: an object vertex in the pad is at most half
/// the pad's smaller side from the pad's sides, and a pad corner in the object is no farther from
/// its boundary than from the envelope's sides (the boundary lies inside the envelope and the
/// corner's way out of it crosses the boundary); 1e-9 m above that for rounding.
double penetration_bound(const PadQuery& pad, const detail::Bounds& envelope) {
  const detail::Bounds& box = pad.local;
  double bound = 0.5 * std::min(box.xmax - box.xmin, box.ymax - box.ymin);
  for (const Eigen::Vector2d& c : pad.corners_local)
    bound = std::max(bound, std::min({c.x() - envelope.xmin, envelope.xmax - c.x(), c.y() - envelope.ymin, envelope.ymax - c.y()}));
  return bound + 1e-9;
}

/// The whole depth, from the vertices' part (vertex_depth of the same pad and object).
double penetration_depth(const PadQuery& pad, const std::array<Eigen::Vector2d, 4>& corners, const ObjectSegments& object,
                         const ShapeFrame& shape, double floor, const VertexDepth& vertices,
                         const std::array<std::int8_t, 4>& corner_in_material) {
  double depth = vertices.depth;
  const bool vertex_inside = vertices.inside;
  const auto corner_inside = [&](std::size_t corner) {
    return corner_in_material[corner] >= 0 ? corner_in_material[corner] == 1
                                           : in_material(object, Kernel::Point_2(corners[corner].x(), corners[corner].y()));
  };
  // The pad meets the object's material; with a corner outside it or a boundary vertex inside
  // it, the boundary passes through the pad, so no corner is farther from it than the pad's
  // diagonal: a first bound on each corner's search (with a margin for rounding). With a vertex
  // inside, that holds whatever the corners are, so a corner's side is asked only when its
  // search could raise the depth (below); otherwise every corner's side is needed for the bound.
  std::array<std::int8_t, 4> inside{-1, -1, -1, -1};  // -1: not asked yet
  int n_inside = 0;
  if (!vertex_inside)
    for (std::size_t corner = 0; corner < 4; ++corner) n_inside += inside[corner] = corner_inside(corner) ? 1 : 0;
  const double diagonal2 = (corners[0] - corners[2]).squaredNorm() * (1 + 1e-9) + kBoundSlack;
  const double bound2 = n_inside < 4 || vertex_inside ? diagonal2 : INFINITY;
  for (std::size_t corner = 0; corner < 4; ++corner) {
    if (inside[corner] == 0) continue;
    // A corner nearer the boundary than the depth found so far (or than `floor`, the caller's
    // known penetration) cannot raise the maximum: its search stops there, and a vertex of the
    // boundary that near it (the same margin for rounding) skips the search.
    const double known = std::max(depth, floor);
    const double known2 = known * known;
    const double vertex_bound2 = vertices.corner_vertex2[corner] * (1 + 1e-9) + kBoundSlack;
    if (!(vertex_bound2 > known2)) continue;
    if (inside[corner] < 0 && !corner_inside(corner)) continue;
    const Kernel::Point_2 p(corners[corner].x(), corners[corner].y());
    const Eigen::Vector2d& local = pad.corners_local[corner];
    double nearest2 = std::min(bound2, vertex_bound2);
    // The chunk whose envelope is nearest first: its segments usually hold the nearest one, and
    // the bound they give prunes the other chunks (in index order they came as they lay).
    std::size_t first_chunk = 0;
    double first_gap2 = INFINITY;
    for (std::size_t c = 0; c < shape.chunks.size(); ++c) {
      const double g2 = point_gap2(local, shape.chunks[c]);
      if (g2 < first_gap2) first_gap2 = g2, first_chunk = c;
    }
    const auto visit_chunk = [&](std::size_t c) {
      for (std::size_t k = object.first[c]; k < object.first[c + 1]; ++k)
        if (!(point_gap2(local, shape.segments[k]) > nearest2))
          nearest2 = std::min(nearest2, CGAL::squared_distance(p, object.segments[k]));
    };
    if (nearest2 > known2 && !(first_gap2 > nearest2)) visit_chunk(first_chunk);
    for (std::size_t group = 0; group < shape.groups.size() && nearest2 > known2; ++group) {
      if (point_gap2(local, shape.groups[group]) > nearest2) continue;
      const auto [c_begin, c_end] = chunks_of(shape, group);
      for (std::size_t c = c_begin; c < c_end && nearest2 > known2; ++c)
        if (c != first_chunk && !(point_gap2(local, shape.chunks[c]) > nearest2)) visit_chunk(c);
    }
    if (nearest2 > known2) depth = std::max(depth, std::sqrt(nearest2));
  }
  return depth;
}

struct Candidate {
  double gap;  ///< squared envelope gap: a lower bound on the squared distance to the pad
  std::size_t index;
};
struct SegmentCandidate {
  double gap;  ///< squared
  std::size_t object, segment;
};
struct Neighbour {
  double apart_by;  ///< lower bound on the distance from any pad of the run's grasps
  double top_height;
  detail::Bounds table, grasp;  ///< envelopes in the table frame and the run's grasp frame
  std::size_t index;
};
/// A run's working lists, kept per thread: their capacity carries over from one run to the
/// next (three allocations per run were 1 % of the ranking). Runs do not nest.
struct RunScratch {
  std::vector<Candidate> near_objects;
  std::vector<SegmentCandidate> near_segments;
  std::vector<Neighbour> neighbours;
};
/// (A function, not a thread_local at the use: each access to a plugin's thread_local costs a
/// __tls_get_addr call.)
[[gnu::noinline]] RunScratch& run_scratch() {
  thread_local RunScratch scratch;
  return scratch;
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
  // The frame's geometry, shared with the finger-collision filter; the reference builds its own.
  const std::shared_ptr<detail::SceneGeometry> geometry =
      reference ? std::make_shared<detail::SceneGeometry>(scene) : detail::scene_geometry(scene);
  const detail::Geos& geos = geometry->geos();
  const detail::SceneShapes& shapes = geometry->shapes();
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
  const std::vector<ObjectSegments>& segments = geometry->segments();

  // Each hypothesis's object row (an unknown object id is reported for the first hypothesis that
  // has it), and in the same parallel pass, block by block: where the runs of one object and
  // direction begin (detail::same_run), and where the block's object changes, whose first
  // hypothesis gives each object's grasp height (table level when it has none). (A serial pass
  // over the hypotheses for these cost 0.07 ms, most of it reading lines the other core wrote.)
  struct BlockStarts {
    std::vector<std::size_t> runs;  ///< hypotheses that begin a run
    std::vector<std::pair<std::size_t, std::size_t>> objects;  ///< (row, h) where the row changes
  };
  std::vector<BlockStarts> block_starts((hypotheses.size() + detail::kHypothesisBlock - 1) / detail::kHypothesisBlock);
  const std::vector<std::size_t> rows = detail::object_rows(
      shapes, hypotheses, "interference", [](const GraspHypothesis&) { return false; },
      [&](std::size_t b, std::size_t h, std::size_t row) {
        BlockStarts& starts = block_starts[b];
        if (h == 0 || !detail::same_run(hypotheses[h], hypotheses[h - 1])) starts.runs.push_back(h);
        if (starts.objects.empty() || starts.objects.back().first != row) starts.objects.emplace_back(row, h);
      });
  // Run r is [runs[r], runs[r + 1]), with hypotheses.size() appended.
  std::vector<double> grasp_height(n, 0.0);
  std::vector<bool> height_known(n, false);
  std::vector<std::size_t> runs;
  for (const BlockStarts& starts : block_starts) {
    runs.insert(runs.end(), starts.runs.begin(), starts.runs.end());
    for (const auto& [row, h] : starts.objects) {
      if (height_known[row]) continue;
      grasp_height[row] = hypotheses[h].approach_height_m;
      height_known[row] = true;
    }
  }
  runs.push_back(hypotheses.size());
  // Blocks of work: runs of one object and direction (`runs`, above). A run's warm
  // start (the memo) starts afresh, so each score depends on its run only, whatever thread
  // computes it. Each thread builds its own copy of a direction's grasp frame when it first needs
  // it: a frame is the same bits whoever builds it, and one built by another thread is read from
  // that core's cache (built once in a parallel pass before the runs, on 2 cores the frames cost
  // 1.4 times their one-thread time and the runs' first reads of them another 90 us; the copies
  // took the stage 1.89-1.92 -> 1.77 ms). The price: each thread that scores runs builds the
  // frames of their directions (all of them, as a thread's runs span objects), about 1 M
  // instructions per thread for an 11-object pile, which a machine with many cores pays on each.
  std::vector<double> directions;              // distinct yaws, in order of first appearance
  std::vector<std::size_t> run_direction;      // [run]: index into directions
  if (!reference) {
    for (std::size_t r = 0; r + 1 < runs.size(); ++r) {
      const double yaw = hypotheses[runs[r]].yaw_rad;
      const auto known = std::find(directions.begin(), directions.end(), yaw);  // (bit for bit, as same_run)
      run_direction.push_back(static_cast<std::size_t>(known - directions.begin()));
      if (known == directions.end()) directions.push_back(yaw);
    }
  }
  tbb::enumerable_thread_specific<std::vector<std::optional<GraspFrame>>> thread_frames;

  struct NearestMemo {
    std::size_t row = SIZE_MAX;
    double yaw = kNaN;
    std::size_t object = SIZE_MAX, segment = 0;
  };
  // A pad already scored in this run: pairs of one line that share a hit (a line crossing the
  // contour four times gives three pairs) put the same pad at the same place. Its search from the
  // bound `before` ended at `after` = min(before, s), s its own score; from any bound b <= before,
  // min(b, s) = min(b, after), so the search is not repeated.
  // (Field by field, so that the search compares two pads per SSE2 instruction.)
  constexpr std::size_t kScoredPads = 8;  // per finger: one line's pairs are consecutive
  struct ScoredPads {
    /// The contacts' positions (with the run's direction, the pads' corners); NaN: no pad.
    alignas(16) std::array<double, kScoredPads> x, y;
    alignas(16) std::array<double, kScoredPads> before, after;
    std::size_t next = 0;
    ScoredPads() {
      x.fill(kNaN);
      y.fill(kNaN);
      before.fill(0);
      after.fill(0);
    }
    /// The first pad (in slot order) at (cx, cy) whose `before` is >= bound, kScoredPads when none.
    [[nodiscard]] std::size_t find(double cx, double cy, double bound) const {
#if defined(__SSE2__)
      const __m128d vx = _mm_set1_pd(cx), vy = _mm_set1_pd(cy), vb = _mm_set1_pd(bound);
      for (std::size_t i = 0; i < kScoredPads; i += 2) {
        const __m128d hit = _mm_and_pd(_mm_and_pd(_mm_cmpeq_pd(_mm_load_pd(&x[i]), vx), _mm_cmpeq_pd(_mm_load_pd(&y[i]), vy)),
                                       _mm_cmple_pd(vb, _mm_load_pd(&before[i])));
        const int mask = _mm_movemask_pd(hit);
        if (mask != 0) return i + ((mask & 1) ? 0 : 1);
      }
      return kScoredPads;
#else
      for (std::size_t i = 0; i < kScoredPads; ++i)
        if (x[i] == cx && y[i] == cy && bound <= before[i]) return i;
      return kScoredPads;
#endif
    }
  };
  // Hypothesis scores, for every in-stroke hypothesis whatever later filters said: the
  // global score must see colliding grasps too (the paper defines negative scores). Each is
  // also kept here, with whether it was scored, for the sums below (a pass over 5,000
  // hypotheses' scattered fields cost more than over these).
  std::vector<double> scores(hypotheses.size(), 0.0);
  std::vector<char> scored_in_stroke(hypotheses.size(), 0);
  const auto score_run = [&](std::size_t run) {
    const GraspFrame* frame = nullptr;
    if (!reference) {
      std::vector<std::optional<GraspFrame>>& mine = thread_frames.local();
      if (mine.empty()) mine.resize(directions.size());
      std::optional<GraspFrame>& built = mine[run_direction[run]];
      if (!built) built.emplace(geometry->frame(directions[run_direction[run]]));
      frame = &*built;
    }
    std::array<NearestMemo, 2> memos;  // per finger
    std::array<ScoredPads, 2> scored;  // per finger, the last pads scored
    std::size_t lead = 0;  // the finger scored first
    RunScratch& scratch = run_scratch();
    std::vector<Candidate>& near_objects = scratch.near_objects;
    std::vector<SegmentCandidate>& near_segments = scratch.near_segments;
    near_objects.reserve(n);
    // The run's object's neighbours in by_gap order, with what the per-pad search reads of them
    // side by side (the search visits several per pad).
    std::vector<Neighbour>& neighbours = scratch.neighbours;
    neighbours.clear();
    if (!reference && runs[run] < runs[run + 1]) {
      const std::size_t row = rows[runs[run]];  // one object per run
      // An object no higher than the lowest finger bottom of the run is passed over by every
      // pad of it (score_pad's height test), so it is left out here once.
      double lowest_bottom = INFINITY;
      for (std::size_t h = runs[run]; h < runs[run + 1]; ++h) lowest_bottom = std::min(lowest_bottom, hypotheses[h].approach_height_m);
      neighbours.reserve(by_gap[row].size());
      for (const std::size_t j : by_gap[row])
        if (!(shapes.shapes[j].top_height <= lowest_bottom))
          neighbours.push_back({shapes.gap[row][j] - reach - kBoundSlack, shapes.shapes[j].top_height, shapes.shapes[j].bounds,
                                frame->shapes[j].all, j});
    }
    // One pad's search (the non-reference path): lowers `best` to min(best, the pad's score).
    const auto score_pad = [&](const std::array<Eigen::Vector2d, 4>& corners, const detail::Bounds& pad_bounds,
                               std::size_t finger, const GraspHypothesis& g, std::size_t row, double& best) {
      const double bottom_z = g.approach_height_m;
      // Candidate objects by their envelope gap (the larger of the table-frame and the
      // grasp-frame one), nearest first, so that the first exact distances make `best` small
      // and the envelopes of the others rule them out. Gaps are compared squared.
      Best pad_best(best);
      const PadQuery query = make_pad_query(corners, *frame);
      // The segment nearest to this finger's pad in the previous grasp of the same object and
      // direction (usually the neighbouring line) is usually nearest again: its exact distance
      // bounds the search from the start. Any exact distance to an object above the fingers
      // is a valid bound: the score is the minimum over all of them.
      NearestMemo& memo = memos[finger];
      const bool seeded = memo.object != SIZE_MAX && memo.row == row && memo.yaw == g.yaw_rad &&
                          shapes.shapes[memo.object].top_height > bottom_z;
      if (seeded)
        visit_segment(query, segments[memo.object], frame->shapes[memo.object].segments[memo.segment], memo.object, memo.segment,
                      pad_best);
      near_objects.clear();
      for (const Neighbour& o : neighbours) {
        const std::size_t j = o.index;
        if ((o.apart_by > 0) & (o.apart_by >= pad_best.value)) break;
        if (!(o.top_height > bottom_z)) continue;
        // A positive table-frame gap is exact (envelopes from the same coordinates), so only
        // table_gap == 0 can mean an overlap; a grasp-frame gap within the slack may be rounding.
        // A possible overlap is never pruned: it may be deeper than the best so far. (The
        // grasp-frame gap alone prunes most neighbours: the larger gap prunes whenever it does.)
        const double grasp_gap2 = gap2(query.local, o.grasp);
        const bool grasp_apart = grasp_gap2 > kBoundSlack * kBoundSlack;
        if (grasp_apart & pad_best.pruned(grasp_gap2)) continue;  // (one branch: neither is predictable)
        const double table_gap2 = gap2(pad_bounds, o.table);
        const double larger = std::max(table_gap2, grasp_gap2);
        const bool may_overlap = !(table_gap2 > 0 || grasp_apart);
        if (!may_overlap && pad_best.pruned(larger)) continue;
        near_objects.push_back({may_overlap ? 0.0 : larger, j});
      }
      // Overlaps first: the pad's score is minus its largest penetration over every object it
      // overlaps (no distance and no envelope gap beats a penetration). With `best` <= 0
      // already (the other pad overlaps) only a deeper overlap can lower it.
      bool overlapping = false;
      for (const Candidate& o : near_objects) {
        if (o.gap != 0) continue;
        // With a penetration of -best known (the other pad's, or another object's), an object
        // this pad cannot penetrate deeper leaves the score as it is: no need to look.
        if (best < 0 && penetration_bound(query, frame->shapes[o.index].all) < -best) continue;
        const detail::PadFootprint footprint{&corners, pad_bounds, frame->c, frame->s, query.corners_local, query.local};
        const VertexDepth vertices = vertex_depth(query, frame->shapes[o.index], segments[o.index]);
        std::array<std::int8_t, 4> corner_in_material{-1, -1, -1, -1};  // answers pad_overlaps took
        if (vertices.deep_inside ||
            detail::pad_overlaps(geos, footprint, shapes.shapes[o.index], segments[o.index], &corner_in_material)) {
          best = std::min(best, -penetration_depth(query, corners, segments[o.index], frame->shapes[o.index],
                                                   std::max(0.0, -best), vertices, corner_in_material));
          overlapping = true;
        }
      }
      if (overlapping || !(best > 0)) return;
      if (near_objects.empty()) {
        best = pad_best.value;
        return;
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
        const auto& chunk_bounds = frame->shapes[seed_object].chunks;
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
          const double d2 = gap2(query.local, frame->shapes[seed_object].segments[k]);
          if (d2 < nearest) nearest = d2, seed_segment = k;
        }
        visit_segment(query, object, frame->shapes[seed_object].segments[seed_segment], seed_object, seed_segment, pad_best);
      }
      near_segments.clear();
      for (const Candidate& o : near_objects) {
        if (pad_best.pruned(o.gap)) break;
        const std::size_t j = o.index;
        const auto& chunk_bounds = frame->shapes[j].chunks;
        const auto& segment_bounds = frame->shapes[j].segments;
        const auto& group_bounds = frame->shapes[j].groups;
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
        visit_segment(query, segments[q.object], frame->shapes[q.object].segments[q.segment], q.object, q.segment, pad_best);
      }
      best = pad_best.value;
      if (pad_best.object != SIZE_MAX) memo = {row, g.yaw_rad, pad_best.object, pad_best.segment};
    };
    for (std::size_t h = runs[run]; h < runs[run + 1]; ++h) {
      GraspHypothesis& g = hypotheses[h];
      const std::size_t row = rows[h];
      if (!within_stroke(g, gripper)) {
        g.interference_score = kNaN;
        continue;
      }
      double best = cap;
      const double bottom_z = g.approach_height_m;
      // The run's frame holds cos and sin of its yaw (the reference path has no frame).
      const detail::PadCorners pads =
          reference ? detail::pad_corners(g, gripper) : detail::pad_corners(g, gripper, frame->c, frame->s);
      // The finger that scored lower in the run's previous grasp first: its score then bounds the
      // other's search (the score is the minimum of the two, whatever the order).
      double after_first = best;
      for (std::size_t step = 0; step < 2; ++step) {
        const std::size_t finger = step == 0 ? lead : 1 - lead;
        if (step == 1) after_first = best;
        const auto& corners = pads[finger];
        const detail::Bounds pad_bounds = detail::Bounds::of(corners);
        if (reference) {
          detail::GeometryPtr pad;  // built only when some object is near enough to matter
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
        const Eigen::Vector3d& contact = g.contacts[finger].position;
        ScoredPads& recent = scored[finger];
        if (const std::size_t hit = recent.find(contact.x(), contact.y(), best); hit < kScoredPads) {
          best = std::min(best, recent.after[hit]);
          continue;
        }
        const std::size_t slot = recent.next++ % kScoredPads;
        recent.x[slot] = contact.x();
        recent.y[slot] = contact.y();
        recent.before[slot] = best;
        score_pad(corners, pad_bounds, finger, g, row, best);
        recent.after[slot] = best;
      }
      if (best < after_first) lead = 1 - lead;
      g.interference_score = best;
      scores[h] = best;
      scored_in_stroke[h] = 1;
    }
  };

  // The reference path's GEOS queries share one context and cache: one thread.
  if (reference)
    for (std::size_t r = 0; r + 1 < runs.size(); ++r) score_run(r);
  else
    detail::for_each_block(runs.size() - 1, score_run);

  std::vector<double> score_sum(n, 0.0);
  std::vector<int> score_count(n, 0);
  for (std::size_t h = 0; h < hypotheses.size(); ++h) {
    if (!scored_in_stroke[h]) continue;
    score_sum[rows[h]] += scores[h];
    ++score_count[rows[h]];
  }

  ObjectRanking ranking;
  ranking.object_ids.reserve(n);
  for (const auto& o : scene.objects) ranking.object_ids.push_back(o.id);
  // (i, j) = 1 when j is within the interference distance of i (polygon distance, the exact
  // equivalent of testing j against i's round offset: CGAL boundary-segment distances and
  // point-in-polygon; the reference asks GEOS's prepared distance) and rises above the bottom of
  // the fingers at i's grasp height. Not symmetric in general: the height test uses i's
  // grasp height (docs/results.md).
  ranking.interference.assign(n, std::vector<int>(n, 0));
  for (std::size_t i = 0; i < n; ++i) {
    ranking.interference[i][i] = 1;
    for (std::size_t j = 0; j < n; ++j)
      if (i != j && shapes.shapes[j].top_height > grasp_height[i] &&
          shapes.gap[i][j] <= gripper.interference_distance &&
          (reference ? geos.distance_within(shapes.shapes[i].prepared.get(), shapes.shapes[j].polygon.get(),
                                            gripper.interference_distance)
                     : detail::polygons_within(shapes.shapes[i], segments[i], shapes.shapes[j], segments[j],
                                               gripper.interference_distance)))
        ranking.interference[i][j] = 1;
  }
  ranking.global_scores.assign(n, kNaN);
  for (std::size_t i = 0; i < n; ++i) {
    if (score_count[i] == 0) continue;
    const int row_sum = std::accumulate(ranking.interference[i].begin(), ranking.interference[i].end(), 0);
    ranking.global_scores[i] = score_sum[i] / score_count[i] * row_sum;
  }
  std::vector<std::size_t> by_score(n);
  std::iota(by_score.begin(), by_score.end(), 0);
  std::stable_sort(by_score.begin(), by_score.end(), [&](std::size_t a, std::size_t b) {
    const double sa = ranking.global_scores[a], sb = ranking.global_scores[b];
    if (std::isnan(sa) || std::isnan(sb)) return !std::isnan(sa) && std::isnan(sb);
    return sa > sb;
  });
  for (std::size_t r : by_score) ranking.order.push_back(scene.objects[r].id);
  if (!reference) detail::release_scene_geometry();  // the last user in a plan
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
