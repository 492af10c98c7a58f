#include "scene_geometry.hpp"

#include "parallel.hpp"

#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/squared_distance_2.h>

#include <pilegrasp/grasping/reference.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>

namespace pilegrasp::grasping::detail {

namespace {
Bounds merge(const Bounds& a, const Bounds& b) {
#if defined(__SSE2__)
  Bounds out;
  _mm_storeu_pd(&out.xmin, min_as_std(_mm_loadu_pd(&a.xmin), _mm_loadu_pd(&b.xmin)));
  _mm_storeu_pd(&out.xmax, max_as_std(_mm_loadu_pd(&a.xmax), _mm_loadu_pd(&b.xmax)));
  return out;
#else
  return {std::min(a.xmin, b.xmin), std::min(a.ymin, b.ymin), std::max(a.xmax, b.xmax), std::max(a.ymax, b.ymax)};
#endif
}
}  // namespace

namespace {

bool in_material_by_rings(const ObjectSegments& shape, const Kernel::Point_2& p);

/// The smallest cell (m).
constexpr double kMinCell = 5e-4;

void build_material_grid(ObjectSegments& out, const Bounds& bounds) {
  ObjectSegments::MaterialGrid& grid = out.grid;
  const double extent = std::max(bounds.xmax - bounds.xmin, bounds.ymax - bounds.ymin);
  if (!(extent > 0) || !std::isfinite(extent) || out.segments.empty()) return;  // nx = 0: always ask CGAL
  const double cell = std::max(kMinCell, extent / kGridCells);
  grid.x0 = bounds.xmin - cell;  // one cell of margin on each side: the outside region touches every edge
  grid.y0 = bounds.ymin - cell;
  grid.inverse_cell = 1.0 / cell;
  grid.nx = static_cast<int>(std::ceil((bounds.xmax - grid.x0) * grid.inverse_cell)) + 1;
  grid.ny = static_cast<int>(std::ceil((bounds.ymax - grid.y0) * grid.inverse_cell)) + 1;
  const std::size_t nx = static_cast<std::size_t>(grid.nx);
  constexpr std::int8_t kUnknown = 2;
  grid.cells.assign(nx * static_cast<std::size_t>(grid.ny), kUnknown);
  // Cells a segment inflated by kGridSlack touches are left to CGAL (the slack is ~1e8 times
  // the rounding of a cell index, so no touched cell is missed).
  // Truncation instead of std::floor (a libm call in the baseline build): they differ only
  // below 0, where both clamp to 0.
  const auto clamp_index = [](double f, int n) { return std::clamp(static_cast<int>(f), 0, n - 1); };
  for (std::size_t k = 0; k < out.boxes.size(); ++k) {
    const Bounds& b = out.boxes[k];
    const int ix0 = clamp_index((b.xmin - kGridSlack - grid.x0) * grid.inverse_cell, grid.nx);
    const int ix1 = clamp_index((b.xmax + kGridSlack - grid.x0) * grid.inverse_cell, grid.nx);
    const int iy0 = clamp_index((b.ymin - kGridSlack - grid.y0) * grid.inverse_cell, grid.ny);
    const int iy1 = clamp_index((b.ymax + kGridSlack - grid.y0) * grid.inverse_cell, grid.ny);
    if (ix0 == ix1 || iy0 == iy1) {
      // One column or row of cells: the segment, connected, crosses every one of them.
      for (int iy = iy0; iy <= iy1; ++iy)
        std::fill_n(grid.cells.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(iy) * nx + static_cast<std::size_t>(ix0)),
                    ix1 - ix0 + 1, std::int8_t{-1});
      continue;
    }
    // A slanted segment misses some cells of its envelope: per row of cells, only those within
    // the slack of the x range the segment spans over the row's y band (its ends' x at the band's
    // edges, clamped to the segment) are left to CGAL. The slack is ~1e8 times the rounding of
    // these coordinates, so no cell the segment touches is missed.
    const Kernel::Point_2& a = out.segments[k].source();
    const Kernel::Point_2& e = out.segments[k].target();
    const double dx = e.x() - a.x(), dy = e.y() - a.y();
    const double cell = 1.0 / grid.inverse_cell;
    for (int iy = iy0; iy <= iy1; ++iy) {
      const double band_lo = std::max(b.ymin, grid.y0 + iy * cell - kGridSlack);
      const double band_hi = std::min(b.ymax, grid.y0 + (iy + 1) * cell + kGridSlack);
      // (A nearly horizontal segment spans the whole envelope in every row; below a slope of 1e-5
      // the rounding of t, magnified by dx / dy, could otherwise approach the slack.)
      double x_lo = b.xmin, x_hi = b.xmax;
      if (std::abs(dy) >= 1e-5 * std::abs(dx) && band_lo <= band_hi) {
        const double t0 = std::clamp((band_lo - a.y()) / dy, 0.0, 1.0), t1 = std::clamp((band_hi - a.y()) / dy, 0.0, 1.0);
        x_lo = std::min(a.x() + t0 * dx, a.x() + t1 * dx);
        x_hi = std::max(a.x() + t0 * dx, a.x() + t1 * dx);
      }
      const int from = std::max(ix0, clamp_index((x_lo - kGridSlack - grid.x0) * grid.inverse_cell, grid.nx));
      const int to = std::min(ix1, clamp_index((x_hi + kGridSlack - grid.x0) * grid.inverse_cell, grid.nx));
      if (from <= to)
        std::fill_n(grid.cells.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(iy) * nx + static_cast<std::size_t>(from)),
                    to - from + 1, std::int8_t{-1});
    }
  }
  // Runs of other cells along a row share one answer (touching cells with no boundary between
  // them), and so does a run touching a run of the row below: that run's answer, else CGAL at the
  // centre of the run's first cell.
  for (std::size_t y = 0; y < static_cast<std::size_t>(grid.ny); ++y) {
    std::int8_t* row = grid.cells.data() + y * nx;
    const std::int8_t* below = y > 0 ? row - nx : nullptr;
    for (std::size_t x = 0; x < nx;) {
      if (row[x] != kUnknown) {
        ++x;
        continue;
      }
      std::size_t end = x;
      std::int8_t answer = -1;
      for (; end < nx && row[end] == kUnknown; ++end)
        if (answer < 0 && below && below[end] >= 0) answer = below[end];
      if (answer < 0) {
        const double cx = grid.x0 + (static_cast<double>(x) + 0.5) / grid.inverse_cell;
        const double cy = grid.y0 + (static_cast<double>(y) + 0.5) / grid.inverse_cell;
        answer = in_material_by_rings(out, Kernel::Point_2(cx, cy)) ? 1 : 0;
      }
      std::fill(row + x, row + end, answer);
      x = end;
    }
  }
}

}  // namespace

