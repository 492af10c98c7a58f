// §4.3 filters: stroke, finger collision with neighbours, reachability, friction cone.
#include "parallel.hpp"
#include "scene_geometry.hpp"

#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/grasping/reference.hpp>
#include <pilegrasp/planner.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <charconv>
#include <system_error>
#include <numbers>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

namespace pilegrasp::grasping {

namespace {

// Fixed-point text as printf's "%.Nf" gives it (detail::write_fixed).
std::string fixed(double v, int precision) {
  char buf[32];
  return {buf, detail::write_fixed(buf, v, precision)};
}

std::string metres(double v) { return fixed(v, 4); }

/// The pieces joined with one allocation (a chain of + allocates at each step).
std::string joined(std::initializer_list<std::string_view> pieces) {
  std::size_t length = 0;
  for (const std::string_view p : pieces) length += p.size();
  std::string out;
  out.reserve(length);
  for (const std::string_view p : pieces) out += p;
  return out;
}

std::string degrees(double rad) { return fixed(rad * 180.0 / std::numbers::pi, 1); }

double checked_own_tolerance(const FingerCollisionOptions& options) {
  const double t = options.own_object_tolerance;
  if (!(t >= 0) || !std::isfinite(t))
    throw InputError("finger_collision: own_object_tolerance must be finite and >= 0, is " + std::to_string(t));
  return t;
}

// The depth itself is the interference ranker's business (it scores these too); computing it
// here would double the cost of every collision.
// (One allocation: a thousand pads per plan land on something.)
std::string collision_reason(int finger, bool own_object, int object_id) {
  constexpr std::string_view head = "finger_collision: finger ", own = " overlaps its own object ", other = " overlaps object ";
  std::array<char, 96> buf;
  char* end = std::copy(head.begin(), head.end(), buf.data());
  end = std::to_chars(end, end + 12, finger + 1).ptr;
  const std::string_view middle = own_object ? own : other;
  end = std::copy(middle.begin(), middle.end(), end);
  end = std::to_chars(end, end + 12, object_id).ptr;
  return std::string(buf.data(), end);
}

}  // namespace

char* detail::write_fixed(char* out, double v, int precision) {
  constexpr std::array<double, 7> kScale{1, 10, 100, 1e3, 1e4, 1e5, 1e6};
  const double magnitude = std::abs(v);
  if (precision < 0 || precision > 6 || !(magnitude < 1e9)) {
    const std::to_chars_result fixed_text = std::to_chars(out, out + 31, v, std::chars_format::fixed, precision);
    if (fixed_text.ec == std::errc()) return fixed_text.ptr;
    return std::to_chars(out, out + 31, v).ptr;  // too long for fixed-point text (|v| >~ 1e24): shortest form
  }
  if (std::signbit(v)) *out++ = '-';
  // n: the integer nearest to magnitude * scale, exactly. llround's candidate may be one off (the
  // product is rounded); fma(magnitude, scale, -(n +- 0.5)) has the sign of the exact difference
  // (one rounding keeps a sign; n +- 0.5 < 2^53 is exact), so it moves n to the right one, and
  // is 0 only at an exact tie, which goes to the even neighbour.
  const double scale = kScale[static_cast<std::size_t>(precision)];
  long long n = std::llround(magnitude * scale);
  for (int step = 0; step < 2; ++step) {
    const double below = std::fma(magnitude, scale, -(static_cast<double>(n) - 0.5));
    const double above = std::fma(magnitude, scale, -(static_cast<double>(n) + 0.5));
    if (below < 0 || (below == 0 && n % 2 != 0)) --n;
    else if (above > 0 || (above == 0 && n % 2 != 0)) ++n;
    else break;
  }
  const auto unit = static_cast<long long>(scale);
  out = std::to_chars(out, out + 16, n / unit).ptr;
  if (precision > 0) {
    *out++ = '.';
    long long fraction = n % unit;
    for (int d = precision - 1; d >= 0; --d) {
      out[d] = static_cast<char>('0' + fraction % 10);
      fraction /= 10;
    }
    out += precision;
  }
  return out;
}

int apply_stroke_filter(const GripperDescription& gripper, std::vector<GraspHypothesis>& hypotheses) {
  const std::string max_text = metres(gripper.max_stroke) + " m";
  const std::string min_text = metres(gripper.min_stroke) + " m";
  const std::string clearance_text = metres(gripper.approach_clearance);
  return detail::reject_in_runs(hypotheses, [&](const GraspHypothesis& g, std::size_t) -> std::string {
    if (g.width_m > gripper.max_stroke) return joined({"stroke: width ", metres(g.width_m), " m exceeds max_stroke ", max_text});
    // The pads would stop short of their placement and land on the object's own rim
    // (measured: the tape roll grasped across its outer diameter).
    if (opening_width(g, gripper) > gripper.max_stroke)
      return joined({"stroke: width ", metres(g.width_m), " m plus approach_clearance ", clearance_text,
                     " m each side exceeds max_stroke ", max_text});
    if (g.width_m < gripper.min_stroke) return joined({"stroke: width ", metres(g.width_m), " m is below min_stroke ", min_text});
    return {};
  });
}

detail::PadCorners detail::pad_corners(const GraspHypothesis& grasp, const GripperDescription& gripper) {
  return pad_corners(grasp, gripper, std::cos(grasp.yaw_rad), std::sin(grasp.yaw_rad));
}

detail::PadCorners detail::pad_corners(const GraspHypothesis& grasp, const GripperDescription& gripper, double c, double s,
                                       double inset) {
  const Eigen::Vector2d d(c, s);
  const Eigen::Vector2d across(-d.y(), d.x());
  const double half_w = 0.5 * gripper.finger_width - inset;
  const double near = gripper.approach_clearance + inset;
  // Out to where the opened finger's outer face descends (opening_margin beyond the placement).
  const double far = gripper.approach_clearance + gripper.opening_margin + gripper.finger_thickness - inset;
  const Eigen::Vector2d c1 = grasp.contacts[0].position.head<2>();
  const Eigen::Vector2d c2 = grasp.contacts[1].position.head<2>();
  // Pad 1 lies behind contact 1 (towards -d), pad 2 beyond contact 2 (towards +d); both
  // listed counter-clockwise in the (d, across) frame, which is right-handed.
  return {{{c1 - far * d - half_w * across, c1 - near * d - half_w * across, c1 - near * d + half_w * across,
            c1 - far * d + half_w * across},
           {c2 + near * d - half_w * across, c2 + far * d - half_w * across, c2 + far * d + half_w * across,
            c2 + near * d + half_w * across}}};
}

bool detail::pad_inset_leaves_area(const GripperDescription& gripper, double inset) {
  return inset < 0.5 * gripper.finger_width && inset < 0.5 * (gripper.opening_margin + gripper.finger_thickness);
}

FingerPads finger_pads(const GraspHypothesis& grasp, const GripperDescription& gripper) {
  const detail::PadCorners corners = detail::pad_corners(grasp, gripper);
  FingerPads pads;
  for (std::size_t f = 0; f < 2; ++f) pads.footprints[f].assign(corners[f].begin(), corners[f].end());
  pads.bottom_z = grasp.approach_height_m;
  return pads;
}

int apply_finger_collision_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                  const FingerCollisionOptions& options) {
  const double own_tolerance = checked_own_tolerance(options);
  // The frame's geometry, shared with the interference ranker (built once per scene).
  const std::shared_ptr<detail::SceneGeometry> geometry = detail::scene_geometry(scene);
  const detail::Geos& geos = geometry->geos();
  const detail::SceneShapes& shapes = geometry->shapes();
  const double reach = detail::pad_reach(scene.gripper);
  // The own-object test: the pads inset by the tolerance, then the pads' corners (see the
  // reference path); no inset pad is left of a tolerance of half a pad side or more.
  const bool own_pads_exist = detail::pad_inset_leaves_area(scene.gripper, own_tolerance);
  // Per object, the objects a pad of its grasps can touch at all: a pad point is within
  // `reach` of the contact, so farther objects need no query.
  std::vector<std::vector<std::size_t>> candidates(shapes.shapes.size());
  for (std::size_t i = 0; i < shapes.shapes.size(); ++i)
    for (std::size_t j = 0; j < shapes.shapes.size(); ++j)
      if (i == j ? options.include_own_object : shapes.gap[i][j] <= reach) candidates[i].push_back(j);
  // Rows first (an unknown object id is reported for the first hypothesis that has it); then
  // the pads, block by block in parallel, each block writing only its hypotheses.
  const std::vector<std::size_t> rows =
      detail::object_rows(shapes, hypotheses, "finger_collision", [](const GraspHypothesis& g) { return g.rejected(); });
  return detail::reject_in_runs(hypotheses, detail::run_direction, [&](const GraspHypothesis& g, std::size_t h,
                                                                       const detail::RunDirection& direction) -> std::string {
    const std::size_t row = rows[h];
    if (candidates[row].empty()) return {};
    const double c = direction.c, s = direction.s;
    const detail::PadCorners pads = detail::pad_corners(g, scene.gripper, c, s);
    std::optional<detail::PadCorners> own_pads;  // built when a pad is first tested against its own object
    const double bottom_z = g.approach_height_m;
    for (int f = 0; f < 2; ++f) {
      const detail::PadFootprint footprint = detail::pad_footprint(pads[static_cast<std::size_t>(f)], c, s);
      for (const std::size_t j : candidates[row]) {
        const detail::ObjectShape& object = shapes.shapes[j];
        if (!(object.top_height > bottom_z)) continue;  // the pad passes above it
        if (detail::gap2(footprint.table, object.bounds) > 0) continue;
        const detail::ObjectSegments& segments = geometry->segments()[j];
        if (j != row || own_tolerance == 0) {
          if (detail::pad_overlaps(geos, footprint, object, segments)) return collision_reason(f, j == row, object.id);
          continue;
        }
        if (own_pads_exist) {
          if (!own_pads) own_pads = detail::pad_corners(g, scene.gripper, c, s, own_tolerance);
          const detail::PadFootprint own_footprint = detail::pad_footprint((*own_pads)[static_cast<std::size_t>(f)], c, s);
          if (detail::pad_overlaps(geos, own_footprint, object, segments)) return collision_reason(f, true, object.id);
        }
        for (const Eigen::Vector2d& corner : pads[static_cast<std::size_t>(f)])
          if (detail::deep_in_material(object, segments, corner, own_tolerance)) return collision_reason(f, true, object.id);
      }
    }
    return {};
  });
}

