// Field-of-view filter: a finger must descend where the camera has looked. Beyond the image
// border the scene is unobserved: an object cut by the border has a straight false edge there,
// and its pads land on the part the camera did not see (measured: a sponge and an eraser lying
// across the image edge failed every grasp, the pads on their unseen halves).
#include "geos_util.hpp"  // detail::pad_corners
#include "parallel.hpp"

#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace pilegrasp::grasping {

namespace {

/// Pixel of a table-frame point, or nullopt unless it lies more than min_depth in front of the camera.
std::optional<Eigen::Vector2d> project(const Eigen::Isometry3d& table_to_camera, const CameraIntrinsics& k,
                                       const Eigen::Vector3d& p_table, double min_depth = 1e-6) {
  const Eigen::Vector3d p = table_to_camera * p_table;
  if (!(p.z() > min_depth)) return std::nullopt;
  return Eigen::Vector2d(k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy);
}

}  // namespace

int apply_field_of_view_filter(const Scene& scene, std::vector<GraspHypothesis>& hypotheses,
                               const FieldOfViewOptions& options) {
  if (!(options.border_px >= 0) || !std::isfinite(options.border_px))
    throw InputError("field_of_view: border_px must be finite and >= 0, is " + std::to_string(options.border_px));
  if (!scene.frame) return 0;  // pure-geometry scenes have no camera
  const RgbdFrame& frame = *scene.frame;
  if (!frame.has_camera_to_table) return 0;  // the planner passes a frame with the transform it used
  const CameraIntrinsics& k = frame.intrinsics;
  if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0))
    throw InputError("field_of_view: the frame's intrinsics are invalid (" + std::to_string(k.width) + " x " +
                     std::to_string(k.height) + " px)");
  const Eigen::Isometry3d table_to_camera = Eigen::Isometry3d(frame.camera_to_table).inverse();
  const double lo_u = options.border_px, hi_u = k.width - 1 - options.border_px;
  const double lo_v = options.border_px, hi_v = k.height - 1 - options.border_px;
  const auto inside = [&](const std::optional<Eigen::Vector2d>& px, double margin) {
    return px && px->x() >= lo_u + margin && px->x() <= hi_u - margin && px->y() >= lo_v + margin && px->y() <= hi_v - margin;
  };
  // Per run (one object and direction): whether every pad of a grasp with its contacts in the
  // object's envelope is seen whole. Its pad points lie within pad_reach of a contact, so in the
  // box (envelope grown by the reach) x (bottom, bottom + finger depth); the projection of a box
  // in front of the camera lies in the convex hull of its corners' pixels, so corners inside the
  // border by a margin far above rounding (1e-6 px, 1e-9 m) clear every pad point. Grasps the
  // box does not cover (another height, a contact off the envelope) take the pad test.
  struct RunView {
    detail::RunDirection direction;
    detail::Bounds envelope{INFINITY, INFINITY, -INFINITY, -INFINITY};
    double bottom_z = 0;
    bool all_seen = false;
  };
  const double reach = detail::pad_reach(scene.gripper) + 1e-9;
  const auto run_view = [&](const GraspHypothesis& first) {
    RunView view{detail::RunDirection(first)};
    const auto object = std::find_if(scene.objects.begin(), scene.objects.end(),
                                     [&](const DetectedObject& o) { return o.id == first.object_id; });
    if (object == scene.objects.end() || object->polygon_m.empty()) return view;
    view.envelope = detail::Bounds::of(object->polygon_m);
    view.bottom_z = first.approach_height_m;
    view.all_seen = std::isfinite(view.envelope.xmin) && std::isfinite(view.bottom_z);
    for (const double x : {view.envelope.xmin - reach, view.envelope.xmax + reach})
      for (const double y : {view.envelope.ymin - reach, view.envelope.ymax + reach})
        for (const double z : {view.bottom_z - 1e-9, view.bottom_z + scene.gripper.finger_depth + 1e-9})
          view.all_seen = view.all_seen && inside(project(table_to_camera, k, {x, y, z}, 1e-6 + 1e-9), 1e-6);
    return view;
  };
  const auto in_envelope = [](const Eigen::Vector3d& p, const detail::Bounds& b) {
    return p.x() >= b.xmin && p.x() <= b.xmax && p.y() >= b.ymin && p.y() <= b.ymax;
  };
  return detail::reject_in_runs(hypotheses, run_view, [&](const GraspHypothesis& g, std::size_t, const RunView& view) -> std::string {
    const double bottom_z = g.approach_height_m;
    if (view.all_seen && bottom_z == view.bottom_z && in_envelope(g.contacts[0].position, view.envelope) &&
        in_envelope(g.contacts[1].position, view.envelope))
      return {};
    const detail::PadCorners pads = detail::pad_corners(g, scene.gripper, view.direction.c, view.direction.s);
    // The pad's footprint at its bottom and at the top of its length: the column it descends through.
    for (std::size_t f = 0; f < 2; ++f)
      for (const double z : {bottom_z, bottom_z + scene.gripper.finger_depth})
        for (const Eigen::Vector2d& corner : pads[f]) {
          const auto px = project(table_to_camera, k, Eigen::Vector3d(corner.x(), corner.y(), z));
          if (!px || px->x() < lo_u || px->x() > hi_u || px->y() < lo_v || px->y() > hi_v)
            return "field_of_view: finger " + std::to_string(f + 1) + " descends outside the camera's view (unobserved space)";
        }
    return {};
  });
}

}  // namespace pilegrasp::grasping