ObjectSegments object_segments(const ObjectShape& shape) {
  ObjectSegments out;
  for (const auto& chunk : shape.chunks) {
    out.first.push_back(out.segments.size());
    for (std::size_t k = 0; k + 1 < chunk.vertices.size(); ++k) {
      const Eigen::Vector2d& a = chunk.vertices[k];
      const Eigen::Vector2d& b = chunk.vertices[k + 1];
      out.segments.emplace_back(Kernel::Point_2(a.x(), a.y()), Kernel::Point_2(b.x(), b.y()));
      out.boxes.push_back(segment_bounds(a, b));
    }
  }
  out.first.push_back(out.segments.size());
  for (std::size_t c = 0; c < shape.chunks.size(); c += kGroupChunks) {
    Bounds gb = shape.chunks[c].bounds;
    for (std::size_t e = c + 1; e < std::min(shape.chunks.size(), c + kGroupChunks); ++e) gb = merge(gb, shape.chunks[e].bounds);
    out.group_boxes.push_back(gb);
  }
  for (const auto& ring : shape.rings) {
    auto& r = out.rings.emplace_back();
    for (std::size_t k = 0; k + 1 < ring.size(); ++k) r.emplace_back(ring[k].x(), ring[k].y());
    out.ring_bounds.push_back(Bounds::of(ring));
  }
  build_material_grid(out, shape.bounds);
  return out;
}

namespace {
/// The material grid's answer at p: 1 material, 0 outside, -1 not known there (ask the rings).
std::int8_t grid_answer(const ObjectSegments& shape, const Kernel::Point_2& p) {
  const ObjectSegments::MaterialGrid& grid = shape.grid;
  if (grid.nx == 0) return -1;
  const double fx = (p.x() - grid.x0) * grid.inverse_cell, fy = (p.y() - grid.y0) * grid.inverse_cell;
  // Outside the grid (which covers every ring's envelope) a point is outside every ring.
  if (!((fx >= 0) & (fy >= 0) & (fx < grid.nx) & (fy < grid.ny))) return 0;
  return grid.cells[static_cast<std::size_t>(static_cast<int>(fy)) * static_cast<std::size_t>(grid.nx) +
                    static_cast<std::size_t>(static_cast<int>(fx))];
}
}  // namespace

