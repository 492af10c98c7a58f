#pragma once
// One frame's object geometry, built once and shared by the finger-collision filter and the
// interference ranker (both run on the same Scene within one plan): GEOS shapes, CGAL boundary
// segments and grasp-frame envelopes per sampled direction. The
// per-thread cache is keyed on the objects' content (ids, contours, holes, top heights), so a
// new frame, or any change to an object, rebuilds it.
#include "geos_util.hpp"
#include "parallel.hpp"

#include <pilegrasp/grasping/reference.hpp>

#include <CGAL/Simple_cartesian.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace pilegrasp::grasping::detail {

// Plain double arithmetic: CGAL is asked for distances between a pad and an object GEOS or the
// envelopes say are apart, and for point-in-polygon tests only where every decision is a
// coordinate comparison or an orientation far from zero (see pad_overlaps); the kernel then
// needs no -frounding-math.
using Kernel = CGAL::Simple_cartesian<double>;

/// Slack on every envelope lower bound before it decides anything: grasp-frame envelopes are
/// rotated coordinates (a few ulps of 0.5 m off), exact answers are taken in the table frame;
/// 1e-12 m is ~1e4 times that rounding.
inline constexpr double kBoundSlack = 1e-12;

/// Chunks per group: a second envelope level, so that searches skip far runs of a boundary
/// with one gap instead of one per chunk.
inline constexpr std::size_t kGroupChunks = 4;

/// A shape's boundary segments (CGAL, table frame) in chunk order: chunk c owns segments
/// [first[c], first[c + 1]).
struct ObjectSegments {
  std::vector<Kernel::Segment_2> segments;
  std::vector<Bounds> boxes;  ///< [segment] table-frame envelope
  std::vector<std::size_t> first;
  std::vector<Bounds> group_boxes;  ///< [group] table-frame envelope of kGroupChunks consecutive chunks
  /// The (valid) boundary's rings, open (CGAL's point-in-polygon wants no closing duplicate).
  std::vector<std::vector<Kernel::Point_2>> rings;
  std::vector<Bounds> ring_bounds;  ///< [ring] envelope: a point outside it is outside the ring
  /// A grid over the shape's envelope that answers in_material without CGAL where it can: a
  /// cell no boundary segment's envelope comes near (kGridSlack) lies in one face of the
  /// boundary, so every point of it has the answer CGAL gives at its centre; cells that touch
  /// one another without a boundary between them share it (one CGAL test per connected region).
  struct MaterialGrid {
    double x0 = 0, y0 = 0, inverse_cell = 0;
    int nx = 0, ny = 0;
    std::vector<std::int8_t> cells;  ///< [iy * nx + ix]: 1 material, 0 outside, -1 ask CGAL
  } grid;
};
/// Material grid cells per side at most: a 12 cm object gets 2.5 mm cells. Measured on the
/// rendered pile (grasp-stage instructions): 48 cells 0.9 % fewer than 64 and 0.2 % fewer than
/// 32; beyond that the build costs more than the CGAL fallbacks it saves.
inline constexpr int kGridCells = 48;
ObjectSegments object_segments(const ObjectShape& shape);

/// How near (m) a segment's envelope may come to a grid cell before the cell is left to CGAL:
/// far above the rounding of a cell index (~1e-17 m), far below any contour detail.
inline constexpr double kGridSlack = 1e-9;

/// Inside or on the boundary of the shape (a valid (multi)polygon: its rings do not cross, so a
/// point is in its material when it lies inside an odd number of rings). CGAL point-in-polygon.
bool in_material(const ObjectSegments& shape, const Kernel::Point_2& p);
/// In the material and no nearer than `depth` (m, > 0) to any boundary segment (CGAL
/// point-segment distances, envelope-culled): the point lies in the shape eroded by a disc of
/// that radius.
bool deep_in_material(const ObjectShape& shape, const ObjectSegments& segments, const Eigen::Vector2d& p, double depth);

#if defined(__SSE2__)
/// std::max(a, b) and std::min(a, b) on both lanes, NaN and signed zeros included: maxpd(x, y)
/// is x > y ? x : y, std::max(a, b) is b > a ? b : a; minpd(x, y) is x < y ? x : y,
/// std::min(a, b) is b < a ? b : a.
[[gnu::always_inline]] inline __m128d max_as_std(__m128d a, __m128d b) { return _mm_max_pd(b, a); }
[[gnu::always_inline]] inline __m128d min_as_std(__m128d a, __m128d b) { return _mm_min_pd(b, a); }
#endif

