// Segmentation on synthetic scenes with known geometry.
#include <catch2/catch.hpp>

#include "synthetic_scene.hpp"

#include <pilegrasp/status.hpp>
#include <pilegrasp_perception/perception.hpp>

#include <tbb/global_control.h>

#include <cmath>
#include <thread>
#include <utility>

using namespace pilegrasp;
using namespace pilegrasp::testing;
namespace pp = pilegrasp::perception;

namespace {

const Rgb kRed{200, 50, 40}, kBlue{40, 60, 200}, kYellow{230, 210, 40}, kGrey{128, 128, 128};

std::vector<DetectedObject> watershed(const RgbdFrame& f, pp::FootprintMode mode = pp::FootprintMode::ProjectedPoints) {
  pp::TableWatershedOptions o;
  o.footprint.mode = mode;
  return pp::segment_table_watershed(f, o);
}

/// The detected object whose centroid is closest to (x, y).
const DetectedObject& nearest(const std::vector<DetectedObject>& objects, double x, double y) {
  REQUIRE(!objects.empty());
  const DetectedObject* best = &objects.front();
  for (const auto& o : objects)
    if ((o.centroid_m.head<2>() - Eigen::Vector2d(x, y)).norm() < (best->centroid_m.head<2>() - Eigen::Vector2d(x, y)).norm())
      best = &o;
  return *best;
}

double iou_with_truth(const DetectedObject& o, const Shape& s) {
  return polygon_iou(o.polygon_m, o.holes_m, footprint(s), footprint_holes(s));
}

double centroid_error(const DetectedObject& o, const Shape& s) {
  return (o.centroid_m - Eigen::Vector3d(s.centre.x(), s.centre.y(), 0.5 * s.top())).norm();
}

double signed_area(const Polygon2d& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) a += p[i].x() * p[(i + 1) % p.size()].y() - p[(i + 1) % p.size()].x() * p[i].y();
  return a / 2;
}

}  // namespace

// Tolerances: the camera is 0.8 m above the table with f = 525 px, so one pixel is 1.5 mm on the
// table; a centroid within 2 mm (issue 4) is about one pixel. Polygon IoU >= 0.9 is the bar.

TEST_CASE("a single box: one object, centroid, polygon, height, volume", "[perception]") {
  const Shape box = make_box(0.03, -0.02, 0.08, 0.05, 0.04, 0.3, kRed);
  const auto scene = render({box}, overhead_camera());
  const auto objects = watershed(scene.frame);
  REQUIRE(objects.size() == 1);
  const auto& o = objects[0];
  CHECK(o.id == 1);
  CHECK(centroid_error(o, box) < 0.002);
  CHECK(iou_with_truth(o, box) >= 0.9);
  CHECK(o.top_height_m == Approx(0.04).margin(0.001));
  CHECK(o.area_m2 == Approx(0.08 * 0.05).epsilon(0.05));   // 5%: one pixel around a 5 cm side
  CHECK(o.volume_m3 == Approx(0.08 * 0.05 * 0.04).epsilon(0.05));
  CHECK(signed_area(o.polygon_m) > 0);  // counter-clockwise
  CHECK(o.holes_m.empty());
  CHECK(o.confidence == Approx(1.0));
  CHECK(o.mask.width == 640);
  CHECK(o.contour_px.size() > 20);
}

TEST_CASE("a cylinder: centroid and circular footprint", "[perception]") {
  const Shape cyl = make_cylinder(-0.05, 0.04, 0.03, 0.06, kBlue);
  const auto objects = watershed(render({cyl}, overhead_camera()).frame);
  REQUIRE(objects.size() == 1);
  CHECK(centroid_error(objects[0], cyl) < 0.002);
  CHECK(iou_with_truth(objects[0], cyl) >= 0.9);
  CHECK(objects[0].area_m2 == Approx(M_PI * 0.03 * 0.03).epsilon(0.06));
}