bool in_material(const ObjectSegments& shape, const Kernel::Point_2& p) {
  const std::int8_t known = grid_answer(shape, p);
  if (known >= 0) return known == 1;
  return in_material_by_rings(shape, p);
}

namespace {

bool in_material_by_rings(const ObjectSegments& shape, const Kernel::Point_2& p) {
  bool inside = false;
  for (std::size_t r = 0; r < shape.rings.size(); ++r) {
    const auto& ring = shape.rings[r];
    const Bounds& b = shape.ring_bounds[r];
    // Outside the ring's envelope CGAL would answer "outside" from coordinate comparisons alone.
    if (ring.size() < 3 || p.x() < b.xmin || p.x() > b.xmax || p.y() < b.ymin || p.y() > b.ymax) continue;
    const CGAL::Bounded_side side = CGAL::bounded_side_2(ring.begin(), ring.end(), p, Kernel());
    if (side == CGAL::ON_BOUNDARY) return true;
    if (side == CGAL::ON_BOUNDED_SIDE) inside = !inside;
  }
  return inside;
}

}  // namespace

namespace {


constexpr Bounds kEmptyBounds{INFINITY, INFINITY, -INFINITY, -INFINITY};

/// Appends `shape`'s envelopes in frame `f` to f's storage; returns where they start there
/// (the views are set once every shape is in, as the buffers may still grow until then).
struct ShapeFrameExtent {
  Bounds all;
  std::size_t chunks, segments, groups, starts;  ///< offsets into f.bounds (the first three) and f.starts
  std::size_t n_chunks, n_segments, n_groups;
};

ShapeFrameExtent append_shape_frame(const ObjectShape& shape, GraspFrame& f) {
  ShapeFrameExtent out{};
  out.all = kEmptyBounds;
  std::vector<Bounds>& bounds = f.bounds;
  // Segments first, then the chunks' envelopes (merged from them), then the groups'.
  out.segments = bounds.size();
  out.starts = f.starts.size();
  for (const auto& chunk : shape.chunks) {
    Eigen::Vector2d prev = f.local(chunk.vertices.front());
    for (std::size_t k = 1; k < chunk.vertices.size(); ++k) {
      const Eigen::Vector2d next = f.local(chunk.vertices[k]);
      bounds.push_back(segment_bounds(prev, next));
      f.starts.push_back(prev);
      prev = next;
    }
  }
  out.n_segments = bounds.size() - out.segments;
  out.chunks = bounds.size();
  std::size_t k = out.segments;
  for (const auto& chunk : shape.chunks) {
    Bounds cb = kEmptyBounds;
    for (std::size_t e = 1; e < chunk.vertices.size(); ++e) cb = merge(cb, bounds[k++]);
    bounds.push_back(cb);
    out.all = merge(out.all, cb);
  }
  out.n_chunks = shape.chunks.size();
  out.groups = bounds.size();
  for (std::size_t c = 0; c < out.n_chunks; c += kGroupChunks) {
    Bounds gb = kEmptyBounds;
    for (std::size_t e = c; e < std::min(out.n_chunks, c + kGroupChunks); ++e) gb = merge(gb, bounds[out.chunks + e]);
    bounds.push_back(gb);
  }
  out.n_groups = bounds.size() - out.groups;
  return out;
}

/// Every shape's envelopes in frame `f` (x along the closing direction).
void fill_frame(GraspFrame& f, const std::vector<ObjectShape>& shapes) {
  std::size_t n_bounds = 0, n_starts = 0;
  for (const auto& shape : shapes) {
    std::size_t n_segments = 0;
    for (const auto& chunk : shape.chunks) n_segments += chunk.vertices.size() - 1;
    n_bounds += n_segments + shape.chunks.size() + (shape.chunks.size() + kGroupChunks - 1) / kGroupChunks;
    n_starts += n_segments;
  }
  f.bounds.reserve(n_bounds);
  f.starts.reserve(n_starts);
  std::vector<ShapeFrameExtent> extents;
  extents.reserve(shapes.size());
  for (const auto& shape : shapes) extents.push_back(append_shape_frame(shape, f));
  const std::span<const Bounds> bounds(f.bounds);
  const std::span<const Eigen::Vector2d> starts(f.starts);
  f.shapes.reserve(shapes.size());
  for (const ShapeFrameExtent& e : extents)
    f.shapes.push_back({e.all, bounds.subspan(e.chunks, e.n_chunks), bounds.subspan(e.segments, e.n_segments),
                        starts.subspan(e.starts, e.n_segments), bounds.subspan(e.groups, e.n_groups)});
}

GraspFrame rotation(double yaw) {
  GraspFrame f;
  f.c = std::cos(yaw);
  f.s = std::sin(yaw);
  return f;
}

thread_local int builds_on_this_thread = 0;

// GEOS contexts and prepared geometries are not to be used by two threads at once; the rare
// GEOS fallback of pad_overlaps (the parallel filter and ranker) takes this lock.
std::mutex geos_fallback_mutex;

}  // namespace

