// §4.2: a parallel-line pattern over the top-view contour; pairs of intersections that close
// into material become finger positions.
#include "geos_util.hpp"

#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

namespace pilegrasp::grasping {

namespace {

/// One contour edge, with what does not depend on the pattern's direction.
struct Edge {
  std::uint32_t from = 0, to = 0;  ///< indices into the flattened vertex list
  Eigen::Vector2d outward;         ///< unit outward normal of the material
  double along_tolerance = 0.0;    ///< extent across the lines below which the edge runs along them
};

struct Hit {
  double t = 0.0;      ///< position along the line direction
  Eigen::Vector2d point;
  std::uint32_t edge = 0;
  bool closes_forward = false;   ///< a finger here pushes along +d into material (finger 1)
  bool closes_backward = false;  ///< a finger here pushes along -d into material (finger 2)
};

/// A pair of hits that becomes a hypothesis, kept until the count is known.
struct Pair {
  std::uint32_t first = 0, second = 0;  ///< indices into the angle-ordered hit list
  std::uint32_t angle = 0;
  double width = 0.0;
};

struct Buffers {
  std::vector<Eigen::Vector2d> vertices;  ///< every ring's vertices, outer first, then the holes
  std::vector<Edge> edges;
  std::vector<double> across_of;          ///< each vertex's offset across the current lines
  std::vector<long> line_at_or_after;     ///< each vertex's first line index k with s0 + k spacing >= its offset
  std::vector<double> line_offsets;        ///< the current direction's lines: offset across them
  std::vector<std::vector<Hit>> line_hits;  ///< the current direction's hits, one vector per line
  std::vector<Hit> hits;                  ///< every direction's hits, sorted along each line
  std::vector<Pair> pairs;                ///< hypotheses in output order
  void clear() {
    vertices.clear();
    edges.clear();
    hits.clear();
    pairs.clear();
  }
};

/// (A function, not a thread_local at the use: each access to a plugin's thread_local costs a
/// __tls_get_addr call.)
[[gnu::noinline]] Buffers& thread_buffers() {
  thread_local Buffers buffers;
  return buffers;
}

/// std::ceil(x) as an integer for |x| < 2^63, without the libm call (no SSE4.1 round in the
/// baseline x86-64 build): truncation rounds towards zero, so only a positive fraction needs +1.
long ceil_to_long(double x) {
  const long k = static_cast<long>(x);
  return static_cast<double>(k) < x ? k + 1 : k;
}

void check_object(const DetectedObject& object) {
  auto where = [&] { return "object " + std::to_string(object.id); };
  if (!std::isfinite(object.top_height_m) || object.top_height_m < 0)
    throw InputError(where() + ": top_height_m must be finite and >= 0, is " + std::to_string(object.top_height_m));
  if (std::isnan(object.volume_m3) || object.volume_m3 < 0 || std::isinf(object.volume_m3))
    throw InputError(where() + ": volume_m3 must be finite and >= 0, is " + std::to_string(object.volume_m3));
}

void check_options(const ParallelLinesOptions& o) {
  if (!(o.line_spacing > 0) || !std::isfinite(o.line_spacing))
    throw InputError("parallel_lines: line_spacing must be > 0, is " + std::to_string(o.line_spacing));
  if (!(o.angle_step_deg > 0) || !(o.angle_step_deg <= 180))
    throw InputError("parallel_lines: angle_step_deg must be in (0, 180], is " + std::to_string(o.angle_step_deg));
  if (!(o.object_density > 0))
    throw InputError("parallel_lines: object_density must be > 0, is " + std::to_string(o.object_density));
}

/// GEOS's orientation of a ring of the object's polygon (the coordinates it was built from,
/// so no second copy into a coordinate sequence). `ring` is null when GEOS failed to give it.
bool ring_is_ccw(const detail::Geos& geos, const GEOSGeometry* ring) {
  if (!ring) geos.fail("GEOSGetExteriorRing/GEOSGetInteriorRingN");
  const GEOSCoordSequence* seq = GEOSGeom_getCoordSeq_r(geos.handle(), ring);
  if (!seq) geos.fail("GEOSGeom_getCoordSeq");
  char ccw = 0;
  if (!GEOSCoordSeq_isCCW_r(geos.handle(), seq, &ccw)) geos.fail("GEOSCoordSeq_isCCW");
  return ccw != 0;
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

  // Working buffers kept per thread: their capacity carries over from one object to the next,
  // so a call allocates only its result.
  Buffers& buffers = thread_buffers();
  buffers.clear();
  std::vector<Eigen::Vector2d>& vertices = buffers.vertices;
  std::vector<Edge>& edges = buffers.edges;
  std::vector<double>& across_of = buffers.across_of;
  std::vector<long>& line_at_or_after = buffers.line_at_or_after;
  std::vector<double>& line_offsets = buffers.line_offsets;
  std::vector<std::vector<Hit>>& line_hits = buffers.line_hits;
  std::vector<Hit>& hits = buffers.hits;
  std::vector<Pair>& pairs = buffers.pairs;

  // Every ring's vertices in one list and its edges with their outward normals, which do not
  // depend on the pattern's direction.
  auto add_ring = [&](const Polygon2d& r, const GEOSGeometry* ring, bool is_hole) {
    std::size_t n = r.size();
    if (n >= 2 && r.front() == r.back()) --n;
    // Material lies left of a CCW outer ring and left of a CW hole, so outward is the right
    // normal in those cases and the left normal otherwise.
    const double outward_sign = (ring_is_ccw(geos, ring) != is_hole) ? 1.0 : -1.0;
    const auto first = static_cast<std::uint32_t>(vertices.size());
    vertices.insert(vertices.end(), r.begin(), r.begin() + static_cast<std::ptrdiff_t>(n));
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d edge = r[(i + 1) % n] - r[i];
      // An edge along the lines gives no crossing (its neighbours give the hits). cos(90 deg)
      // is 6e-17, not 0, so "along" means within 1e-12 rad, not exactly.
      edges.push_back(Edge{first + static_cast<std::uint32_t>(i), first + static_cast<std::uint32_t>((i + 1) % n),
                           outward_sign * Eigen::Vector2d(edge.y(), -edge.x()).normalized(), 1e-12 * edge.norm()});
    }
  };
  add_ring(object.polygon_m, GEOSGetExteriorRing_r(geos.handle(), shape.get()), false);
  for (std::size_t h = 0; h < object.holes_m.size(); ++h)
    add_ring(object.holes_m[h], GEOSGetInteriorRingN_r(geos.handle(), shape.get(), static_cast<int>(h)), true);