TEST_CASE("a ring keeps its hole as a second contour", "[perception]") {
  const Shape ring = make_ring(0.0, 0.0, 0.05, 0.025, 0.03, kYellow);
  const auto objects = watershed(render({ring}, overhead_camera()).frame);
  REQUIRE(objects.size() == 1);
  const auto& o = objects[0];
  REQUIRE(o.holes_m.size() == 1);
  REQUIRE(o.holes_px.size() == 1);
  CHECK(signed_area(o.holes_m[0]) < 0);  // holes clockwise
  CHECK(iou_with_truth(o, ring) >= 0.9);
  CHECK(o.area_m2 == Approx(M_PI * (0.05 * 0.05 - 0.025 * 0.025)).epsilon(0.08));
  CHECK(centroid_error(o, ring) < 0.002);
}

TEST_CASE("two touching boxes are two objects", "[perception]") {
  SECTION("different colours, same height") {
    const Shape a = make_box(-0.03, 0.0, 0.06, 0.06, 0.04, 0.0, kRed);
    const Shape b = make_box(0.03, 0.0, 0.06, 0.06, 0.04, 0.0, kBlue);
    const auto objects = watershed(render({a, b}, overhead_camera()).frame);
    REQUIRE(objects.size() == 2);
    CHECK(iou_with_truth(nearest(objects, -0.03, 0), a) >= 0.9);
    CHECK(iou_with_truth(nearest(objects, 0.03, 0), b) >= 0.9);
    CHECK(centroid_error(nearest(objects, -0.03, 0), a) < 0.002);
  }
  SECTION("same colour, different heights (depth edge)") {
    const Shape a = make_box(-0.03, 0.0, 0.06, 0.06, 0.04, 0.0, kGrey);
    const Shape b = make_box(0.03, 0.0, 0.06, 0.06, 0.07, 0.0, kGrey);
    const auto objects = watershed(render({a, b}, overhead_camera()).frame);
    REQUIRE(objects.size() == 2);
    CHECK(nearest(objects, 0.03, 0).top_height_m == Approx(0.07).margin(0.001));
    CHECK(iou_with_truth(nearest(objects, -0.03, 0), a) >= 0.9);
  }
}

TEST_CASE("an object lying on another is its own object", "[perception]") {
  const Shape bottom = make_box(0.0, 0.0, 0.12, 0.08, 0.03, 0.0, kBlue);
  const Shape top = make_box(0.01, 0.005, 0.05, 0.03, 0.02, 0.5, kRed, bottom.top());
  const auto objects = watershed(render({bottom, top}, overhead_camera()).frame);
  REQUIRE(objects.size() == 2);
  const auto& upper = nearest(objects, 0.01, 0.005);
  CHECK(upper.top_height_m == Approx(0.05).margin(0.001));
  CHECK(centroid_error(upper, top) < 0.002);
  CHECK(iou_with_truth(upper, top) >= 0.9);
}

TEST_CASE("footprint of a tall box at the border of the view does not grow (parallax)", "[perception]") {
  // 0.23 m off-axis at 0.8 m: the inner side wall spans ~25 px in the image.
  const Shape box = make_box(0.23, 0.13, 0.06, 0.06, 0.08, 0.0, kRed);
  const auto scene = render({box}, overhead_camera());
  const auto projected = watershed(scene.frame, pp::FootprintMode::ProjectedPoints);
  REQUIRE(projected.size() == 1);
  CHECK(iou_with_truth(projected[0], box) >= 0.9);
  CHECK(centroid_error(projected[0], box) < 0.002);
  CHECK(projected[0].area_m2 == Approx(0.0036).epsilon(0.06));
  // Lifting the image contour at the top height (never the pixel depth) stays near the truth too,
  // but the near-side wall pulls it towards the image centre: it is the less accurate mode.
  const auto lifted = watershed(scene.frame, pp::FootprintMode::TopHeightLift);
  REQUIRE(lifted.size() == 1);
  CHECK(iou_with_truth(lifted[0], box) >= 0.6);
  CHECK(iou_with_truth(lifted[0], box) < iou_with_truth(projected[0], box));
}