/// (x, y) in the frame whose x axis is (c, s): {x c + y s, -x s + y c}, both lanes at once with
/// the same products and sums (x (-s) is -(x s) exactly).
[[gnu::always_inline]] inline Eigen::Vector2d rotate_into(double x, double y, double c, double s) {
#if defined(__SSE2__)
  const __m128d r = _mm_add_pd(_mm_mul_pd(_mm_set1_pd(x), _mm_set_pd(-s, c)), _mm_mul_pd(_mm_set1_pd(y), _mm_set_pd(c, s)));
  Eigen::Vector2d out;
  _mm_storeu_pd(out.data(), r);
  return out;
#else
  return {x * c + y * s, -x * s + y * c};
#endif
}

/// One shape's envelopes in a grasp direction's frame (x along the closing direction), where a
/// pad is exactly its envelope, so envelope gaps are tight lower bounds (rotation keeps distances).
/// Views of the frame's own storage (GraspFrame keeps every shape's envelopes in two buffers,
/// so that a frame is a handful of allocations, not four per shape: the frames are built on
/// the thread pool and freed by the planner's thread, where each free of another thread's
/// block costs a cache-line transfer).
struct ShapeFrame {
  Bounds all;
  std::span<const Bounds> chunks;           ///< [chunk]
  std::span<const Bounds> segments;         ///< [segment], ObjectSegments order
  std::span<const Eigen::Vector2d> starts;  ///< [segment]: its first vertex, grasp frame
  std::span<const Bounds> groups;           ///< [group]: envelope of kGroupChunks consecutive chunks
};

struct GraspFrame {
  GraspFrame() = default;
  GraspFrame(GraspFrame&&) = default;  // the buffers move with it, so the views stay valid
  GraspFrame& operator=(GraspFrame&&) = default;
  GraspFrame(const GraspFrame&) = delete;  // a copy's views would point into the original
  GraspFrame& operator=(const GraspFrame&) = delete;
  double c = 1, s = 0;
  std::vector<ShapeFrame> shapes;  ///< scene order
  std::vector<Bounds> bounds;      ///< storage of the shapes' chunks, segments and groups
  std::vector<Eigen::Vector2d> starts;  ///< storage of the shapes' starts
  [[nodiscard]] Eigen::Vector2d local(const Eigen::Vector2d& p) const { return rotate_into(p.x(), p.y(), c, s); }
};

/// Squared envelope gap (Bounds::gap without its square root: the hot loops compare squares).
/// (x and y side by side in SSE2 lanes, the same operations as the scalar form, so the same
/// bits: the envelope tests are the ranker's largest cost.)
[[gnu::always_inline]] inline double gap2(const Bounds& a, const Bounds& b) {
#if defined(__SSE2__)
  static_assert(offsetof(Bounds, ymin) == offsetof(Bounds, xmin) + sizeof(double) &&
                offsetof(Bounds, ymax) == offsetof(Bounds, xmax) + sizeof(double));
  const __m128d a_min = _mm_loadu_pd(&a.xmin), a_max = _mm_loadu_pd(&a.xmax);
  const __m128d b_min = _mm_loadu_pd(&b.xmin), b_max = _mm_loadu_pd(&b.xmax);
  __m128d d = max_as_std(_mm_setzero_pd(), max_as_std(_mm_sub_pd(a_min, b_max), _mm_sub_pd(b_min, a_max)));
  d = _mm_mul_pd(d, d);
  return _mm_cvtsd_f64(d) + _mm_cvtsd_f64(_mm_unpackhi_pd(d, d));
#else
  const double dx = std::max(0.0, std::max(a.xmin - b.xmax, b.xmin - a.xmax));
  const double dy = std::max(0.0, std::max(a.ymin - b.ymax, b.ymin - a.ymax));
  return dx * dx + dy * dy;
#endif
}