  const double step = options.angle_step_deg * std::numbers::pi / 180.0;
  const int n_angles = static_cast<int>(std::ceil(std::numbers::pi / step - 1e-9));
  across_of.resize(vertices.size());
  line_at_or_after.resize(vertices.size());
  for (int a = 0; a < n_angles; ++a) {
    const double theta = a * step;
    const Eigen::Vector2d d(std::cos(theta), std::sin(theta));    // line (closing) direction
    const Eigen::Vector2d across(-d.y(), d.x());                  // offset direction of the lines
    const double s0 = centroid.dot(across);                        // one line through the centroid
    double s_min = INFINITY, s_max = -INFINITY;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      across_of[i] = vertices[i].dot(across);
      line_at_or_after[i] = ceil_to_long((across_of[i] - s0) / options.line_spacing);
      s_min = std::min(s_min, across_of[i]); s_max = std::max(s_max, across_of[i]);
    }
    const long k_lo = static_cast<long>(std::floor((s_min - s0) / options.line_spacing));
    const long k_hi = static_cast<long>(std::ceil((s_max - s0) / options.line_spacing));
    const std::size_t n_lines = static_cast<std::size_t>(k_hi - k_lo + 1);
    if (line_hits.size() < n_lines) line_hits.resize(n_lines);
    for (std::size_t l = 0; l < n_lines; ++l) line_hits[l].clear();
    line_offsets.resize(n_lines);
    for (std::size_t l = 0; l < n_lines; ++l)
      line_offsets[l] = s0 + static_cast<double>(k_lo + static_cast<long>(l)) * options.line_spacing;