TEST_CASE("a top-height lift is exact for a box below the camera", "[perception]") {
  const Shape box = make_box(0.0, 0.0, 0.07, 0.05, 0.03, 0.2, kRed);
  const auto objects = watershed(render({box}, overhead_camera()).frame, pp::FootprintMode::TopHeightLift);
  REQUIRE(objects.size() == 1);
  CHECK(iou_with_truth(objects[0], box) >= 0.9);
  CHECK(centroid_error(objects[0], box) < 0.002);
}

TEST_CASE("NaN and zero depth pixels never become points", "[perception]") {
  const Shape box = make_box(0.02, 0.03, 0.07, 0.05, 0.04, 0.6, kRed);
  const Shape cyl = make_cylinder(-0.08, -0.05, 0.025, 0.05, kBlue);
  for (const bool zero : {false, true}) {
    RenderOptions ro;
    ro.invalid_fraction = 0.05;
    ro.zero_for_invalid = zero;
    ro.seed = 11;
    const auto scene = render({box, cyl}, overhead_camera(), ro);
    const auto objects = watershed(scene.frame);
    REQUIRE(objects.size() == 2);
    for (const auto* s : {&box, &cyl}) {
      const auto& o = nearest(objects, s->centre.x(), s->centre.y());
      CHECK(iou_with_truth(o, *s) >= 0.9);
      CHECK(centroid_error(o, *s) < 0.002);
      CHECK(o.holes_m.empty());  // drop-outs are not holes
      CHECK(o.top_height_m == Approx(s->top()).margin(0.001));
      CHECK(o.confidence < 1.0);  // some mask pixels have no depth
    }
    const auto view = pp::make_table_view(scene.frame, pp::TableSource::Frame, {});
    for (std::size_t i = 0; i < scene.frame.depth.size(); ++i)
      if (!pp::valid_depth(scene.frame.depth[i])) REQUIRE(std::isnan(view.z[i]));
  }
}

TEST_CASE("a frame without any depth gives no objects, not a crash", "[perception]") {
  auto scene = render({make_box(0, 0, 0.05, 0.05, 0.04, 0, kRed)}, overhead_camera());
  std::fill(scene.frame.depth.begin(), scene.frame.depth.end(), 0.0f);
  CHECK(watershed(scene.frame).empty());
}

TEST_CASE("an empty table gives zero objects", "[perception]") {
  RenderOptions ro;
  ro.depth_noise_sd = 0.002;
  ro.color_noise_sd = 4;
  const auto scene = render({}, overhead_camera(), ro);
  CHECK(watershed(scene.frame).empty());
  pp::DepthClusterOptions dc;
  CHECK(pp::segment_depth_clusters(scene.frame, dc).empty());
}

TEST_CASE("the table plane is fitted when the frame has no camera_to_table", "[perception]") {
  const Shape box = make_box(0.04, -0.03, 0.06, 0.05, 0.04, 0.2, kRed);
  RenderOptions ro;
  ro.give_camera_to_table = false;
  ro.depth_noise_sd = 0.001;
  const auto scene = render({box}, overhead_camera(), ro);
  // The fitted frame: z up, origin under the camera, x along the image x: here the true frame.
  const auto view = pp::make_table_view(scene.frame, pp::TableSource::Auto, {});
  CHECK(view.fitted);
  CHECK((view.camera_to_table - scene.frame.camera_to_table).cwiseAbs().maxCoeff() < 0.005);
  const auto objects = watershed(scene.frame);
  REQUIRE(objects.size() == 1);
  CHECK(centroid_error(objects[0], box) < 0.002);
  CHECK(iou_with_truth(objects[0], box) >= 0.9);
}

