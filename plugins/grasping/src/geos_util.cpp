#include "geos_util.hpp"

#include <pilegrasp/status.hpp>

#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/squared_distance_2.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace pilegrasp::grasping::detail {

namespace {

// The reentrant handler receives the already formatted message.
void on_geos_error(const char* message, void* userdata) {
  *static_cast<std::string*>(userdata) = message ? message : "(no message)";
}

/// Vertices without the closing duplicate (callers may pass open or closed rings).
std::size_t open_size(const Polygon2d& ring) {
  std::size_t n = ring.size();
  if (n >= 2 && ring.front() == ring.back()) --n;
  return n;
}

}  // namespace

Geos::Geos() : handle_(GEOS_init_r()) {
  if (!handle_) throw std::runtime_error("GEOS_init_r failed");
  GEOSContext_setErrorMessageHandler_r(handle_, on_geos_error, &last_error_);
}

Geos::~Geos() { GEOS_finish_r(handle_); }

void Geos::fail(const char* operation) const {
  throw std::runtime_error(std::string("GEOS ") + operation + " failed: " +
                           (last_error_.empty() ? "(no message)" : last_error_));
}

GeometryPtr Geos::own(GEOSGeometry* g, const char* operation) const {
  if (!g) fail(operation);
  return GeometryPtr(g, GeometryDeleter{handle_});
}

PreparedPtr Geos::prepare(const GEOSGeometry* g) const {
  const GEOSPreparedGeometry* p = GEOSPrepare_r(handle_, g);
  if (!p) fail("GEOSPrepare");
  return PreparedPtr(p, PreparedDeleter{handle_});
}

GEOSCoordSequence* Geos::ring_sequence(const Polygon2d& ring, const std::string& where) const {
  const std::size_t n = open_size(ring);
  if (n < 3) throw InputError(where + ": needs at least 3 vertices, has " + std::to_string(n));
  std::vector<double> xy;
  xy.reserve(2 * (n + 1));
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(ring[i].x()) || !std::isfinite(ring[i].y()))
      throw InputError(where + ": vertex " + std::to_string(i) + " is not finite");
    xy.push_back(ring[i].x());
    xy.push_back(ring[i].y());
  }
  xy.push_back(ring[0].x());
  xy.push_back(ring[0].y());
  GEOSCoordSequence* seq = GEOSCoordSeq_copyFromBuffer_r(handle_, xy.data(), n + 1, 0, 0);
  if (!seq) fail("GEOSCoordSeq_copyFromBuffer");
  return seq;
}

GeometryPtr Geos::polygon(const Polygon2d& outer, const std::vector<Polygon2d>& holes, const std::string& where) const {
  GEOSGeometry* shell = GEOSGeom_createLinearRing_r(handle_, ring_sequence(outer, where + ".polygon_m"));
  if (!shell) fail("GEOSGeom_createLinearRing");
  std::vector<GEOSGeometry*> hole_rings;
  hole_rings.reserve(holes.size());
  try {
    for (std::size_t i = 0; i < holes.size(); ++i) {
      GEOSGeometry* r = GEOSGeom_createLinearRing_r(
          handle_, ring_sequence(holes[i], where + ".holes_m[" + std::to_string(i) + "]"));
      if (!r) fail("GEOSGeom_createLinearRing");
      hole_rings.push_back(r);
    }
  } catch (...) {
    GEOSGeom_destroy_r(handle_, shell);
    for (GEOSGeometry* r : hole_rings) GEOSGeom_destroy_r(handle_, r);
    throw;
  }
  // The polygon takes ownership of the rings.
  return own(GEOSGeom_createPolygon_r(handle_, shell, hole_rings.data(), static_cast<unsigned>(hole_rings.size())),
             "GEOSGeom_createPolygon");
}

GeometryPtr Geos::point(double x, double y) const {
  return own(GEOSGeom_createPointFromXY_r(handle_, x, y), "GEOSGeom_createPointFromXY");
}

bool Geos::ring_is_ccw(const Polygon2d& ring) const {
  GEOSCoordSequence* seq = ring_sequence(ring, "ring");
  char ccw = 0;
  const int ok = GEOSCoordSeq_isCCW_r(handle_, seq, &ccw);
  GEOSCoordSeq_destroy_r(handle_, seq);
  if (!ok) fail("GEOSCoordSeq_isCCW");
  return ccw != 0;
}

