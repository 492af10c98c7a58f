#pragma once
// One frame's object geometry, built once and shared by the finger-collision filter and the
// interference ranker (both run on the same Scene within one plan): GEOS shapes, CGAL boundary
// segments, grasp-frame envelopes per sampled direction and the eroded own-object cores. The
// per-thread cache is keyed on the objects' content (ids, contours, holes, top heights), so a
// new frame, or any change to an object, rebuilds it.
#include "geos_util.hpp"

#include <pilegrasp/grasping/reference.hpp>

#include <CGAL/Simple_cartesian.h>

#include <map>
#include <memory>
#include <optional>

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
};
ObjectSegments object_segments(const ObjectShape& shape);

/// Inside or on the boundary of the shape (a valid (multi)polygon: its rings do not cross, so a
/// point is in its material when it lies inside an odd number of rings). CGAL point-in-polygon.
bool in_material(const ObjectSegments& shape, const Kernel::Point_2& p);

/// One shape's envelopes in a grasp direction's frame (x along the closing direction), where a
/// pad is exactly its envelope, so envelope gaps are tight lower bounds (rotation keeps distances).
struct ShapeFrame {
  Bounds all;
  std::vector<Bounds> chunks;             ///< [chunk]
  std::vector<Bounds> segments;           ///< [segment], ObjectSegments order
  std::vector<Eigen::Vector2d> starts;    ///< [segment]: its first vertex, grasp frame
  std::vector<Bounds> groups;             ///< [group]: envelope of kGroupChunks consecutive chunks
};

struct GraspFrame {
  double c = 1, s = 0;
  std::vector<ShapeFrame> shapes;  ///< scene order (empty entries for absent cores)
  [[nodiscard]] Eigen::Vector2d local(const Eigen::Vector2d& p) const {
    return {p.x() * c + p.y() * s, -p.x() * s + p.y() * c};
  }
};

/// Squared envelope gap (Bounds::gap without its square root: the hot loops compare squares).
[[gnu::always_inline]] inline double gap2(const Bounds& a, const Bounds& b) {
  const double dx = std::max(0.0, std::max(a.xmin - b.xmax, b.xmin - a.xmax));
  const double dy = std::max(0.0, std::max(a.ymin - b.ymax, b.ymin - a.ymax));
  return dx * dx + dy * dy;
}

/// Squared distance from a point to an envelope (0 inside): a lower bound for anything in it.
[[gnu::always_inline]] inline double point_gap2(const Eigen::Vector2d& p, const Bounds& b) {
  const double dx = std::max(0.0, std::max(b.xmin - p.x(), p.x() - b.xmax));
  const double dy = std::max(0.0, std::max(b.ymin - p.y(), p.y() - b.ymax));
  return dx * dx + dy * dy;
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
/// orientations far from zero. Otherwise GEOS's prepared intersects on `pad` (built on first need).
bool pad_overlaps(const Geos& geos, const PadFootprint& pad, const ObjectShape& shape, const ObjectSegments& segments,
                  GeometryPtr& pad_geometry_cache);

/// Every object's shape and segments, and (lazily) grasp frames and eroded cores, of one scene.
class SceneGeometry {
 public:
  explicit SceneGeometry(const Scene& scene);
  SceneGeometry(const SceneGeometry&) = delete;
  SceneGeometry& operator=(const SceneGeometry&) = delete;

  [[nodiscard]] const Geos& geos() const { return geos_; }
  [[nodiscard]] const SceneShapes& shapes() const { return shapes_; }
  [[nodiscard]] const std::vector<ObjectSegments>& segments() const { return segments_; }
  /// Envelopes of every object in the frame of grasp direction `yaw`, built on first use.
  const GraspFrame& frame(double yaw);

  /// Every object's polygon eroded by `tolerance` (GEOS round buffer), for the own-object test.
  struct Cores {
    std::vector<std::optional<ObjectShape>> shapes;  ///< nullopt: nothing deeper than the tolerance
    std::vector<ObjectSegments> segments;
  };
  const Cores& cores(double tolerance);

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
  SceneShapes shapes_;
  std::vector<ObjectSegments> segments_;
  std::map<double, GraspFrame> frames_;
  std::map<double, Cores> cores_;
};

/// The scene's geometry: this thread's last one when built from the same objects, else new.
std::shared_ptr<SceneGeometry> scene_geometry(const Scene& scene);
// release_scene_geometry(): reference.hpp.

}  // namespace pilegrasp::grasping::detail
