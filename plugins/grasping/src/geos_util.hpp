#pragma once
// Thin RAII layer over the reentrant GEOS C API (geos_c.h, the stable GEOS interface).
// One context per Geos object; not shared between threads.
#include <geos_c.h>
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/types.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pilegrasp::grasping::detail {

class Geos;

struct GeometryDeleter {
  GEOSContextHandle_t handle = nullptr;
  void operator()(GEOSGeometry* g) const { if (g) GEOSGeom_destroy_r(handle, g); }
};
struct PreparedDeleter {
  GEOSContextHandle_t handle = nullptr;
  void operator()(const GEOSPreparedGeometry* g) const { if (g) GEOSPreparedGeom_destroy_r(handle, g); }
};
using GeometryPtr = std::unique_ptr<GEOSGeometry, GeometryDeleter>;
using PreparedPtr = std::unique_ptr<const GEOSPreparedGeometry, PreparedDeleter>;

class Geos {
 public:
  Geos();
  ~Geos();
  Geos(const Geos&) = delete;
  Geos& operator=(const Geos&) = delete;

  [[nodiscard]] GEOSContextHandle_t handle() const { return handle_; }

  /// Takes ownership; throws std::runtime_error with GEOS' message when `g` is null.
  GeometryPtr own(GEOSGeometry* g, const char* operation) const;
  PreparedPtr prepare(const GEOSGeometry* g) const;

  /// Polygon from an outer ring and holes (open or closed vertex lists). Throws InputError
  /// prefixed with `where` for fewer than 3 distinct vertices.
  GeometryPtr polygon(const Polygon2d& outer, const std::vector<Polygon2d>& holes, const std::string& where) const;
  GeometryPtr point(double x, double y) const;
  /// A closed ring as a LineString-like coordinate sequence owner (for orientation tests).
  [[nodiscard]] bool ring_is_ccw(const Polygon2d& ring) const;

  double distance(const GEOSGeometry* a, const GEOSGeometry* b) const;
  double distance(const GEOSPreparedGeometry* a, const GEOSGeometry* b) const;
  bool distance_within(const GEOSPreparedGeometry* a, const GEOSGeometry* b, double d) const;
  bool intersects(const GEOSPreparedGeometry* a, const GEOSGeometry* b) const;
  bool contains(const GEOSPreparedGeometry* a, const GEOSGeometry* b) const;
  double area(const GEOSGeometry* g) const;
  /// GEOSisValid.
  bool is_valid(const GEOSGeometry* g) const;

  [[noreturn]] void fail(const char* operation) const;

 private:
  GEOSCoordSequence* ring_sequence(const Polygon2d& ring, const std::string& where) const;
  GEOSContextHandle_t handle_ = nullptr;
  std::string last_error_;
};

/// Axis-aligned bounds (from GEOS's envelope). Only used to skip exact GEOS queries that
/// cannot change a result: every reported distance comes from GEOS.
struct Bounds {
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;
  /// A lower bound on the distance between anything inside `a` and anything inside `b`.
  [[nodiscard]] static double gap(const Bounds& a, const Bounds& b) {
    const double dx = std::max({0.0, a.xmin - b.xmax, b.xmin - a.xmax});
    const double dy = std::max({0.0, a.ymin - b.ymax, b.ymin - a.ymax});
    return std::sqrt(dx * dx + dy * dy);  // (std::hypot's overflow care costs 10 % of the ranking)
  }
  /// Envelope of a vertex range (a Polygon2d or a pad's corner array).
  template <class Points>
  static Bounds of(const Points& p) {
    Bounds b{INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (const Eigen::Vector2d& v : p) {
      b.xmin = std::min(b.xmin, v.x()); b.ymin = std::min(b.ymin, v.y());
      b.xmax = std::max(b.xmax, v.x()); b.ymax = std::max(b.ymax, v.y());
    }
    return b;
  }
};

/// A run of consecutive boundary segments (at most kChunkSegments) with its envelope: the
/// interference ranker visits a chunk's segments only when the chunk's envelope is nearer to
/// a pad than the best distance found so far.
struct BoundaryChunk {
  Bounds bounds;
  /// The chunk's coordinates, consecutive ones form its segments: a view of its ring in the
  /// shape's `rings` (whose buffers stay put when the shape moves; shapes are not copied).
  std::span<const Eigen::Vector2d> vertices;
};
inline constexpr int kChunkSegments = 6;

/// An object's polygon prepared for repeated distance / overlap queries.
struct ObjectShape {
  int id = 0;
  double top_height = 0.0;
  GeometryPtr polygon;          ///< valid (GEOSMakeValid when the input was not)
  PreparedPtr prepared;
  GeometryPtr boundary;         ///< rings as lines, for point depths and outside distances
  PreparedPtr prepared_boundary;
  Bounds bounds;
  std::vector<BoundaryChunk> chunks;  ///< the boundary's rings cut into short runs
  std::vector<std::vector<Eigen::Vector2d>> rings;  ///< the boundary's rings, closed (first vertex repeated)
};

ObjectShape make_object_shape(const Geos& geos, const DetectedObject& object);

/// A test of a polygon's validity (outer ring and holes, open or closed, finite) that says yes
/// only where GEOSisValid would: every ring has at least 3 vertices and no two equal consecutive
/// ones; no two edges come within 1e-9 m of each other, except neighbours in a ring at their
/// shared vertex, whose far ends stay that far off the other edge (no fold back); each hole's
/// first vertex lies inside the outer ring and outside the other holes. The rings are then
/// simple and disjoint, the holes inside the shell and not nested, so the interior is connected.
/// "No" means "ask GEOS". (CGAL predicates, an envelope sweep; GEOSisValid costs about 1,200
/// instructions a vertex on segmented contours, 2.4 % of a plan's grasp stages.)
bool clearly_valid(const Polygon2d& outer, const std::vector<Polygon2d>& holes);
/// The same from a polygon that is valid already (e.g. a GEOS buffer's result).
ObjectShape shape_of_valid_polygon(const Geos& geos, int id, double top_height, GeometryPtr polygon);

/// Every object of a scene prepared once, with lower bounds on the distances between them.
struct SceneShapes {
  std::vector<ObjectShape> shapes;              ///< scene order
  std::vector<std::vector<double>> gap;         ///< (i, j) bounding-box gap, <= polygon distance
  /// Row of an object id; throws InputError naming `who` when absent.
  [[nodiscard]] std::size_t row(int object_id, std::string_view who, int hypothesis_index) const;
  /// Row of an object id, SIZE_MAX when absent.
  [[nodiscard]] std::size_t find_row(int object_id) const;
};
SceneShapes make_scene_shapes(const Geos& geos, const Scene& scene);
/// Throws InputError when object i shares its id with an object before it.
void check_new_id(const Scene& scene, std::size_t i);
/// (i, j): the bounding-box gap between shapes i and j, a lower bound on their distance.
std::vector<std::vector<double>> bounds_gaps(const std::vector<ObjectShape>& shapes);

/// Farthest a point of a pad footprint can be from its contact (which lies on the object's
/// contour): so dist(pad, j) >= dist(object, j) - pad_reach.
double pad_reach(const GripperDescription& gripper);

/// Signed distance between a pad footprint and an object: the GEOS distance when apart,
/// minus the penetration depth when they overlap. The depth is the deepest vertex of the
/// overlap region (pad ∩ object), measured to whichever boundary it lies inside of (a pad
/// corner inside the object: distance to the object's boundary; an object vertex inside the
/// pad: distance to the pad's boundary); for the straight-edged overlaps of pads and
/// contours this is the translational depth. The overlap is clipped with GEOSClipByRect in
/// the pad's own frame (10x faster than GEOSIntersection), so objects rotated into each
/// grasp direction are cached here.
class PadDistance {
 public:
  PadDistance(const Geos& geos, const SceneShapes& shapes) : geos_(geos), shapes_(shapes) {}
  /// `footprint` as from finger_pads() for a grasp of direction `yaw`; `pad` its geometry.
  double signed_distance(const GEOSGeometry* pad, const Polygon2d& footprint, double yaw, std::size_t row);
  double signed_distance(const GEOSGeometry* pad, const std::array<Eigen::Vector2d, 4>& corners, double yaw,
                         std::size_t row);

 private:
  struct Rotated {
    GeometryPtr polygon;
    PreparedPtr prepared_polygon;
    GeometryPtr boundary;
    PreparedPtr prepared_boundary;
  };
  const Rotated& rotated(std::size_t row, double yaw);
  const Geos& geos_;
  const SceneShapes& shapes_;
  std::map<std::pair<std::size_t, double>, Rotated> cache_;
};

/// The corners of both finger pads (finger_pads() without its heap allocations, same arithmetic):
/// pad_corners(g, gripper)[f][k] == finger_pads(g, gripper).footprints[f][k].
using PadCorners = std::array<std::array<Eigen::Vector2d, 4>, 2>;
PadCorners pad_corners(const GraspHypothesis& grasp, const GripperDescription& gripper);
/// The same with cos and sin of the grasp's yaw given (as std::cos / std::sin give them), each
/// pad's four sides moved inwards by `inset` (m; 0: the pads themselves, the same bits).
PadCorners pad_corners(const GraspHypothesis& grasp, const GripperDescription& gripper, double c, double s,
                       double inset = 0.0);
/// Whether pads inset by `inset` (m) keep an area: inset below half of each pad side.
bool pad_inset_leaves_area(const GripperDescription& gripper, double inset);

GeometryPtr pad_geometry(const Geos& geos, const Polygon2d& footprint);
GeometryPtr pad_geometry(const Geos& geos, const std::array<Eigen::Vector2d, 4>& corners);


}  // namespace pilegrasp::grasping::detail