bool Geos::is_valid(const GEOSGeometry* g) const {
  const char valid = GEOSisValid_r(handle_, g);
  if (valid == 2) fail("GEOSisValid");
  return valid != 0;
}

bool clearly_valid(const Polygon2d& outer, const std::vector<Polygon2d>& holes) {
  using Kernel = CGAL::Simple_cartesian<double>;
  // (1e-9 m)^2: distances between these edges are computed to ~1e-16 m, so an intersection
  // (distance 0) never shows as this far apart; contour detail is millimetres.
  constexpr double kApart = 1e-9, kApart2 = kApart * kApart;
  struct Edge {
    Kernel::Segment_2 segment;
    Bounds box;
    std::size_t ring, index, ring_size;
  };
  std::vector<Edge> edges;
  std::vector<std::vector<Kernel::Point_2>> rings;
  const auto add_ring = [&](const Polygon2d& r) {
    const std::size_t n = open_size(r);
    if (n < 3) return false;
    auto& points = rings.emplace_back();
    points.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = r[i];
      const Eigen::Vector2d& b = r[(i + 1) % n];
      if (!std::isfinite(a.x()) || !std::isfinite(a.y()) || a == b) return false;
      points.emplace_back(a.x(), a.y());
      edges.push_back({Kernel::Segment_2(Kernel::Point_2(a.x(), a.y()), Kernel::Point_2(b.x(), b.y())),
                       Bounds{std::min(a.x(), b.x()), std::min(a.y(), b.y()), std::max(a.x(), b.x()), std::max(a.y(), b.y())},
                       rings.size() - 1, i, n});
    }
    return true;
  };
  if (!add_ring(outer)) return false;
  for (const Polygon2d& hole : holes)
    if (!add_ring(hole)) return false;
  // Every pair of edges whose envelopes come within kApart, by a sweep over x.
  std::vector<std::size_t> order(edges.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return edges[a].box.xmin < edges[b].box.xmin; });
  for (std::size_t p = 0; p < order.size(); ++p) {
    const Edge& e = edges[order[p]];
    for (std::size_t q = p + 1; q < order.size(); ++q) {
      const Edge& f = edges[order[q]];
      if (f.box.xmin > e.box.xmax + kApart) break;
      if (f.box.ymin > e.box.ymax + kApart || e.box.ymin > f.box.ymax + kApart) continue;
      const bool e_then_f = e.ring == f.ring && (e.index + 1) % e.ring_size == f.index;
      const bool f_then_e = e.ring == f.ring && (f.index + 1) % f.ring_size == e.index;
      if (e_then_f || f_then_e) {
        // Neighbours meet only at their shared vertex unless one folds back along the other.
        const Kernel::Point_2& far_e = e_then_f ? e.segment.source() : e.segment.target();
        const Kernel::Point_2& far_f = e_then_f ? f.segment.target() : f.segment.source();
        if (CGAL::squared_distance(far_f, e.segment) <= kApart2 || CGAL::squared_distance(far_e, f.segment) <= kApart2)
          return false;
      } else if (CGAL::do_intersect(e.segment, f.segment) || CGAL::squared_distance(e.segment, f.segment) <= kApart2) {
        return false;
      }
    }
  }
  // Disjoint rings: a hole is inside the shell (or another hole) with any of its vertices.
  for (std::size_t h = 1; h < rings.size(); ++h) {
    const Kernel::Point_2& p = rings[h].front();
    if (CGAL::bounded_side_2(rings[0].begin(), rings[0].end(), p, Kernel()) != CGAL::ON_BOUNDED_SIDE) return false;
    for (std::size_t g = 1; g < rings.size(); ++g)
      if (g != h && CGAL::bounded_side_2(rings[g].begin(), rings[g].end(), p, Kernel()) != CGAL::ON_UNBOUNDED_SIDE) return false;
  }
  return true;
}

double Geos::distance(const GEOSGeometry* a, const GEOSGeometry* b) const {
  double d = 0;
  if (!GEOSDistance_r(handle_, a, b, &d)) fail("GEOSDistance");
  return d;
}

double Geos::distance(const GEOSPreparedGeometry* a, const GEOSGeometry* b) const {
  double d = 0;
  if (!GEOSPreparedDistance_r(handle_, a, b, &d)) fail("GEOSPreparedDistance");
  return d;
}

bool Geos::distance_within(const GEOSPreparedGeometry* a, const GEOSGeometry* b, double d) const {
  const char r = GEOSPreparedDistanceWithin_r(handle_, a, b, d);
  if (r == 2) fail("GEOSPreparedDistanceWithin");
  return r == 1;
}