/// Squared distance from a point to an envelope (0 inside): a lower bound for anything in it.
[[gnu::always_inline]] inline double point_gap2(const Eigen::Vector2d& p, const Bounds& b) {
#if defined(__SSE2__)
  const __m128d q = _mm_loadu_pd(p.data());
  const __m128d d_lo = _mm_sub_pd(_mm_loadu_pd(&b.xmin), q), d_hi = _mm_sub_pd(q, _mm_loadu_pd(&b.xmax));
  __m128d d = max_as_std(_mm_setzero_pd(), max_as_std(d_lo, d_hi));
  d = _mm_mul_pd(d, d);
  return _mm_cvtsd_f64(d) + _mm_cvtsd_f64(_mm_unpackhi_pd(d, d));
#else
  const double dx = std::max(0.0, std::max(b.xmin - p.x(), p.x() - b.xmax));
  const double dy = std::max(0.0, std::max(b.ymin - p.y(), p.y() - b.ymax));
  return dx * dx + dy * dy;
#endif
}

/// Whether p lies in the box, edges included (NaN coordinates count as inside, as the four
/// comparisons `p.x() < xmin || ...` written out would say): one branch for the caller.
[[gnu::always_inline]] inline bool in_box(const Eigen::Vector2d& p, const Bounds& b) {
#if defined(__SSE2__)
  const __m128d q = _mm_loadu_pd(p.data());
  return _mm_movemask_pd(_mm_or_pd(_mm_cmplt_pd(q, _mm_loadu_pd(&b.xmin)), _mm_cmpgt_pd(q, _mm_loadu_pd(&b.xmax)))) == 0;
#else
  return !((p.x() < b.xmin) | (p.x() > b.xmax) | (p.y() < b.ymin) | (p.y() > b.ymax));
#endif
}

/// The envelope of segment a-b: {min(a, b), max(a, b)} per coordinate, as std::min and std::max
/// give them.
[[gnu::always_inline]] inline Bounds segment_bounds(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
#if defined(__SSE2__)
  const __m128d va = _mm_loadu_pd(a.data()), vb = _mm_loadu_pd(b.data());
  Bounds out;
  _mm_storeu_pd(&out.xmin, min_as_std(va, vb));
  _mm_storeu_pd(&out.xmax, max_as_std(va, vb));
  return out;
#else
  return {std::min(a.x(), b.x()), std::min(a.y(), b.y()), std::max(a.x(), b.x()), std::max(a.y(), b.y())};
#endif
}

/// A pad footprint in both frames: corners as from pad_corners(), their table-frame envelope,
/// and corners and envelope in the grasp frame of its direction (where the pad is its envelope).
struct PadFootprint {
  const std::array<Eigen::Vector2d, 4>* corners = nullptr;
  Bounds table;
  double c = 1, s = 0;  ///< cos and sin of the grasp direction
  std::array<Eigen::Vector2d, 4> corners_local;
  Bounds local;
};
/// `c`, `s`: cos and sin of the grasp direction (as a GraspFrame holds them).
PadFootprint pad_footprint(const std::array<Eigen::Vector2d, 4>& corners, double c, double s);

/// Whether the pad meets the shape (closed sets, as GEOSPreparedIntersects answers). Decided
/// without GEOS where that is exact: envelopes apart; an object vertex deeper than kBoundSlack
/// inside the pad's grasp-frame box; or a pad corner farther than kBoundSlack from every boundary
/// segment's envelope, whose CGAL point-in-polygon test then only compares coordinates or takes
/// orientations far from zero. Otherwise (about 0.02 % of pads) GEOS's prepared intersects.
/// Safe to call from several threads at once on the same shapes: the GEOS fallback (one context
/// per SceneGeometry, prepared geometries that build their indexes lazily) runs under a lock.
/// `corner_in_material`, when given: for each pad corner the in_material answer this call took
/// (1 inside or on the boundary, 0 outside), -1 where it took none.
bool pad_overlaps(const Geos& geos, const PadFootprint& pad, const ObjectShape& shape, const ObjectSegments& segments,
                  std::array<std::int8_t, 4>* corner_in_material = nullptr);

/// Whether two shapes' polygons (holes included) lie within `distance` of each other, as
/// GEOSPreparedDistanceWithin answers: some pair of boundary segments within it (CGAL
/// segment-segment distances, envelope-culled), or one polygon inside the other's material
/// (then their distance is 0; CGAL point-in-polygon on one vertex).
bool polygons_within(const ObjectShape& a, const ObjectSegments& a_segments, const ObjectShape& b,
                     const ObjectSegments& b_segments, double distance);

