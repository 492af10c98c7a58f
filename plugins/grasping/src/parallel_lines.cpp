// §4.2: a parallel-line pattern over the top-view contour; pairs of intersections that close
// into material become finger positions.
#include "geos_util.hpp"

#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace pilegrasp::grasping {

namespace {

struct Hit {
  double t = 0.0;             ///< position along the line direction
  Eigen::Vector2d point;
  Eigen::Vector2d outward;    ///< unit outward normal of the material at the hit
};

struct Ring {
  const Polygon2d* vertices = nullptr;
  std::size_t size = 0;       ///< without a closing duplicate
  double outward_sign = 1.0;  ///< +1: outward = right of the edge direction
};

void check_object(const DetectedObject& object) {
  const std::string where = "object " + std::to_string(object.id);
  if (!std::isfinite(object.top_height_m) || object.top_height_m < 0)
    throw InputError(where + ": top_height_m must be finite and >= 0, is " + std::to_string(object.top_height_m));
  if (std::isnan(object.volume_m3) || object.volume_m3 < 0 || std::isinf(object.volume_m3))
    throw InputError(where + ": volume_m3 must be finite and >= 0, is " + std::to_string(object.volume_m3));
}

void check_options(const ParallelLinesOptions& o) {
  if (!(o.line_spacing > 0) || !std::isfinite(o.line_spacing))
    throw InputError("parallel_lines: line_spacing must be > 0, is " + std::to_string(o.line_spacing));
  if (!(o.angle_step_deg > 0) || !(o.angle_step_deg <= 180))
    throw InputError("parallel_lines: angle_step_deg must be in (0, 180], is " + std::to_string(o.angle_step_deg));
  if (!(o.object_density > 0))
    throw InputError("parallel_lines: object_density must be > 0, is " + std::to_string(o.object_density));
}

}  // namespace