bool Geos::intersects(const GEOSPreparedGeometry* a, const GEOSGeometry* b) const {
  const char r = GEOSPreparedIntersects_r(handle_, a, b);
  if (r == 2) fail("GEOSPreparedIntersects");
  return r == 1;
}

bool Geos::contains(const GEOSPreparedGeometry* a, const GEOSGeometry* b) const {
  const char r = GEOSPreparedContains_r(handle_, a, b);
  if (r == 2) fail("GEOSPreparedContains");
  return r == 1;
}

double Geos::area(const GEOSGeometry* g) const {
  double a = 0;
  if (!GEOSArea_r(handle_, g, &a)) fail("GEOSArea");
  return a;
}

ObjectShape make_object_shape(const Geos& geos, const DetectedObject& object) {
  ObjectShape shape;
  shape.id = object.id;
  shape.top_height = object.top_height_m;
  const std::string where = "object " + std::to_string(object.id);
  shape.polygon = geos.polygon(object.polygon_m, object.holes_m, where);
  if (!clearly_valid(object.polygon_m, object.holes_m) && !geos.is_valid(shape.polygon.get())) {
    // Contours traced from masks can touch themselves; repair rather than mis-answer.
    shape.polygon = geos.own(GEOSMakeValid_r(geos.handle(), shape.polygon.get()), "GEOSMakeValid");
  }
  return shape_of_valid_polygon(geos, object.id, object.top_height_m, std::move(shape.polygon));
}

ObjectShape shape_of_valid_polygon(const Geos& geos, int id, double top_height, GeometryPtr polygon) {
  ObjectShape shape;
  shape.id = id;
  shape.top_height = top_height;
  shape.polygon = std::move(polygon);
  shape.prepared = geos.prepare(shape.polygon.get());
  shape.boundary = geos.own(GEOSBoundary_r(geos.handle(), shape.polygon.get()), "GEOSBoundary");
  shape.prepared_boundary = geos.prepare(shape.boundary.get());
  GEOSContextHandle_t h = geos.handle();
  if (!GEOSGeom_getXMin_r(h, shape.polygon.get(), &shape.bounds.xmin) ||
      !GEOSGeom_getYMin_r(h, shape.polygon.get(), &shape.bounds.ymin) ||
      !GEOSGeom_getXMax_r(h, shape.polygon.get(), &shape.bounds.xmax) ||
      !GEOSGeom_getYMax_r(h, shape.polygon.get(), &shape.bounds.ymax))
    geos.fail("GEOSGeom_getXMin/YMin/XMax/YMax");
  // Boundary chunks: each ring of the (valid) boundary cut into runs of kChunkSegments.
  const int rings = GEOSGetNumGeometries_r(h, shape.boundary.get());
  if (rings < 0) geos.fail("GEOSGetNumGeometries");
  std::vector<double> xy;
  for (int r = 0; r < rings; ++r) {
    const GEOSGeometry* ring = GEOSGetGeometryN_r(h, shape.boundary.get(), r);
    const GEOSCoordSequence* seq = ring ? GEOSGeom_getCoordSeq_r(h, ring) : nullptr;
    unsigned int n = 0;
    if (!seq || !GEOSCoordSeq_getSize_r(h, seq, &n)) geos.fail("GEOSGeom_getCoordSeq");
    if (n < 2) continue;
    xy.resize(2 * static_cast<std::size_t>(n));
    if (!GEOSCoordSeq_copyToBuffer_r(h, seq, xy.data(), 0, 0)) geos.fail("GEOSCoordSeq_copyToBuffer");
    auto& ring_vertices = shape.rings.emplace_back();
    ring_vertices.reserve(n);
    for (unsigned int i = 0; i < n; ++i) ring_vertices.emplace_back(xy[2 * i], xy[2 * i + 1]);
    for (unsigned int first = 0; first + 1 < n; first += kChunkSegments) {
      const unsigned int last = std::min(n - 1, first + kChunkSegments);  // shares a vertex with the next chunk
      BoundaryChunk chunk;
      chunk.bounds = Bounds{INFINITY, INFINITY, -INFINITY, -INFINITY};
      for (unsigned int i = first; i <= last; ++i) {
        const double x = xy[2 * i], y = xy[2 * i + 1];
        chunk.bounds.xmin = std::min(chunk.bounds.xmin, x); chunk.bounds.xmax = std::max(chunk.bounds.xmax, x);
        chunk.bounds.ymin = std::min(chunk.bounds.ymin, y); chunk.bounds.ymax = std::max(chunk.bounds.ymax, y);
      }
      chunk.vertices = std::span<const Eigen::Vector2d>(ring_vertices).subspan(first, last - first + 1);
      shape.chunks.push_back(chunk);
    }
  }
  return shape;
}