/// [h]: the row in `shapes` of hypotheses[h]'s object, SIZE_MAX where skip(hypotheses[h]); found
/// block by block on the thread pool. An object id not in the scene is reported for the first
/// hypothesis that has it, as a serial pass would (SceneShapes::row's error, naming `who`).
/// visit(b, h, row) is called for each hypothesis given a row, in order within its block b
/// (blocks of kHypothesisBlock, on any thread), for a caller that reads more of it in the same pass.
template <class Skip, class Visit>
std::vector<std::size_t> object_rows(const SceneShapes& shapes, const std::vector<GraspHypothesis>& hypotheses,
                                     std::string_view who, const Skip& skip, const Visit& visit) {
  const std::size_t n = hypotheses.size(), n_shapes = shapes.shapes.size();
  const std::size_t n_blocks = (n + kHypothesisBlock - 1) / kHypothesisBlock;
  std::vector<std::size_t> rows(n, SIZE_MAX);
  std::vector<std::size_t> first_unknown(n_blocks, SIZE_MAX);
  for_each_block(n_blocks, [&](std::size_t b) {
    std::size_t row = SIZE_MAX;  // a hypothesis usually has the previous one's object: its row is tried first
    const std::size_t end = std::min(n, (b + 1) * kHypothesisBlock);
    for (std::size_t h = b * kHypothesisBlock; h < end; ++h) {
      const GraspHypothesis& g = hypotheses[h];
      if (skip(g)) continue;
      if (row >= n_shapes || shapes.shapes[row].id != g.object_id) {
        row = shapes.find_row(g.object_id);
        if (row == SIZE_MAX) {
          first_unknown[b] = h;
          return;
        }
      }
      rows[h] = row;
      visit(b, h, row);
    }
  });
  for (const std::size_t h : first_unknown)
    if (h != SIZE_MAX) (void)shapes.row(hypotheses[h].object_id, who, hypotheses[h].index_in_object);  // throws
  return rows;
}

template <class Skip>
std::vector<std::size_t> object_rows(const SceneShapes& shapes, const std::vector<GraspHypothesis>& hypotheses,
                                     std::string_view who, const Skip& skip) {
  return object_rows(shapes, hypotheses, who, skip, [](std::size_t, std::size_t, std::size_t) {});
}

/// Every object's shape and segments and its grasp frames on demand, of one scene.
class SceneGeometry {
 public:
  /// Builds every object's shape and segments in parallel, each object on its own GEOS context;
  /// an error is the first failing object's in scene order (as make_scene_shapes reports it).
  explicit SceneGeometry(const Scene& scene);
  SceneGeometry(const SceneGeometry&) = delete;
  SceneGeometry& operator=(const SceneGeometry&) = delete;

  /// A context for the GEOS fallbacks (under their lock), which only read the objects' shapes.
  [[nodiscard]] const Geos& geos() const { return geos_; }
  [[nodiscard]] const SceneShapes& shapes() const { return shapes_; }
  [[nodiscard]] const std::vector<ObjectSegments>& segments() const { return segments_; }
  /// The envelopes of every object in the frame of direction `yaw` (x along the closing
  /// direction). Reads the shapes only, so several threads may build frames at once.
  [[nodiscard]] GraspFrame frame(double yaw) const;

  /// Whether `scene`'s objects are the ones this was built from (ids, contours, holes, tops).
  [[nodiscard]] bool built_from(const Scene& scene) const;

 private:
  struct ObjectKey {
    int id;
    double top_height;
    Polygon2d outer;
    std::vector<Polygon2d> holes;
  };
  std::vector<ObjectKey> key_;
  Geos geos_;
  /// [object]: the GEOS context its shape is made with, so that objects are built in
  /// parallel (a context, and the geometry factory behind it, is for one thread at a time: GEOS
  /// results take their input's factory). Declared before them, so destroyed after.
  std::vector<std::unique_ptr<Geos>> contexts_;
  SceneShapes shapes_;
  std::vector<ObjectSegments> segments_;
};

/// The scene's geometry: this thread's last one when built from the same objects, else new.
std::shared_ptr<SceneGeometry> scene_geometry(const Scene& scene);
// release_scene_geometry(): reference.hpp.

}  // namespace pilegrasp::grasping::detail