std::vector<GraspHypothesis> sample_parallel_lines(const DetectedObject& object, const ParallelLinesOptions& options) {
  check_options(options);
  check_object(object);
  detail::Geos geos;
  const std::string where = "object " + std::to_string(object.id);
  detail::GeometryPtr shape = geos.polygon(object.polygon_m, object.holes_m, where);
  const double area = geos.area(shape.get());
  if (!(area > 0)) throw InputError(where + ": polygon_m has zero area");

  // Area centroid (holes subtracted) at half the object's top height: the index's mass centre.
  detail::GeometryPtr centroid_geom = geos.own(GEOSGetCentroid_r(geos.handle(), shape.get()), "GEOSGetCentroid");
  double cx = 0, cy = 0;
  if (!GEOSGeomGetX_r(geos.handle(), centroid_geom.get(), &cx) || !GEOSGeomGetY_r(geos.handle(), centroid_geom.get(), &cy))
    geos.fail("GEOSGeomGetX/Y");
  const Eigen::Vector2d centroid(cx, cy);
  const Eigen::Vector3d centroid_3d(cx, cy, 0.5 * object.top_height_m);
  // A segmenter that could not integrate heights reports 0: fall back to the prism estimate.
  const double volume = object.volume_m3 > 0 ? object.volume_m3 : area * object.top_height_m;
  const double mass = options.object_density * volume;
  const double grasp_z = std::max(options.min_finger_clearance, object.top_height_m - options.grasp_depth);

  std::vector<Ring> rings;
  auto add_ring = [&](const Polygon2d& r, bool is_hole) {
    std::size_t n = r.size();
    if (n >= 2 && r.front() == r.back()) --n;
    // Material lies left of a CCW outer ring and left of a CW hole, so outward is the right
    // normal in those cases and the left normal otherwise.
    const bool ccw = geos.ring_is_ccw(r);
    rings.push_back(Ring{&r, n, (ccw != is_hole) ? 1.0 : -1.0});
  };
  add_ring(object.polygon_m, false);
  for (const auto& h : object.holes_m) add_ring(h, true);

  std::vector<GraspHypothesis> out;
  std::size_t ring_vertices = 0;
  for (const Ring& r : rings) ring_vertices += r.size;
  out.reserve(std::min<std::size_t>(4 * ring_vertices, 4096));  // ~4 per vertex on the bench pile
  const double step = options.angle_step_deg * std::numbers::pi / 180.0;
  const int n_angles = static_cast<int>(std::ceil(std::numbers::pi / step - 1e-9));
  std::vector<std::vector<Hit>> lines;
  for (int a = 0; a < n_angles; ++a) {
    const double theta = a * step;
    const Eigen::Vector2d d(std::cos(theta), std::sin(theta));    // line (closing) direction
    const Eigen::Vector2d across(-d.y(), d.x());                  // offset direction of the lines
    const double s0 = centroid.dot(across);                        // one line through the centroid
    double s_min = INFINITY, s_max = -INFINITY, t_min = INFINITY, t_max = -INFINITY;
    for (const Ring& r : rings)
      for (std::size_t i = 0; i < r.size; ++i) {
        const Eigen::Vector2d& p = (*r.vertices)[i];
        s_min = std::min(s_min, p.dot(across)); s_max = std::max(s_max, p.dot(across));
        t_min = std::min(t_min, p.dot(d)); t_max = std::max(t_max, p.dot(d));
      }
    const long k_lo = static_cast<long>(std::floor((s_min - s0) / options.line_spacing));
    const long k_hi = static_cast<long>(std::ceil((s_max - s0) / options.line_spacing));
    // Cleared, not reassigned: the hit vectors keep their capacity from one angle to the next.
    const std::size_t n_lines = static_cast<std::size_t>(k_hi - k_lo + 1);
    if (lines.size() < n_lines) lines.resize(n_lines);
    for (auto& hits : lines) hits.clear();
    const double reach = 0.01 + options.line_spacing;  // line segment extends beyond the contour

    for (const Ring& r : rings) {
      for (std::size_t i = 0; i < r.size; ++i) {
        const Eigen::Vector2d& p = (*r.vertices)[i];
        const Eigen::Vector2d& q = (*r.vertices)[(i + 1) % r.size];
        const double sp = p.dot(across), sq = q.dot(across);
        const double lo = std::min(sp, sq), hi = std::max(sp, sq);
        const Eigen::Vector2d edge = q - p;
        // An edge along the lines gives no crossing (its neighbours give the hits). cos(90 deg)
        // is 6e-17, not 0, so "along" means within 1e-12 rad, not exactly.
        if (!(hi - lo > 1e-12 * edge.norm())) continue;
        const Eigen::Vector2d outward = r.outward_sign * Eigen::Vector2d(edge.y(), -edge.x()).normalized();
        // Which lines can meet this edge. Half-open [lo, hi) so a vertex on a line is counted
        // once when the contour crosses the line there (and 0 or 2 times when it only touches).
        const long k_first = static_cast<long>(std::ceil((lo - s0) / options.line_spacing));
        const long k_last = static_cast<long>(std::ceil((hi - s0) / options.line_spacing)) - 1;
        for (long k = std::max(k_first, k_lo); k <= std::min(k_last, k_hi); ++k) {
          const double s = s0 + static_cast<double>(k) * options.line_spacing;
          if (s < lo || s >= hi) continue;
          const Eigen::Vector2d a0 = s * across + (t_min - reach) * d;
          const Eigen::Vector2d a1 = s * across + (t_max + reach) * d;
          double x = 0, y = 0;
          const int found = GEOSSegmentIntersection_r(geos.handle(), a0.x(), a0.y(), a1.x(), a1.y(), p.x(), p.y(),
                                                      q.x(), q.y(), &x, &y);
          if (found == 0) geos.fail("GEOSSegmentIntersection");
          if (found != 1) continue;  // numerically just missed at an end of the edge
          const Eigen::Vector2d c(x, y);
          lines[static_cast<std::size_t>(k - k_lo)].push_back(Hit{c.dot(d), c, outward});
        }
      }
    }

    for (auto& hits : lines) {
      std::sort(hits.begin(), hits.end(), [](const Hit& l, const Hit& r) { return l.t < r.t; });
      for (std::size_t i = 0; i < hits.size(); ++i) {
        if (!(hits[i].outward.dot(d) < 0)) continue;  // finger 1 must push along +d into material
        for (std::size_t j = i + 1; j < hits.size(); ++j) {
          if (!(hits[j].outward.dot(d) > 0)) continue;  // finger 2 pushes along -d into material
          const double width = hits[j].t - hits[i].t;
          if (!(width > 1e-9)) continue;  // a vertex counted twice, not a grasp
          GraspHypothesis g;
          g.object_id = object.id;
          g.index_in_object = static_cast<int>(out.size());
          g.contacts[0].position = Eigen::Vector3d(hits[i].point.x(), hits[i].point.y(), grasp_z);
          g.contacts[0].normal = Eigen::Vector3d(hits[i].outward.x(), hits[i].outward.y(), 0.0);
          g.contacts[1].position = Eigen::Vector3d(hits[j].point.x(), hits[j].point.y(), grasp_z);
          g.contacts[1].normal = Eigen::Vector3d(hits[j].outward.x(), hits[j].outward.y(), 0.0);
          g.width_m = width;
          g.yaw_rad = theta;
          g.centre = 0.5 * (g.contacts[0].position + g.contacts[1].position);
          g.approach_height_m = grasp_z;
          g.object_centroid = centroid_3d;
          g.object_mass_kg = mass;
          out.push_back(std::move(g));
        }
      }
    }
  }
  return out;
}

}  // namespace pilegrasp::grasping