void check_new_id(const Scene& scene, std::size_t i) {
  for (std::size_t j = 0; j < i; ++j)
    if (scene.objects[j].id == scene.objects[i].id)
      throw InputError("scene: two objects share id " + std::to_string(scene.objects[i].id));
}

std::vector<std::vector<double>> bounds_gaps(const std::vector<ObjectShape>& shapes) {
  const std::size_t n = shapes.size();
  std::vector<std::vector<double>> gap(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) gap[i][j] = gap[j][i] = Bounds::gap(shapes[i].bounds, shapes[j].bounds);
  return gap;
}

SceneShapes make_scene_shapes(const Geos& geos, const Scene& scene) {
  SceneShapes s;
  const std::size_t n = scene.objects.size();
  s.shapes.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    check_new_id(scene, i);
    s.shapes.push_back(make_object_shape(geos, scene.objects[i]));
  }
  s.gap = bounds_gaps(s.shapes);
  return s;
}

std::size_t SceneShapes::find_row(int object_id) const {
  for (std::size_t i = 0; i < shapes.size(); ++i)
    if (shapes[i].id == object_id) return i;
  return SIZE_MAX;
}

std::size_t SceneShapes::row(int object_id, std::string_view who, int hypothesis_index) const {
  if (const std::size_t i = find_row(object_id); i != SIZE_MAX) return i;
  throw InputError(std::string(who) + ": hypothesis " + std::to_string(hypothesis_index) + " names object " +
                   std::to_string(object_id) + ", which is not in the scene");
}

double pad_reach(const GripperDescription& gripper) {
  return std::hypot(gripper.approach_clearance + gripper.opening_margin + gripper.finger_thickness, 0.5 * gripper.finger_width);
}

namespace {
/// The pad's four corners, closed (first repeated last). Hot path: our own finite corners, no
/// input checks.
template <class Corners>
GEOSCoordSequence* closed_pad_sequence(const Geos& geos, const Corners& footprint) {
  double xy[10];
  for (std::size_t i = 0; i < 5; ++i) {
    xy[2 * i] = footprint[i % 4].x();
    xy[2 * i + 1] = footprint[i % 4].y();
  }
  GEOSCoordSequence* seq = GEOSCoordSeq_copyFromBuffer_r(geos.handle(), xy, 5, 0, 0);
  if (!seq) geos.fail("GEOSCoordSeq_copyFromBuffer");
  return seq;
}

template <class Corners>
GeometryPtr make_pad_polygon(const Geos& geos, const Corners& corners) {
  GEOSCoordSequence* seq = closed_pad_sequence(geos, corners);
  GEOSGeometry* shell = GEOSGeom_createLinearRing_r(geos.handle(), seq);
  if (!shell) geos.fail("GEOSGeom_createLinearRing");
  return geos.own(GEOSGeom_createPolygon_r(geos.handle(), shell, nullptr, 0), "GEOSGeom_createPolygon");
}
}  // namespace

GeometryPtr pad_geometry(const Geos& geos, const Polygon2d& footprint) {
  if (footprint.size() != 4) throw InputError("pad_geometry: a pad footprint has 4 corners, got " + std::to_string(footprint.size()));
  return make_pad_polygon(geos, footprint);
}

GeometryPtr pad_geometry(const Geos& geos, const std::array<Eigen::Vector2d, 4>& corners) {
  return make_pad_polygon(geos, corners);
}

namespace {
struct Rotation {
  double c, s;  // cos and sin of the grasp direction
};
int to_grasp_frame(double* x, double* y, void* userdata) {
  const auto* r = static_cast<const Rotation*>(userdata);
  const double u = *x * r->c + *y * r->s;
  const double v = -*x * r->s + *y * r->c;
  *x = u;
  *y = v;
  return 1;
}
}  // namespace