PadFootprint pad_footprint(const std::array<Eigen::Vector2d, 4>& corners, double c, double s) {
  PadFootprint p;
  p.corners = &corners;
  p.table = Bounds::of(corners);
  p.c = c;
  p.s = s;
  for (std::size_t k = 0; k < 4; ++k) p.corners_local[k] = rotate_into(corners[k].x(), corners[k].y(), c, s);
  p.local = Bounds::of(p.corners_local);
  return p;
}

bool pad_overlaps(const Geos& geos, const PadFootprint& pad, const ObjectShape& shape, const ObjectSegments& segments,
                  std::array<std::int8_t, 4>* corner_in_material) {
  if (corner_in_material) corner_in_material->fill(-1);
  if (gap2(pad.table, shape.bounds) > 0) return false;
  constexpr double slack2 = kBoundSlack * kBoundSlack;
  const Bounds& box = pad.local;
  const Bounds inner{box.xmin + kBoundSlack, box.ymin + kBoundSlack, box.xmax - kBoundSlack, box.ymax - kBoundSlack};
  const auto local = [&](const Kernel::Point_2& p) {
    return rotate_into(p.x(), p.y(), pad.c, pad.s);
  };
  // Boundary segments whose envelope comes within the slack of the pad: only these can meet it.
  // Culled by table-frame envelopes (exact: disjoint envelopes cannot touch), then by the
  // segment's grasp-frame envelope, where the pad is its own. Few per pad, so a small fixed
  // buffer; more than that goes straight to GEOS.
  constexpr std::size_t kMaxNear = 64;
  // Left uninitialised, filled up to n_near (an array of Bounds, with its member initialisers,
  // cost more to construct than the search).
  std::array<std::size_t, kMaxNear> near_segment;
  std::array<std::array<double, 4>, kMaxNear> near_local;
  std::size_t n_near = 0;
  bool too_many = false;
  for (std::size_t c = 0; c < shape.chunks.size(); ++c) {
    if (c % kGroupChunks == 0 && gap2(pad.table, segments.group_boxes[c / kGroupChunks]) > 0) {
      c += kGroupChunks - 1;
      continue;
    }
    if (gap2(pad.table, shape.chunks[c].bounds) > 0) continue;
    for (std::size_t k = segments.first[c]; k < segments.first[c + 1]; ++k) {
      if (gap2(pad.table, segments.boxes[k]) > 0) continue;
      const Eigen::Vector2d a = local(segments.segments[k].source()), b = local(segments.segments[k].target());
      const Bounds sb = segment_bounds(a, b);
      if (gap2(box, sb) > slack2) continue;
      // A vertex deeper than the slack inside the pad: they overlap (GEOS agrees; rounding
      // moves the rotated vertex by ~1e-16 m). Every ring vertex starts a segment, and a vertex
      // inside the pad puts that segment's envelope on the pad's.
      if (a.x() > inner.xmin && a.x() < inner.xmax && a.y() > inner.ymin && a.y() < inner.ymax) return true;
      if (n_near < kMaxNear) {
        near_segment[n_near] = k;
        near_local[n_near++] = {sb.xmin, sb.ymin, sb.xmax, sb.ymax};
      } else {
        too_many = true;
      }
    }
  }
  // A corner farther than the slack from every boundary segment: CGAL's point-in-polygon
  // answers exactly there (coordinate comparisons, or, for an edge whose envelope holds the
  // point and so whose nearest point to it is not an end, an orientation of magnitude >= the
  // slack times the edge length), and with no segment near the pad the corner's answer is the
  // pad's. The segments not near the pad are farther than the slack from all of it.
  if (!too_many) {
    int outside = 0;  // corners found clear and outside the material
    for (std::size_t corner = 0; corner < 4; ++corner) {
      const Eigen::Vector2d& corner_local = pad.corners_local[corner];
      const Eigen::Vector2d& c = (*pad.corners)[corner];
      const Kernel::Point_2 p(c.x(), c.y());
      bool clear = true;
      for (std::size_t i = 0; i < n_near && clear; ++i)
        clear = point_gap2(corner_local, Bounds{near_local[i][0], near_local[i][1], near_local[i][2], near_local[i][3]}) > slack2 ||
                CGAL::squared_distance(p, segments.segments[near_segment[i]]) > 4 * slack2;
      if (!clear) continue;
      const bool inside = in_material(segments, p);
      if (corner_in_material) (*corner_in_material)[corner] = inside ? 1 : 0;
      if (inside) return true;
      if (n_near == 0) return false;  // boundaries apart and the pad outside: no overlap
      ++outside;
    }
    // Every near segment farther than twice the slack from the pad's sides (CGAL segment
    // distances; a crossing double arithmetic could miss lies within rounding of an end, so
    // would show as a tiny distance): the boundaries do not meet and no object vertex is in the
    // pad, so the pad overlaps only if it lies in the material, and its corners were all found
    // outside above.
    const auto& c = *pad.corners;
    const std::array<Kernel::Segment_2, 4> sides{
        Kernel::Segment_2({c[0].x(), c[0].y()}, {c[1].x(), c[1].y()}), Kernel::Segment_2({c[1].x(), c[1].y()}, {c[2].x(), c[2].y()}),
        Kernel::Segment_2({c[2].x(), c[2].y()}, {c[3].x(), c[3].y()}), Kernel::Segment_2({c[3].x(), c[3].y()}, {c[0].x(), c[0].y()})};
    bool apart = outside == 4;
    for (std::size_t i = 0; i < n_near && apart; ++i)
      for (const Kernel::Segment_2& side : sides)
        if (!(CGAL::squared_distance(side, segments.segments[near_segment[i]]) > 4 * slack2)) {
          apart = false;
          break;
        }
    if (apart) return false;
  }
  const std::lock_guard<std::mutex> lock(geos_fallback_mutex);
  const GeometryPtr pad_geometry_here = pad_geometry(geos, *pad.corners);
  return geos.intersects(shape.prepared.get(), pad_geometry_here.get());
}