int detail::apply_finger_collision_filter_reference(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                                                    const FingerCollisionOptions& options) {
  detail::Geos geos;
  const detail::SceneShapes shapes = detail::make_scene_shapes(geos, scene);
  const double reach = detail::pad_reach(scene.gripper);
  // Per object, the objects a pad of its grasps can touch at all: a pad point is within
  // `reach` of the contact, so farther objects need no GEOS query.
  const double own_tolerance = checked_own_tolerance(options);
  // The own-object test with a tolerance t: the pad lands on the grasped object where the object
  // reaches more than t into it (its polygon meets the pad with every side moved inwards by t) or
  // where a corner of the pad lies in the object more than t from its contour (a side crossing
  // the pad obliquely cuts off little more than a corner, which the inset pad misses). Contour
  // detail shallower than t (the segmentation's staircase along straight sides, mask noise) is
  // not a bulge the pad lands on, while real bulges (a disc's rim beside an off-centre chord, a
  // ring's wall, an oblique side under a corner) are. No inset pad is left of a tolerance of
  // half a pad side or more; the corners are still tested.
  const bool own_pads_exist = detail::pad_inset_leaves_area(scene.gripper, own_tolerance);
  std::vector<std::vector<std::size_t>> candidates(shapes.shapes.size());
  for (std::size_t i = 0; i < shapes.shapes.size(); ++i)
    for (std::size_t j = 0; j < shapes.shapes.size(); ++j)
      if (i == j ? options.include_own_object : shapes.gap[i][j] <= reach) candidates[i].push_back(j);
  int rejected = 0;
  for (auto& g : hypotheses) {
    if (g.rejected()) continue;
    const std::size_t row = shapes.row(g.object_id, "finger_collision", g.index_in_object);
    if (candidates[row].empty()) continue;
    const detail::PadCorners pads = detail::pad_corners(g, scene.gripper);
    const detail::PadCorners own_pads =
        detail::pad_corners(g, scene.gripper, std::cos(g.yaw_rad), std::sin(g.yaw_rad), own_tolerance);
    const double bottom_z = g.approach_height_m;
    for (int f = 0; f < 2 && !g.rejected(); ++f) {
      detail::GeometryPtr pad;  // built only when a bounding box says it may overlap
      const detail::Bounds pad_bounds = detail::Bounds::of(pads[static_cast<std::size_t>(f)]);
      for (const std::size_t j : candidates[row]) {
        const detail::ObjectShape& s = shapes.shapes[j];
        if (!(s.top_height > bottom_z)) continue;  // the pad passes above it
        if (detail::Bounds::gap(pad_bounds, s.bounds) > 0) continue;
        if (j == row && own_tolerance > 0) {
          bool lands = false;
          if (own_pads_exist) {
            const detail::GeometryPtr own_pad = detail::pad_geometry(geos, own_pads[static_cast<std::size_t>(f)]);
            lands = geos.intersects(s.prepared.get(), own_pad.get());
          }
          for (const Eigen::Vector2d& corner : pads[static_cast<std::size_t>(f)]) {
            if (lands) break;
            const detail::GeometryPtr point = geos.point(corner.x(), corner.y());
            lands = geos.intersects(s.prepared.get(), point.get()) && !(geos.distance(s.prepared_boundary.get(), point.get()) < own_tolerance);
          }
          if (!lands) continue;
          g.rejected_reason = collision_reason(f, true, s.id);
          ++rejected;
          break;
        }
        if (!pad) pad = detail::pad_geometry(geos, pads[static_cast<std::size_t>(f)]);
        if (!geos.intersects(s.prepared.get(), pad.get())) continue;
        g.rejected_reason = collision_reason(f, j == row, s.id);
        ++rejected;
        break;
      }
    }
  }
  return rejected;
}