const PadDistance::Rotated& PadDistance::rotated(std::size_t row, double yaw) {
  const auto key = std::make_pair(row, yaw);
  auto it = cache_.find(key);
  if (it != cache_.end()) return it->second;
  Rotation r{std::cos(yaw), std::sin(yaw)};
  Rotated out;
  out.polygon = geos_.own(GEOSGeom_transformXY_r(geos_.handle(), shapes_.shapes[row].polygon.get(), to_grasp_frame, &r),
                          "GEOSGeom_transformXY");
  out.prepared_polygon = geos_.prepare(out.polygon.get());
  out.boundary = geos_.own(GEOSBoundary_r(geos_.handle(), out.polygon.get()), "GEOSBoundary");
  out.prepared_boundary = geos_.prepare(out.boundary.get());
  return cache_.emplace(key, std::move(out)).first->second;
}

double PadDistance::signed_distance(const GEOSGeometry* pad, const Polygon2d& footprint, double yaw, std::size_t row) {
  if (footprint.size() != 4) throw InputError("signed_distance: a pad footprint has 4 corners, got " + std::to_string(footprint.size()));
  return signed_distance(pad, std::array<Eigen::Vector2d, 4>{footprint[0], footprint[1], footprint[2], footprint[3]}, yaw, row);
}

double PadDistance::signed_distance(const GEOSGeometry* pad, const std::array<Eigen::Vector2d, 4>& footprint, double yaw,
                                    std::size_t row) {
  const ObjectShape& object = shapes_.shapes[row];
  // Apart, the nearest points lie on the object's boundary; the prepared boundary answers
  // that faster than the prepared polygon (which re-tests containment).
  if (!geos_.intersects(object.prepared.get(), pad)) return geos_.distance(object.prepared_boundary.get(), pad);
  GEOSContextHandle_t h = geos_.handle();
  // In the grasp frame the pad is the axis-aligned box of its rotated corners.
  Rotation r{std::cos(yaw), std::sin(yaw)};
  std::array<Eigen::Vector2d, 4> local = footprint;
  Bounds box{INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (Eigen::Vector2d& p : local) {
    to_grasp_frame(&p.x(), &p.y(), &r);
    box.xmin = std::min(box.xmin, p.x()); box.ymin = std::min(box.ymin, p.y());
    box.xmax = std::max(box.xmax, p.x()); box.ymax = std::max(box.ymax, p.y());
  }
  const Rotated& obj = rotated(row, yaw);
  // GEOSClipByRect (3.11) fails on some valid multipolygons (GEOSMakeValid's repair of a
  // self-crossing contour) whose pieces meet the rectangle's corner: it builds a ring of 3
  // points and throws. The general overlay gives the same overlap region, slower.
  GEOSGeometry* clipped = GEOSClipByRect_r(h, obj.polygon.get(), box.xmin, box.ymin, box.xmax, box.ymax);
  if (!clipped) {
    GeometryPtr local_pad = pad_geometry(geos_, local);
    clipped = GEOSIntersection_r(h, obj.polygon.get(), local_pad.get());
    if (!clipped) {
      const std::string what = "GEOSIntersection (after GEOSClipByRect) of a pad and object " + std::to_string(shapes_.shapes[row].id);
      geos_.fail(what.c_str());
    }
  }
  GeometryPtr overlap = geos_.own(clipped, "GEOSClipByRect");
  GeometryPtr vertices = geos_.own(GEOSGeom_extractUniquePoints_r(h, overlap.get()), "GEOSGeom_extractUniquePoints");
  double depth = 0.0;
  // Overlap vertices inside the pad lie on the object's boundary: their depth is the distance
  // to the pad's sides, which for the axis-aligned pad box is its smallest coordinate margin.
  const int n = GEOSGetNumGeometries_r(h, vertices.get());
  for (int i = 0; i < n; ++i) {
    double x = 0, y = 0;
    const GEOSGeometry* v = GEOSGetGeometryN_r(h, vertices.get(), i);
    if (!GEOSGeomGetX_r(h, v, &x) || !GEOSGeomGetY_r(h, v, &y)) geos_.fail("GEOSGeomGetX/Y");
    depth = std::max(depth, std::min({x - box.xmin, box.xmax - x, y - box.ymin, box.ymax - y}));
  }
  // Pad corners inside the object: their depth is the GEOS distance to the object's boundary.
  for (const Eigen::Vector2d& c : local) {
    GeometryPtr corner = geos_.point(c.x(), c.y());
    if (geos_.intersects(obj.prepared_polygon.get(), corner.get()))
      depth = std::max(depth, geos_.distance(obj.prepared_boundary.get(), corner.get()));
  }
  return -depth;
}

}  // namespace pilegrasp::grasping::detail