TEST_CASE("an angled camera still gives the box footprint", "[perception]") {
  const Shape box = make_box(0.0, 0.0, 0.08, 0.06, 0.05, 0.4, kRed);
  const auto cam = look_at_camera({-0.45, 0.0, 0.55}, {0.0, 0.0, 0.0});
  const auto objects = watershed(render({box}, cam).frame);
  REQUIRE(objects.size() == 1);
  CHECK(iou_with_truth(objects[0], box) >= 0.9);
  CHECK(centroid_error(objects[0], box) < 0.003);  // 3 mm: pixels are 1.4x larger at this range
}

// Euclidean clustering cannot split objects in contact: the stack is one cluster (that is the
// watershed's job); separated objects are separated.
TEST_CASE("depth clusters separate objects by 3-D distance", "[perception]") {
  const Shape a = make_box(-0.08, 0.0, 0.06, 0.06, 0.04, 0.0, kGrey);
  const Shape b = make_cylinder(0.06, 0.03, 0.03, 0.05, kGrey);
  const Shape bottom = make_box(0.0, -0.1, 0.1, 0.07, 0.03, 0.0, kGrey);
  const Shape on_top = make_box(0.0, -0.1, 0.04, 0.03, 0.03, 0.0, kGrey, bottom.top());
  const auto objects = pp::segment_depth_clusters(render({a, b, bottom, on_top}, overhead_camera()).frame, {});
  REQUIRE(objects.size() == 3);
  CHECK(iou_with_truth(nearest(objects, -0.08, 0), a) >= 0.9);
  CHECK(iou_with_truth(nearest(objects, 0.06, 0.03), b) >= 0.9);
  CHECK(nearest(objects, 0.0, -0.1).top_height_m == Approx(0.06).margin(0.001));
}

TEST_CASE("over-segmentation knob: a higher marker ratio splits more", "[perception]") {
  // A dumbbell (two squares joined by a narrow bar), one colour and height: only the distance
  // transform can split it.
  const Shape left = make_box(-0.05, 0.0, 0.06, 0.06, 0.04, 0.0, kGrey);
  const Shape right = make_box(0.05, 0.0, 0.06, 0.06, 0.04, 0.0, kGrey);
  const Shape bar = make_box(0.0, 0.0, 0.06, 0.015, 0.04, 0.0, kGrey);
  const auto frame = render({left, right, bar}, overhead_camera()).frame;
  pp::TableWatershedOptions o;
  o.watershed.merge_edgeless_fraction = 0;  // keep the distance-transform splits
  o.watershed.marker_distance_ratio = 0.2;
  const auto merged = pp::segment_table_watershed(frame, o);
  o.watershed.marker_distance_ratio = 0.7;
  const auto split = pp::segment_table_watershed(frame, o);
  CHECK(merged.size() == 1);
  CHECK(split.size() >= 2);
  // Merging splits without an edge between them undoes it.
  o.watershed.merge_edgeless_fraction = 0.3;
  CHECK(pp::segment_table_watershed(frame, o).size() == 1);
}

TEST_CASE("table colour model removes a flat table-coloured sticker", "[perception]") {
  // A 2 mm thick sheet of the table's colour lying above min_height would be an object by height
  // alone; the colour model removes it. A red box stays.
  pp::TableWatershedOptions o;
  o.extraction.min_height = 0.001;
  const Shape sheet = make_box(-0.08, 0.0, 0.08, 0.08, 0.003, 0.0, Rgb{60, 160, 60});
  const Shape box = make_box(0.06, 0.0, 0.05, 0.05, 0.04, 0.0, kRed);
  const auto scene = render({sheet, box}, overhead_camera());
  CHECK(pp::segment_table_watershed(scene.frame, o).size() == 2);
  const auto empty = render({}, overhead_camera());
  o.extraction.table_color = pp::learn_table_color(empty.frame, {});
  CHECK(o.extraction.table_color.enabled);
  const auto objects = pp::segment_table_watershed(scene.frame, o);
  REQUIRE(objects.size() == 1);
  CHECK(objects[0].centroid_m.x() == Approx(0.06).margin(0.002));
}