int apply_reachability_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses) {
  if (!scene.reachable) return 0;
  // Scene::reachable may be called from several threads at once (algorithms.hpp).
  return detail::reject_in_runs(hypotheses, [&](const GraspHypothesis& g, std::size_t) -> std::string {
    if (scene.reachable(grasp_tool_pose(g))) return {};
    return "reachability: no inverse-kinematics solution for the tool pose at (" + metres(g.centre.x()) + ", " +
           metres(g.centre.y()) + ", " + metres(g.centre.z()) + ") m, yaw " + degrees(g.yaw_rad) + " deg";
  });
}

int apply_friction_cone_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                               const FrictionConeOptions& options) {
  const double limit =
      std::atan(scene.gripper.friction_coefficient) - options.angle_margin_deg * std::numbers::pi / 180.0;
  // A cosine this far above cos(limit) is an angle below the limit whatever acos's rounding:
  // such contacts skip the acos (most of them; the others take the exact test below).
  // (cos decreases on (0, pi) only; outside it every contact takes the exact test.)
  const double sure_inside = limit > 0 && limit < std::numbers::pi ? std::cos(limit) + 1e-9 : INFINITY;
  const std::string limit_text = " deg from the closing direction (limit " + degrees(limit) + " deg)";
  // Most hypotheses of a pile fail this test, so their reason is written into a stack buffer
  // and becomes one allocation (the text is degrees()'s, as the other reasons).
  const auto reason = [&](int contact, double angle) {
    constexpr std::string_view head = "friction_cone: contact ", middle = " normal is ";
    std::array<char, 192> buf;
    char* end = std::copy(head.begin(), head.end(), buf.data());
    *end++ = static_cast<char>('1' + contact);
    end = std::copy(middle.begin(), middle.end(), end);
    end = detail::write_fixed(end, angle * 180.0 / std::numbers::pi, 1);  // <= 32 characters
    const std::size_t limit_length = std::min(limit_text.size(), static_cast<std::size_t>(buf.data() + buf.size() - end));
    end = std::copy_n(limit_text.data(), limit_length, end);
    return std::string(buf.data(), end);
  };
  return detail::reject_in_runs(hypotheses, detail::run_direction, [&](const GraspHypothesis& g, std::size_t,
                                                                       const detail::RunDirection& direction) -> std::string {
    const Eigen::Vector2d d(direction.c, direction.s);
    // Pad 1 pushes along +d, pad 2 along -d; each push must lie within the contact's cone
    // around its inward normal -u_i.
    const std::array<Eigen::Vector2d, 2> push{d, -d};
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector2d inward = -g.contacts[static_cast<std::size_t>(c)].normal.head<2>().normalized();
      const double cosine = std::clamp(inward.dot(push[static_cast<std::size_t>(c)]), -1.0, 1.0);
      if (cosine > sure_inside) continue;
      const double angle = std::acos(cosine);
      if (angle > limit) return reason(c, angle);
    }
    return {};
  });
}

}  // namespace pilegrasp::grasping