    for (std::uint32_t e = 0; e < edges.size(); ++e) {
      const Edge& edge = edges[e];
      const double sp = across_of[edge.from], sq = across_of[edge.to];
      const double lo = std::min(sp, sq), hi = std::max(sp, sq);
      if (!(hi - lo > edge.along_tolerance)) continue;
      // Which lines can meet this edge. Half-open [lo, hi) so a vertex on a line is counted
      // once when the contour crosses the line there (and 0 or 2 times when it only touches).
      // ceil((lo - s0) / spacing) is the lo end's per-vertex value (std::min's choice).
      const long k_first = line_at_or_after[sq < sp ? edge.to : edge.from];
      const long k_last = line_at_or_after[sp < sq ? edge.to : edge.from] - 1;
      const Eigen::Vector2d& p = vertices[edge.from];
      const Eigen::Vector2d& q = vertices[edge.to];
      const double along = edge.outward.dot(d);
      for (long k = std::max(k_first, k_lo); k <= std::min(k_last, k_hi); ++k) {
        const double line = line_offsets[static_cast<std::size_t>(k - k_lo)];
        if (line < lo || line >= hi) continue;
        // The crossing is where the edge's offset reaches the line's: a fraction in [0, 1] of
        // the way from p to q (line lies in [lo, hi), so the fraction's rounding cannot leave
        // the edge). A general segment intersection (GEOS's, with its robust orientation tests)
        // cost about a tenth of the whole grasp-stage time for this one interpolation.
        const Eigen::Vector2d c = p + ((line - sp) / (sq - sp)) * (q - p);
        line_hits[static_cast<std::size_t>(k - k_lo)].push_back(Hit{c.dot(d), c, e, along < 0, along > 0});
      }
    }

    for (std::size_t l = 0; l < n_lines; ++l) {
      std::vector<Hit>& on_line = line_hits[l];
      std::sort(on_line.begin(), on_line.end(), [](const Hit& x, const Hit& y) { return x.t < y.t; });
      const auto base = static_cast<std::uint32_t>(hits.size());
      hits.insert(hits.end(), on_line.begin(), on_line.end());
      for (std::size_t i = 0; i < on_line.size(); ++i) {
        if (!on_line[i].closes_forward) continue;
        for (std::size_t j = i + 1; j < on_line.size(); ++j) {
          if (!on_line[j].closes_backward) continue;
          const double width = on_line[j].t - on_line[i].t;
          if (!(width > 1e-9)) continue;  // a vertex counted twice, not a grasp
          pairs.push_back(Pair{base + static_cast<std::uint32_t>(i), base + static_cast<std::uint32_t>(j),
                               static_cast<std::uint32_t>(a), width});
        }
      }
    }
  }

  // Copies of one prototype with the per-object fields (value-initialising 224-byte elements
  // first zero-fills each with a slow rep stos).
  GraspHypothesis prototype;
  prototype.object_id = object.id;
  prototype.approach_height_m = grasp_z;
  prototype.object_centroid = centroid_3d;
  prototype.object_mass_kg = mass;
  std::vector<GraspHypothesis> out;
  out.reserve(pairs.size());
  for (std::size_t n = 0; n < pairs.size(); ++n) {
    const Hit& h1 = hits[pairs[n].first];
    const Hit& h2 = hits[pairs[n].second];
    const Eigen::Vector2d& u1 = edges[h1.edge].outward;
    const Eigen::Vector2d& u2 = edges[h2.edge].outward;
    GraspHypothesis& g = out.emplace_back(prototype);
    // The centre from the local positions, not from g's just-written ones: reading those back
    // as 16-byte pairs stalls on the 8-byte stores.
    const Eigen::Vector3d p1(h1.point.x(), h1.point.y(), grasp_z);
    const Eigen::Vector3d p2(h2.point.x(), h2.point.y(), grasp_z);
    g.index_in_object = static_cast<int>(n);
    g.contacts[0].position = p1;
    g.contacts[0].normal = Eigen::Vector3d(u1.x(), u1.y(), 0.0);
    g.contacts[1].position = p2;
    g.contacts[1].normal = Eigen::Vector3d(u2.x(), u2.y(), 0.0);
    g.width_m = pairs[n].width;
    g.yaw_rad = static_cast<int>(pairs[n].angle) * step;
    g.centre = 0.5 * (p1 + p2);
  }
  return out;
}

}  // namespace pilegrasp::grasping