TEST_CASE("workspace limits what is segmented", "[perception]") {
  const Shape a = make_box(-0.1, 0.0, 0.05, 0.05, 0.04, 0.0, kRed);
  const Shape b = make_box(0.1, 0.0, 0.05, 0.05, 0.04, 0.0, kBlue);
  pp::TableWatershedOptions o;
  o.extraction.workspace = {0.0, 0.3, -0.2, 0.2};
  const auto objects = pp::segment_table_watershed(render({a, b}, overhead_camera()).frame, o);
  REQUIRE(objects.size() == 1);
  CHECK(objects[0].centroid_m.x() == Approx(0.1).margin(0.002));
}

TEST_CASE("an eleven-object pile gives about eleven objects", "[perception]") {
  const auto shapes = eleven_object_pile();
  RenderOptions ro;
  ro.depth_noise_sd = 0.001;
  ro.color_noise_sd = 2;
  const auto objects = watershed(render(shapes, overhead_camera(), ro).frame);
  // Random overlaps can hide or split an object; the paper tolerated slight over-segmentation.
  CHECK(objects.size() >= 9);
  CHECK(objects.size() <= 14);
  for (std::size_t i = 0; i < objects.size(); ++i) CHECK(objects[i].id == static_cast<int>(i) + 1);
}

TEST_CASE("half-resolution watershed keeps full-resolution outlines", "[perception]") {
  // downscale 2 floods 2x2 blocks; each mask pixel takes its block's segment, so a lone box's
  // outline, centroid and footprint must stay within the full-resolution tolerances.
  const Shape box = make_box(0.03, -0.02, 0.08, 0.05, 0.04, 0.3, kRed);
  const Shape bottom = make_box(-0.12, 0.08, 0.12, 0.08, 0.03, 0.0, kBlue);
  const Shape top = make_box(-0.11, 0.085, 0.05, 0.03, 0.02, 0.5, kYellow, bottom.top());
  pp::TableWatershedOptions o;
  o.watershed.downscale = 2;
  const auto objects = pp::segment_table_watershed(render({box, bottom, top}, overhead_camera()).frame, o);
  REQUIRE(objects.size() == 3);
  const auto& b = nearest(objects, 0.03, -0.02);
  CHECK(centroid_error(b, box) < 0.002);
  CHECK(iou_with_truth(b, box) >= 0.9);
  const auto& upper = nearest(objects, -0.11, 0.085);
  CHECK(upper.top_height_m == Approx(0.05).margin(0.001));
  CHECK(iou_with_truth(upper, top) >= 0.85);  // its border with the box below is quantised to 2 px
  // Masks are stored over their bounding box only.
  for (const auto& obj : objects) {
    CHECK(obj.mask.consistent());
    CHECK(obj.mask.roi_width < 200);
    CHECK(obj.mask.at(0, 0) == 0);
  }
  RenderOptions ro;
  ro.depth_noise_sd = 0.001;
  ro.color_noise_sd = 2;
  const auto pile = pp::segment_table_watershed(render(eleven_object_pile(), overhead_camera(), ro).frame, o);
  CHECK(pile.size() >= 9);
  CHECK(pile.size() <= 14);
}

TEST_CASE("bad frames are rejected with the field named", "[perception]") {
  auto scene = render({}, overhead_camera());
  scene.frame.depth.pop_back();
  CHECK_THROWS_WITH(watershed(scene.frame), Catch::Contains("frame.depth"));
  auto s2 = render({}, overhead_camera());
  s2.frame.has_camera_to_table = false;
  CHECK_THROWS_WITH(pp::make_table_view(s2.frame, pp::TableSource::Frame, {}), Catch::Contains("camera_to_table"));
}