bool polygons_within(const ObjectShape& a, const ObjectSegments& a_segments, const ObjectShape& b,
                     const ObjectSegments& b_segments, double distance) {
  const double d2 = distance * distance;
  if (gap2(a.bounds, b.bounds) > d2) return false;
  for (std::size_t ca = 0; ca < a.chunks.size(); ++ca) {
    if (gap2(a.chunks[ca].bounds, b.bounds) > d2) continue;
    for (std::size_t ka = a_segments.first[ca]; ka < a_segments.first[ca + 1]; ++ka) {
      const Bounds& box_a = a_segments.boxes[ka];
      if (gap2(box_a, b.bounds) > d2) continue;
      for (std::size_t cb = 0; cb < b.chunks.size(); ++cb) {
        if (cb % kGroupChunks == 0 && gap2(box_a, b_segments.group_boxes[cb / kGroupChunks]) > d2) {
          cb += kGroupChunks - 1;
          continue;
        }
        if (gap2(box_a, b.chunks[cb].bounds) > d2) continue;
        for (std::size_t kb = b_segments.first[cb]; kb < b_segments.first[cb + 1]; ++kb)
          if (!(gap2(box_a, b_segments.boxes[kb]) > d2) &&
              CGAL::squared_distance(a_segments.segments[ka], b_segments.segments[kb]) <= d2)
            return true;
      }
    }
  }
  // No boundaries within the distance: the polygons are apart unless one lies in the other.
  if (a_segments.rings.empty() || b_segments.rings.empty() || a_segments.rings[0].empty() || b_segments.rings[0].empty())
    return false;
  return in_material(a_segments, b_segments.rings[0][0]) || in_material(b_segments, a_segments.rings[0][0]);
}