TEST_CASE("crease edges split objects in contact in an angled view, never one box at its corners", "[perception]") {
  // A Kinect-like angled view (camera 0.7 m from the pile, 50 deg down) with 1 mm depth noise.
  const auto cam = look_at_camera({-0.45, 0.0, 0.55}, {0.0, 0.0, 0.0});
  pilegrasp::testing::RenderOptions ro;
  ro.depth_noise_sd = 0.001;
  const Shape bottom = make_box(0.0, 0.0, 0.12, 0.10, 0.04, 0.2, kGrey);
  const Shape on_top = make_box(0.005, 0.0, 0.05, 0.04, 0.05, 0.2, kGrey, bottom.top());
  const Shape beside = make_box(0.0, 0.10, 0.06, 0.10, 0.08, 0.2, kGrey);  // touches the bottom box
  const Shape alone = make_box(0.0, -0.16, 0.07, 0.07, 0.06, 0.6, kGrey);
  const auto frame = render({bottom, on_top, beside, alone}, cam, ro).frame;
  pp::DepthClusterOptions euclidean;
  // Pure Euclidean clustering: the stack and the box beside it are one cluster.
  CHECK(pp::segment_depth_clusters(frame, euclidean).size() == 2);
  pp::DepthClusterOptions creases;
  creases.clusters.crease_angle_deg = 40;
  const auto objects = pp::segment_depth_clusters(frame, creases);
  REQUIRE(objects.size() == 4);
  CHECK(nearest(objects, 0.005, 0.0).top_height_m == Approx(on_top.top()).margin(0.003));
  CHECK(nearest(objects, 0.0, 0.10).top_height_m == Approx(beside.top()).margin(0.003));
  // The lone box shows its top and two side faces (convex edges): still one object.
  CHECK(iou_with_truth(nearest(objects, 0.0, -0.16), alone) >= 0.85);
}

TEST_CASE("colour edges split flush same-height objects in depth clusters", "[perception]") {
  const Shape a = make_box(-0.03, 0.0, 0.06, 0.06, 0.04, 0.0, kRed);
  const Shape b = make_box(0.03, 0.0, 0.06, 0.06, 0.04, 0.0, kBlue);
  const auto frame = render({a, b}, overhead_camera()).frame;
  pp::DepthClusterOptions o;
  o.clusters.crease_angle_deg = 40;
  CHECK(pp::segment_depth_clusters(frame, o).size() == 1);  // flush tops: no crease, no step
  o.clusters.color_edge_threshold = 40;
  const auto objects = pp::segment_depth_clusters(frame, o);
  REQUIRE(objects.size() == 2);
  CHECK(iou_with_truth(nearest(objects, -0.03, 0), a) >= 0.9);
  CHECK(iou_with_truth(nearest(objects, 0.03, 0), b) >= 0.9);
}

namespace {

bool same_objects(const std::vector<DetectedObject>& a, const std::vector<DetectedObject>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto &x = a[i], &y = b[i];
    if (x.id != y.id || x.polygon_m != y.polygon_m || x.holes_m != y.holes_m || x.contour_px != y.contour_px ||
        x.holes_px != y.holes_px || x.centroid_m != y.centroid_m || x.area_m2 != y.area_m2 ||
        x.top_height_m != y.top_height_m || x.volume_m3 != y.volume_m3 || x.confidence != y.confidence ||
        x.mask.data != y.mask.data || x.mask.roi_x != y.mask.roi_x || x.mask.roi_y != y.mask.roi_y ||
        x.mask.roi_width != y.mask.roi_width || x.mask.roi_height != y.mask.roi_height)
      return false;
  }
  return true;
}

}  // namespace

// The segmenters keep their scratch buffers (per thread) from one frame to the next: a frame
// segmented after others, of other sizes and with larger piles (whose pixels are left in the
// reused buffers), gives what a thread that never segmented anything gives.
TEST_CASE("reused scratch buffers: every frame gets its own objects", "[perception]") {
  RenderOptions ro;
  ro.depth_noise_sd = 0.001;
  ro.color_noise_sd = 2;
  ro.invalid_fraction = 0.01;
  const auto angled = look_at_camera({-0.45, 0.0, 0.55}, {0.0, 0.0, 0.0});
  const RgbdFrame small = render({make_box(0.02, 0.0, 0.08, 0.05, 0.04, 0.3, kRed)}, overhead_camera(0.8, 0.0, 0.0, 320, 240, 262.5), ro).frame;
  const RgbdFrame pile = render(eleven_object_pile(7), angled, ro).frame;
  const Shape bottom = make_box(0.0, 0.0, 0.12, 0.10, 0.04, 0.2, kGrey);
  const RgbdFrame target = render({bottom, make_box(0.005, 0.0, 0.05, 0.04, 0.05, 0.2, kBlue, bottom.top()),
                                   make_box(0.0, 0.10, 0.06, 0.10, 0.08, 0.2, kGrey), make_box(0.0, -0.16, 0.07, 0.07, 0.06, 0.6, kRed)},
                                  angled, ro).frame;
  pp::DepthClusterOptions clusters;
  clusters.clusters.crease_angle_deg = 40;
  clusters.clusters.color_edge_threshold = 40;
  pp::TableWatershedOptions watershed;
  using Result = std::pair<std::vector<DetectedObject>, std::vector<DetectedObject>>;
  auto segment = [&](const RgbdFrame& f) {
    return Result{pp::segment_depth_clusters(f, clusters), pp::segment_table_watershed(f, watershed)};
  };
  auto on_fresh_thread = [&](const RgbdFrame& f) {
    Result r;
    std::thread([&] { r = segment(f); }).join();
    return r;
  };
  const Result fresh = on_fresh_thread(target);
  REQUIRE(fresh.first.size() >= 3);
  REQUIRE(fresh.second.size() >= 3);
  segment(small);
  segment(pile);
  const Result reused = segment(target);
  CHECK(same_objects(reused.first, fresh.first));
  CHECK(same_objects(reused.second, fresh.second));
  // And the other way round: the smaller frame's buffers do not leak into the larger pile.
  const Result fresh_pile = on_fresh_thread(pile);
  const Result after = segment(pile);
  CHECK(same_objects(after.first, fresh_pile.first));
  CHECK(same_objects(after.second, fresh_pile.second));
}

TEST_CASE("segmentation gives the same objects on one thread as on all of them", "[perception]") {
  // The normals, the crease test and the per-label footprints run on the thread pool, each
  // writing only its own pixels or slot: compared exactly, not within a tolerance.
  const auto cam = look_at_camera({-0.45, 0.0, 0.55}, {0.0, 0.0, 0.0});
  pilegrasp::testing::RenderOptions ro;
  ro.depth_noise_sd = 0.001;
  const auto frame = render(eleven_object_pile(3), cam, ro).frame;
  pp::DepthClusterOptions creases;
  creases.clusters.crease_angle_deg = 40;
  std::vector<DetectedObject> one;
  {
    const tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = pp::segment_depth_clusters(frame, creases);
  }
  const auto all = pp::segment_depth_clusters(frame, creases);
  REQUIRE(one.size() >= 8);
  REQUIRE(one.size() == all.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    INFO("object " << i);
    CHECK(one[i].id == all[i].id);
    CHECK(one[i].polygon_m == all[i].polygon_m);
    CHECK(one[i].holes_m == all[i].holes_m);
    CHECK(one[i].contour_px == all[i].contour_px);
    CHECK(one[i].top_height_m == all[i].top_height_m);
    CHECK(one[i].volume_m3 == all[i].volume_m3);
    CHECK(one[i].confidence == all[i].confidence);
    CHECK(one[i].mask.data == all[i].mask.data);
  }
}