bool deep_in_material(const ObjectShape& shape, const ObjectSegments& segments, const Eigen::Vector2d& p, double depth) {
  const Kernel::Point_2 point(p.x(), p.y());
  const double depth2 = depth * depth;
  // Where the grid does not know the answer a boundary segment passes near: the nearness test
  // first, which usually ends it, before the rings are asked.
  const std::int8_t known = grid_answer(segments, point);
  if (known == 0) return false;
  for (std::size_t c = 0; c < shape.chunks.size(); ++c) {
    if (c % kGroupChunks == 0 && point_gap2(p, segments.group_boxes[c / kGroupChunks]) >= depth2) {
      c += kGroupChunks - 1;
      continue;
    }
    if (point_gap2(p, shape.chunks[c].bounds) >= depth2) continue;
    for (std::size_t k = segments.first[c]; k < segments.first[c + 1]; ++k)
      if (!(point_gap2(p, segments.boxes[k]) >= depth2) && CGAL::squared_distance(point, segments.segments[k]) < depth2)
        return false;
  }
  return known == 1 || in_material_by_rings(segments, point);
}

SceneGeometry::SceneGeometry(const Scene& scene) {
  const std::size_t n = scene.objects.size();
  key_.reserve(n);
  for (const auto& o : scene.objects) key_.push_back({o.id, o.top_height_m, o.polygon_m, o.holes_m});
  contexts_.resize(n);
  for (auto& context : contexts_) context = std::make_unique<Geos>();
  shapes_.shapes.resize(n);
  segments_.resize(n);
  std::vector<std::exception_ptr> errors(n);
  for_each_block(n, [&](std::size_t i) {
    try {
      shapes_.shapes[i] = make_object_shape(*contexts_[i], scene.objects[i]);
      segments_[i] = object_segments(shapes_.shapes[i]);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  // make_scene_shapes's order: object i's id is checked against the ones before it, then its shape.
  for (std::size_t i = 0; i < n; ++i) {
    check_new_id(scene, i);
    if (errors[i]) std::rethrow_exception(errors[i]);
  }
  shapes_.gap = bounds_gaps(shapes_.shapes);
}

bool SceneGeometry::built_from(const Scene& scene) const {
  if (scene.objects.size() != key_.size()) return false;
  for (std::size_t i = 0; i < key_.size(); ++i) {
    const DetectedObject& o = scene.objects[i];
    const ObjectKey& k = key_[i];
    // Bitwise equality of the inputs (NaN never matches, so such a scene is rebuilt and rejected).
    if (o.id != k.id || !(o.top_height_m == k.top_height) || o.polygon_m != k.outer || o.holes_m != k.holes) return false;
  }
  return true;
}

GraspFrame SceneGeometry::frame(double yaw) const {
  GraspFrame f = rotation(yaw);
  fill_frame(f, shapes_.shapes);
  return f;
}

namespace {
// One slot per thread: GEOS prepared geometries build their indexes lazily and are not to be
// shared between threads; the filter and the ranker of one plan run on the same thread.
thread_local std::shared_ptr<SceneGeometry> last;
}  // namespace

std::shared_ptr<SceneGeometry> scene_geometry(const Scene& scene) {
  if (!last || !last->built_from(scene)) {
    last.reset();  // free the previous frame's geometry before building the next
    last = std::make_shared<SceneGeometry>(scene);
    ++builds_on_this_thread;
  }
  return last;
}

void release_scene_geometry() { last.reset(); }

std::vector<bool> in_material(const DetectedObject& object, const std::vector<Eigen::Vector2d>& points, bool grid) {
  const Geos geos;
  const ObjectSegments segments = object_segments(make_object_shape(geos, object));
  std::vector<bool> out;
  out.reserve(points.size());
  for (const Eigen::Vector2d& p : points)
    out.push_back(grid ? in_material(segments, Kernel::Point_2(p.x(), p.y()))
                       : in_material_by_rings(segments, Kernel::Point_2(p.x(), p.y())));
  return out;
}

int scene_geometry_builds() { return builds_on_this_thread; }

}  // namespace pilegrasp::grasping::detail
