// Hand-checkable geometry for the grasping library (issue 5): parallel-line hypotheses,
// filters and the interference ranking. Objects are built directly as DetectedObject values.
#include <catch2/catch.hpp>
#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/grasping/reference.hpp>
#include <pilegrasp/config.hpp>
#include <pilegrasp/loader.hpp>
#include <pilegrasp/status.hpp>

#include <tbb/global_control.h>

#include <algorithm>
#include <vector>
#include <limits>
#include <charconv>
#include <map>
#include <tuple>
#include <cstdint>
#include <random>
#include <cmath>
#include <numbers>
#include <string>

// The benchmark's 11-object pile (shared so the equivalence test runs on what is timed).
#include "../../plugins/grasping/bench/pile_scene.hpp"

using namespace pilegrasp;
namespace g = pilegrasp::grasping;

namespace {

// Geometry here is built from exact decimal coordinates; GEOS intersections and distances
// are exact to a few ulps of 0.1 m, so 1e-9 m is a generous tolerance.
constexpr double kTol = 1e-9;

Polygon2d box(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

Polygon2d circle(double cx, double cy, double r, int n, bool ccw = true) {
  Polygon2d p;
  for (int i = 0; i < n; ++i) {
    const double a = (ccw ? 1 : -1) * 2 * std::numbers::pi * i / n;
    p.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a));
  }
  return p;
}

DetectedObject object(int id, Polygon2d outer, double top, std::vector<Polygon2d> holes = {}) {
  DetectedObject o;
  o.id = id;
  o.polygon_m = std::move(outer);
  o.holes_m = std::move(holes);
  o.top_height_m = top;
  double cx = 0, cy = 0;
  for (const auto& p : o.polygon_m) { cx += p.x(); cy += p.y(); }
  o.centroid_m = Eigen::Vector3d(cx / o.polygon_m.size(), cy / o.polygon_m.size(), top / 2);
  o.area_m2 = 0;  // not used by the library (GEOS computes the area)
  o.volume_m3 = 1e-4;
  return o;
}

std::vector<GraspHypothesis> sample_all(const Scene& scene, const g::ParallelLinesOptions& opt = {}) {
  std::vector<GraspHypothesis> all;
  for (const auto& o : scene.objects) {
    auto h = g::sample_parallel_lines(o, opt);
    all.insert(all.end(), h.begin(), h.end());
  }
  return all;
}

Eigen::Vector2d closing(const GraspHypothesis& h) { return {std::cos(h.yaw_rad), std::sin(h.yaw_rad)}; }

bool near_angle(double yaw, double deg) { return std::abs(yaw - deg * std::numbers::pi / 180) < 1e-9; }

}  // namespace

TEST_CASE("a rectangle gives hypotheses perpendicular to its sides and none across the diagonal beyond the stroke") {
  // 60 x 70 mm: both sides fit the 85 mm stroke, the 92 mm diagonal does not.
  Scene scene;
  scene.objects.push_back(object(1, box(-0.03, -0.035, 0.03, 0.035), 0.05));
  auto hyps = sample_all(scene);
  REQUIRE(!hyps.empty());

  int across_x = 0, across_y = 0, beyond_stroke = 0;
  for (const auto& h : hyps) {
    const Eigen::Vector2d d = closing(h);
    // Fingers close into material and the contacts lie on the contour.
    CHECK(h.contacts[0].normal.head<2>().dot(d) < 0);
    CHECK(h.contacts[1].normal.head<2>().dot(d) > 0);
    CHECK(h.yaw_rad >= 0);
    CHECK(h.yaw_rad < std::numbers::pi);
    CHECK((h.contacts[1].position - h.contacts[0].position).head<2>().norm() == Approx(h.width_m).margin(kTol));
    if (near_angle(h.yaw_rad, 0)) {
      ++across_x;
      CHECK(h.width_m == Approx(0.06).margin(kTol));
      CHECK(h.contacts[0].normal.x() == Approx(-1).margin(kTol));
      CHECK(h.contacts[1].normal.x() == Approx(1).margin(kTol));
    }
    if (near_angle(h.yaw_rad, 90)) {
      ++across_y;
      CHECK(h.width_m == Approx(0.07).margin(kTol));
      CHECK(h.contacts[0].normal.y() == Approx(-1).margin(kTol));
      CHECK(h.contacts[1].normal.y() == Approx(1).margin(kTol));
    }
    if (h.width_m + 2 * GripperDescription{}.approach_clearance > 0.085) ++beyond_stroke;
    // Grasp pose: height = top - grasp_depth, centroid at half the top height, mass from density.
    CHECK(h.approach_height_m == Approx(0.03).margin(kTol));
    CHECK(h.object_centroid.x() == Approx(0).margin(kTol));
    CHECK(h.object_centroid.z() == Approx(0.025).margin(kTol));
    CHECK(h.object_mass_kg == Approx(500 * 1e-4));
  }
  // 70 mm / 5 mm spacing = 14 lines at 0 deg (one through the centroid), 12 at 90 deg.
  CHECK(across_x >= 13);
  CHECK(across_y >= 11);
  REQUIRE(beyond_stroke > 0);  // the near-diagonal lines exist before filtering

  GripperDescription gripper;  // Robotiq 2F-85 defaults: 85 mm stroke
  const int rejected = g::apply_stroke_filter(gripper, hyps);
  CHECK(rejected == beyond_stroke);
  for (const auto& h : hyps) {
    if (h.width_m + 2 * gripper.approach_clearance > gripper.max_stroke) {
      CHECK(h.rejected_reason.rfind("stroke: width", 0) == 0);
    } else {
      CHECK_FALSE(h.rejected());
    }
  }
}

TEST_CASE("sampling is deterministic and indexes hypotheses in order") {
  const DetectedObject o = object(3, circle(0.1, 0.2, 0.03, 40), 0.04);
  const auto a = g::sample_parallel_lines(o, {});
  const auto b = g::sample_parallel_lines(o, {});
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].index_in_object == static_cast<int>(i));
    CHECK(a[i].object_id == 3);
    CHECK(a[i].contacts[0].position == b[i].contacts[0].position);
    CHECK(a[i].contacts[1].position == b[i].contacts[1].position);
    CHECK(a[i].yaw_rad == b[i].yaw_rad);
  }
  // 18 directions (0..170 deg); a 60 mm disc spans 12 or 13 lines of 5 mm in each.
  CHECK(a.size() >= 18 * 11);
  CHECK(a.size() <= 18 * 13);
}

TEST_CASE("a ring is grasped across its wall, never across the hole") {
  // Outer radius 50 mm, hole radius 35 mm: a 15 mm wall. The hole is tried clockwise and
  // counter-clockwise (outward normals must not depend on the ring's orientation).
  const double r_out = 0.05, r_in = 0.035;
  for (bool hole_ccw : {false, true}) {
    INFO("hole counter-clockwise: " << hole_ccw);
    const DetectedObject ring = object(5, circle(0, 0, r_out, 96), 0.03, {circle(0, 0, r_in, 96, hole_ccw)});
    const auto hyps = g::sample_parallel_lines(ring, {});
    REQUIRE(!hyps.empty());
    // Vertices of a 96-gon lie on its circle; its edges are at least r*cos(pi/96) from the centre.
    const double inner_min = r_in * std::cos(std::numbers::pi / 96) - kTol;
    int wall = 0, outer = 0, hole = 0;
    for (const auto& h : hyps) {
      const bool on_hole_1 = h.contacts[0].position.head<2>().norm() < r_in + kTol;
      const bool on_hole_2 = h.contacts[1].position.head<2>().norm() < r_in + kTol;
      if (on_hole_1 && on_hole_2) ++hole;  // fingers on both hole edges would close on air
      else if (on_hole_1 || on_hole_2) {
        ++wall;
        // Across the wall: every point between the fingers is material.
        for (int s = 1; s < 20; ++s) {
          const Eigen::Vector2d p = h.contacts[0].position.head<2>() +
                                    (s / 20.0) * (h.contacts[1].position - h.contacts[0].position).head<2>();
          CHECK(p.norm() >= inner_min);
          CHECK(p.norm() <= r_out + kTol);
        }
        // The finger on the hole edge pushes outwards, away from the hole (0 for a line
        // tangent to the hole at a vertex).
        const Eigen::Vector2d d = closing(h);
        const Eigen::Vector2d p_hole = (on_hole_1 ? h.contacts[0] : h.contacts[1]).position.head<2>();
        CHECK((on_hole_1 ? d : Eigen::Vector2d(-d)).dot(p_hole) > -kTol);
      } else {
        ++outer;  // squeezing the whole roll from outside
      }
    }
    CHECK(hole == 0);
    CHECK(wall > 0);
    CHECK(outer > 0);
    // Each line through the hole gives two wall grasps and one outer grasp.
    CHECK(wall >= 2 * 13 * 18);
  }
}

TEST_CASE("two touching boxes interfere both ways; a distant box does not") {
  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.04, 0, 0.08, 0.04), 0.05));
  scene.objects.push_back(object(3, box(0.3, 0.3, 0.34, 0.34), 0.05));
  CHECK(g::object_distance(scene.objects[0], scene.objects[1]) == Approx(0).margin(kTol));
  CHECK(g::object_distance(scene.objects[0], scene.objects[2]) == Approx(std::hypot(0.26, 0.26)).margin(kTol));
  auto hyps = sample_all(scene);
  const ObjectRanking r = g::rank_by_interference(scene, hyps);
  REQUIRE(r.interference.size() == 3);
  CHECK(r.interference[0][1] == 1);
  CHECK(r.interference[1][0] == 1);
  CHECK(r.interference[0][2] == 0);
  CHECK(r.interference[2][0] == 0);
  for (int i = 0; i < 3; ++i) CHECK(r.interference[i][i] == 1);
}

TEST_CASE("the interference matrix tests distance against interference_distance and height against the finger bottom") {
  Scene scene;
  scene.gripper.interference_distance = 0.015;
  // Gap of 10 mm (< 15 mm): interferes. Object 3 sits 20 mm away (> 15 mm): does not.
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.05, 0, 0.09, 0.04), 0.05));
  scene.objects.push_back(object(3, box(-0.06, 0, -0.02, 0.04), 0.05));
  // A flat object 10 mm from object 1 but only 10 mm high: below object 1's finger bottom
  // (0.05 - 0.02 = 0.03 m), while object 1 rises above the flat one's (max(0.005, -0.01)).
  scene.objects.push_back(object(4, box(0, 0.05, 0.04, 0.09), 0.01));
  auto hyps = sample_all(scene);
  const ObjectRanking r = g::rank_by_interference(scene, hyps);
  CHECK(r.interference[0][1] == 1);
  CHECK(r.interference[0][2] == 0);
  CHECK(r.interference[0][3] == 0);  // the flat neighbour is below the fingers of object 1
  CHECK(r.interference[3][0] == 1);  // ...but object 1 is in the way when grasping the flat one
}

TEST_CASE("the matrix's height test uses each object's first hypothesis, wherever the ranker's blocks split the list") {
  // The ranker reads the hypotheses in blocks of 64 on the thread pool: the first hypothesis of
  // an object that starts in the middle of a block, after another object's, gives its height.
  Scene scene;
  scene.gripper.interference_distance = 0.015;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));    // grasp height 0.03 m
  scene.objects.push_back(object(4, box(0, 0.05, 0.04, 0.09), 0.01)); // 10 mm high, 10 mm away
  std::vector<GraspHypothesis> flat = g::sample_parallel_lines(scene.objects[1], {});
  std::vector<GraspHypothesis> tall = g::sample_parallel_lines(scene.objects[0], {});
  REQUIRE(flat.size() > 64);
  REQUIRE(flat.size() % 64 != 0);  // the tall object's first hypothesis is inside a block
  const auto matrix_with = [&](std::size_t lowered) {
    std::vector<GraspHypothesis> hyps = flat;
    hyps.insert(hyps.end(), tall.begin(), tall.end());
    // A fingertip below the flat object's top in one of the tall object's hypotheses.
    hyps[flat.size() + lowered].approach_height_m = 0.005;
    return g::rank_by_interference(scene, hyps).interference;
  };
  CHECK(matrix_with(0)[0][1] == 1);  // the first one: the flat neighbour rises above it
  CHECK(matrix_with(1)[0][1] == 0);  // another one: the height stays the first one's 0.03 m
  CHECK(matrix_with(1)[1][0] == 1);
}

TEST_CASE("a finger that would land on a neighbour is rejected with its reason") {
  Scene scene;
  // Pad 2 of a 0-deg grasp on object 1 spans x in [0.045, 0.055]; object 2 starts at 0.047.
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.047, 0, 0.087, 0.04), 0.05));
  scene.gripper.opening_margin = 0;  // pads exactly as placed
  auto hyps = g::sample_parallel_lines(scene.objects[0], {});
  g::apply_stroke_filter(scene.gripper, hyps);
  const int rejected = g::apply_finger_collision_filter(scene, hyps);
  CHECK(rejected > 0);
  int checked_x = 0, kept_y = 0;
  for (const auto& h : hyps) {
    if (near_angle(h.yaw_rad, 0)) {
      ++checked_x;
      // Overlap x in [0.047, 0.055]: 8 mm deep.
      CHECK(h.rejected_reason == "finger_collision: finger 2 overlaps object 2");
    }
    if (near_angle(h.yaw_rad, 90)) {
      // Pads below y = 0 and above y = 0.04, beside object 2 (y in [0, 0.04]), never on it.
      CHECK_FALSE(h.rejected());
      ++kept_y;
    }
  }
  CHECK(checked_x > 0);
  CHECK(kept_y > 0);

  // The same neighbour lower than the pad bottom (0.03 m) is passed over.
  scene.objects[1].top_height_m = 0.02;
  auto low = g::sample_parallel_lines(scene.objects[0], {});
  CHECK(g::apply_finger_collision_filter(scene, low) == 0);
}

TEST_CASE("the finger-collision filter leaves earlier rejections alone and can test the object's own material") {
  // A U shape opening upwards: a 0-deg grasp across one arm puts a pad in the gap, where it is
  // clear; the full-width grasp across both arms is clear outside. With a 5 mm gap, pads
  // (5 mm clearance + 10 mm thick) next to the inner edges land on the other arm.
  const Polygon2d u = {{0, 0}, {0.045, 0}, {0.045, 0.05}, {0.025, 0.05}, {0.025, 0.01},
                       {0.02, 0.01},  {0.02, 0.05}, {0, 0.05}};
  Scene scene;
  scene.objects.push_back(object(1, u, 0.04));
  auto hyps = g::sample_parallel_lines(scene.objects[0], {});
  hyps[0].rejected_reason = "earlier";
  CHECK(g::apply_finger_collision_filter(scene, hyps) == 0);  // no neighbour at all
  CHECK(hyps[0].rejected_reason == "earlier");
  const int own = g::apply_finger_collision_filter(scene, hyps, {.include_own_object = true});
  CHECK(own > 0);
  bool saw_own = false;
  for (const auto& h : hyps)
    if (h.rejected_reason.find("its own object 1") != std::string::npos) saw_own = true;
  CHECK(saw_own);
}

TEST_CASE("the collision filter checks the pads out to where the opened fingers descend") {
  // Pad 2 of a 0-deg grasp on object 1 is placed over x in [0.045, 0.055]; the finger opens
  // opening_margin (5 mm) wider, so it descends over [0.050, 0.060]. A neighbour starting at
  // x = 0.057 is clear of the placed pad but under the opened finger.
  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.057, 0, 0.097, 0.04), 0.05));
  auto rejected_along_x = [&](double margin) {
    scene.gripper.opening_margin = margin;
    auto hyps = g::sample_parallel_lines(scene.objects[0], {});
    g::apply_stroke_filter(scene.gripper, hyps);
    g::apply_finger_collision_filter(scene, hyps);
    int along_x = 0, rejected = 0;
    for (const auto& h : hyps) {
      if (!near_angle(h.yaw_rad, 0)) continue;
      ++along_x;
      if (h.rejected_reason == "finger_collision: finger 2 overlaps object 2") ++rejected;
    }
    REQUIRE(along_x > 0);
    return std::pair{along_x, rejected};
  };
  const auto [with_margin, rejected_with_margin] = rejected_along_x(0.005);
  CHECK(rejected_with_margin == with_margin);
  const auto [without_margin, rejected_without_margin] = rejected_along_x(0.0);
  CHECK(without_margin == with_margin);
  CHECK(rejected_without_margin == 0);
}

TEST_CASE("fingers that would descend outside the camera's view are rejected with their reason") {
  // A Kinect-like camera 0.7 m above the table, looking straight down: image v grows towards
  // -y, and the bottom image row sees y = -0.306 m at the pads' 3 cm bottom height.
  RgbdFrame frame;
  frame.intrinsics = {640, 480, 525.0, 525.0, 319.5, 239.5};
  Eigen::Matrix4d camera_to_table = Eigen::Matrix4d::Identity();
  camera_to_table.block<3, 3>(0, 0) = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  camera_to_table(2, 3) = 0.7;
  frame.camera_to_table = camera_to_table;
  frame.has_camera_to_table = true;
  auto filtered = [&](const Polygon2d& outline, const RgbdFrame* f) {
    Scene scene;
    scene.frame = f;
    scene.objects.push_back(object(1, outline, 0.05));
    auto hyps = sample_all(scene);
    g::apply_stroke_filter(scene.gripper, hyps);
    const int rejected = g::apply_field_of_view_filter(scene, hyps);
    return std::pair{hyps, rejected};
  };
  // In the middle of the view: nothing is rejected.
  CHECK(filtered(box(-0.02, -0.02, 0.02, 0.02), &frame).second == 0);
  // Lying against the image's bottom edge (y = -0.30 .. -0.26): the pad behind the lower contact
  // of every grasp along y reaches y = -0.32; grasps along x near the far side stay in view.
  const Polygon2d at_edge = box(-0.02, -0.30, 0.02, -0.26);
  const auto [hyps, rejected] = filtered(at_edge, &frame);
  int along_y = 0, along_x_kept = 0;
  for (const auto& h : hyps) {
    if (h.rejected_reason.rfind("stroke", 0) == 0) continue;
    if (near_angle(h.yaw_rad, 90)) {
      ++along_y;
      CHECK(h.rejected_reason == "field_of_view: finger 1 descends outside the camera's view (unobserved space)");
    }
    if (near_angle(h.yaw_rad, 0) && !h.rejected()) {
      ++along_x_kept;
      CHECK(h.centre.y() > -0.3056 + 0.011);  // its pads, 11 mm to each side, stay in the view
    }
  }
  CHECK(along_y > 0);
  CHECK(along_x_kept > 0);
  CHECK(rejected > along_y);
  // Without a frame (pure geometry) the filter has nothing to check.
  CHECK(filtered(at_edge, nullptr).second == 0);
}

TEST_CASE("the field-of-view filter's per-object shortcut gives the pad-by-pad answer") {
  // The filter clears every grasp of an object at once when the object's envelope, grown by the
  // pads' reach, is seen whole; the others take the pad test. Oracle: each pad's eight corners
  // (bottom and top of its length) projected one by one. The camera is moved so that the image
  // border sweeps across the benchmark pile: objects wholly in view, cut by the border, and out.
  const Scene base = g::bench::pile_scene();
  const std::vector<GraspHypothesis> sampled = sample_all(base);
  int cut = 0, kept = 0;
  for (const Eigen::Vector2d& shift : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.33, 0), Eigen::Vector2d(-0.36, 0.05),
                                      Eigen::Vector2d(0.05, 0.22), Eigen::Vector2d(-0.1, -0.25)}) {
    INFO("camera shifted by (" << shift.x() << ", " << shift.y() << ") m");
    RgbdFrame frame;
    frame.intrinsics = {640, 480, 525.0, 525.0, 319.5, 239.5};
    Eigen::Matrix4d camera_to_table = Eigen::Matrix4d::Identity();
    camera_to_table.block<3, 3>(0, 0) = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    camera_to_table.block<3, 1>(0, 3) = Eigen::Vector3d(shift.x(), shift.y(), 0.7);
    frame.camera_to_table = camera_to_table;
    frame.has_camera_to_table = true;
    Scene scene = base;
    scene.frame = &frame;
    std::vector<GraspHypothesis> hyps = sampled;
    const int rejected = g::apply_field_of_view_filter(scene, hyps);
    const Eigen::Isometry3d table_to_camera = Eigen::Isometry3d(camera_to_table).inverse();
    const auto seen = [&](const Eigen::Vector2d& xy, double z) {
      const Eigen::Vector3d p = table_to_camera * Eigen::Vector3d(xy.x(), xy.y(), z);
      if (!(p.z() > 1e-6)) return false;
      const double u = 525.0 * p.x() / p.z() + 319.5, v = 525.0 * p.y() / p.z() + 239.5;
      const double border = g::FieldOfViewOptions{}.border_px;
      return u >= border && u <= 639 - border && v >= border && v <= 479 - border;
    };
    int expected_rejections = 0, mismatched = 0;
    for (const GraspHypothesis& h : hyps) {
      const g::FingerPads pads = g::finger_pads(h, scene.gripper);
      bool whole = true;
      for (const auto& footprint : pads.footprints)
        for (const Eigen::Vector2d& corner : footprint)
          whole = whole && seen(corner, pads.bottom_z) && seen(corner, pads.bottom_z + scene.gripper.finger_depth);
      expected_rejections += !whole;
      mismatched += whole == h.rejected();
    }
    CHECK(mismatched == 0);
    CHECK(rejected == expected_rejections);
    if (shift.norm() > 0) cut += rejected > 0 && rejected < static_cast<int>(hyps.size());
    kept += rejected < static_cast<int>(hyps.size());
  }
  CHECK(cut >= 3);  // the border did cut the pile
  CHECK(kept == 5);
}

TEST_CASE("interference scores are signed pad distances, set before the collision filter") {
  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.047, 0, 0.087, 0.04), 0.05));
  scene.gripper.opening_margin = 0;  // pads exactly as placed, for the hand-computed distances
  auto hyps = g::sample_parallel_lines(scene.objects[0], {});
  g::apply_stroke_filter(scene.gripper, hyps);
  g::apply_finger_collision_filter(scene, hyps);
  g::rank_by_interference(scene, hyps);
  bool saw_negative = false;
  for (const auto& h : hyps) {
    REQUIRE_FALSE(std::isnan(h.interference_score));
    if (near_angle(h.yaw_rad, 0)) {
      CHECK(h.interference_score == Approx(-0.008).margin(kTol));  // pad 2 is 8 mm into object 2
      saw_negative = true;
    }
    if (near_angle(h.yaw_rad, 90)) {
      // Pads span y in [-0.015, -0.005] and [0.045, 0.055], x within 11 mm of the centre:
      // 5 mm beside object 2 vertically, and 0.047 - (x + 0.011) away horizontally.
      const double dx = std::max(0.0, 0.047 - (h.centre.x() + 0.011));
      CHECK(h.interference_score == Approx(std::hypot(dx, 0.005)).margin(kTol));
    }
  }
  CHECK(saw_negative);
}

TEST_CASE("one isolated and two touching objects: the isolated one ranks first") {
  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.04, 0, 0.08, 0.04), 0.05));
  scene.objects.push_back(object(3, box(0.25, 0.2, 0.29, 0.24), 0.05));
  auto hyps = sample_all(scene);
  g::apply_stroke_filter(scene.gripper, hyps);
  g::apply_finger_collision_filter(scene, hyps);
  const ObjectRanking r = g::rank_by_interference(scene, hyps);
  REQUIRE(r.order.size() == 3);
  CHECK(r.order[0] == 3);
  CHECK(r.object_ids == std::vector<int>{1, 2, 3});
  // Isolated: every pad clearance is capped at 0.1 m and the row sum is 1 (the diagonal).
  CHECK(r.global_scores[2] == Approx(0.1).margin(kTol));
  CHECK(r.global_scores[0] < r.global_scores[2]);
  CHECK(r.global_scores[1] < r.global_scores[2]);
  // Grasps towards the neighbour penetrate it: the touching pair scores below zero.
  CHECK(r.global_scores[0] < 0);
  CHECK(r.global_scores[1] < 0);
  // Grasps of object 1 towards object 2 collide, and their scores are negative.
  bool negative_rejected = false;
  for (const auto& h : hyps)
    if (h.object_id == 1 && h.rejected_reason.rfind("finger_collision", 0) == 0 && h.interference_score < 0)
      negative_rejected = true;
  CHECK(negative_rejected);
}

TEST_CASE("objects without an in-stroke hypothesis rank last with a NaN global score") {
  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.2, 0.2), 0.05));   // too big for the stroke
  scene.objects.push_back(object(2, box(0.5, 0, 0.54, 0.04), 0.05));
  // Only 0 and 90 deg: every chord of the big box is 200 mm (other angles cut short corners).
  g::ParallelLinesOptions square;
  square.angle_step_deg = 90;
  auto hyps = sample_all(scene, square);
  const ObjectRanking r = g::rank_by_interference(scene, hyps);
  CHECK(std::isnan(r.global_scores[0]));
  CHECK(r.order == std::vector<int>{2, 1});
  for (const auto& h : hyps)
    if (h.object_id == 1 && h.width_m > scene.gripper.max_stroke) CHECK(std::isnan(h.interference_score));
}

TEST_CASE("a dust pan keeps only handle grasps") {
  // Fig. 8: a 200 x 200 mm blade (wider than the stroke both ways) with a 140 x 30 mm handle.
  const Polygon2d pan = {{0, -0.1},      {0.2, -0.1},    {0.2, -0.015}, {0.34, -0.015},
                         {0.34, 0.015},  {0.2, 0.015},   {0.2, 0.1},    {0, 0.1}};
  Scene scene;
  scene.objects.push_back(object(1, pan, 0.03));
  auto hyps = g::sample_parallel_lines(scene.objects[0], {});
  g::apply_stroke_filter(scene.gripper, hyps);
  g::apply_finger_collision_filter(scene, hyps);
  // In-stroke grasps off the handle exist only as chords across the blade's corners, whose
  // contact normals are 45 deg or more from the closing direction.
  int blade_after_stroke = 0;
  for (const auto& h : hyps)
    if (!h.rejected() && (h.contacts[0].position.x() < 0.2 - kTol || h.contacts[1].position.x() < 0.2 - kTol))
      ++blade_after_stroke;
  CHECK(blade_after_stroke > 0);
  // Flat pads with mu = 0.6 hold within atan(0.6) = 31 deg of the contact normal.
  g::apply_friction_cone_filter(scene, hyps);
  int handle = 0, perpendicular = 0;
  for (const auto& h : hyps) {
    if (h.rejected()) continue;
    ++handle;
    CHECK(h.contacts[0].position.x() >= 0.2 - kTol);
    CHECK(h.contacts[1].position.x() >= 0.2 - kTol);
    CHECK(std::abs(h.yaw_rad - std::numbers::pi / 2) <= std::atan(0.6) + kTol);
    if (near_angle(h.yaw_rad, 90)) {
      ++perpendicular;
      CHECK(h.width_m == Approx(0.03).margin(kTol));
    }
  }
  CHECK(handle > 0);
  // The handle is 140 mm long: 27 or 28 lines of 5 mm cross it at 90 deg.
  CHECK(perpendicular >= 27);
  const auto reason = std::find_if(hyps.begin(), hyps.end(), [](const GraspHypothesis& h) {
    return h.rejected_reason.rfind("friction_cone: contact", 0) == 0;
  });
  CHECK(reason != hyps.end());
}

TEST_CASE("grasp height never goes below the minimum finger clearance") {
  g::ParallelLinesOptions opt;
  opt.grasp_depth = 0.02;
  opt.min_finger_clearance = 0.008;
  const auto flat = g::sample_parallel_lines(object(1, box(0, 0, 0.03, 0.03), 0.012), opt);
  REQUIRE(!flat.empty());
  for (const auto& h : flat) {
    CHECK(h.approach_height_m == Approx(0.008).margin(kTol));
    CHECK(h.contacts[0].position.z() == Approx(0.008).margin(kTol));
  }
}

TEST_CASE("the volume falls back to the prism estimate when the segmenter reports none") {
  DetectedObject o = object(1, box(0, 0, 0.04, 0.05), 0.02);
  o.volume_m3 = 0;
  g::ParallelLinesOptions opt;
  opt.object_density = 1000;
  const auto h = g::sample_parallel_lines(o, opt);
  REQUIRE(!h.empty());
  CHECK(h[0].object_mass_kg == Approx(1000 * 0.04 * 0.05 * 0.02));
}

TEST_CASE("bad input names the object and the field") {
  DetectedObject o = object(7, box(0, 0, 0.04, 0.04), 0.05);
  o.polygon_m.resize(2);
  CHECK_THROWS_WITH(g::sample_parallel_lines(o, {}), Catch::Contains("object 7.polygon_m"));
  o = object(7, box(0, 0, 0.04, 0.04), 0.05);
  o.volume_m3 = kNaN;
  CHECK_THROWS_WITH(g::sample_parallel_lines(o, {}), Catch::Contains("object 7: volume_m3"));
  o = object(7, box(0, 0, 0.04, 0.04), 0.05);
  o.holes_m.push_back({{0.01, 0.01}, {0.02, kNaN}, {0.02, 0.02}});
  CHECK_THROWS_WITH(g::sample_parallel_lines(o, {}), Catch::Contains("object 7.holes_m[0]: vertex 1 is not finite"));
  g::ParallelLinesOptions opt;
  opt.line_spacing = 0;
  CHECK_THROWS_AS(g::sample_parallel_lines(object(1, box(0, 0, 0.04, 0.04), 0.05), opt), InputError);

  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  auto hyps = g::sample_parallel_lines(scene.objects[0], {});
  hyps[0].object_id = 99;
  CHECK_THROWS_WITH(g::rank_by_interference(scene, hyps), Catch::Contains("object 99"));
}

TEST_CASE("a hypothesis naming an object not in the scene is reported, the first one when several do") {
  // The filter and the ranker look the objects up block by block in parallel; the error must be
  // the one a serial pass gives: the first such hypothesis in order, on any number of threads.
  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.041, 0, 0.08, 0.04), 0.05));
  auto hyps = sample_all(scene);
  REQUIRE(hyps.size() > 300);
  hyps[150].object_id = 98;
  hyps[300].object_id = 99;
  const std::string first = "hypothesis " + std::to_string(hyps[150].index_in_object) + " names object 98";
  for (const int threads : {1, 2}) {
    INFO(threads << " thread(s)");
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    auto copy = hyps;
    CHECK_THROWS_WITH(g::apply_finger_collision_filter(scene, copy, {.include_own_object = true}),
                      Catch::Contains("finger_collision: " + first));
    copy = hyps;
    CHECK_THROWS_WITH(g::rank_by_interference(scene, copy), Catch::Contains("interference: " + first));
    // A rejected hypothesis is not looked up by the filter: the next unknown one is reported.
    copy = hyps;
    copy[150].rejected_reason = "stroke: rejected earlier";
    CHECK_THROWS_WITH(g::apply_finger_collision_filter(scene, copy, {.include_own_object = true}),
                      Catch::Contains("names object 99"));
  }
}

TEST_CASE("reachability rejects what the cell's inverse kinematics refuses") {
  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  auto hyps = g::sample_parallel_lines(scene.objects[0], {});
  CHECK(g::apply_reachability_filter(scene, hyps) == 0);  // no IK: everything reachable
  // A cell that only reaches x < 0.02 (the tool pose sits at the grasp centre).
  scene.reachable = [](const Pose& p) { return p.position.x() < 0.02; };
  const int rejected = g::apply_reachability_filter(scene, hyps);
  CHECK(rejected > 0);
  for (const auto& h : hyps) {
    if (h.centre.x() < 0.02 - kTol) CHECK_FALSE(h.rejected());
    if (h.centre.x() > 0.02 + kTol) CHECK(h.rejected_reason.rfind("reachability: no inverse-kinematics", 0) == 0);
  }
}

TEST_CASE("finger pads sit outside their contacts along the closing direction") {
  GraspHypothesis h;
  h.yaw_rad = 0;
  h.contacts[0].position = {0, 0, 0.03};
  h.contacts[1].position = {0.04, 0, 0.03};
  h.approach_height_m = 0.03;
  GripperDescription gripper;
  gripper.approach_clearance = 0.005;
  gripper.opening_margin = 0.004;
  gripper.finger_thickness = 0.01;
  gripper.finger_width = 0.022;
  const g::FingerPads pads = g::finger_pads(h, gripper);
  double xmin = 1, xmax = -1, ymax = -1;
  for (const auto& p : pads.footprints[0]) { xmin = std::min(xmin, p.x()); xmax = std::max(xmax, p.x()); ymax = std::max(ymax, p.y()); }
  // From the placement (5 mm out) to the opened finger's outer face (5 + 4 + 10 mm out).
  CHECK(xmin == Approx(-0.019).margin(kTol));
  CHECK(xmax == Approx(-0.005).margin(kTol));
  CHECK(ymax == Approx(0.011).margin(kTol));
  xmin = 1; xmax = -1;
  for (const auto& p : pads.footprints[1]) { xmin = std::min(xmin, p.x()); xmax = std::max(xmax, p.x()); }
  CHECK(xmin == Approx(0.045).margin(kTol));
  CHECK(xmax == Approx(0.059).margin(kTol));
  CHECK(pads.bottom_z == 0.03);
}

TEST_CASE("the shipped gripper descriptions load and drive the stroke filter") {
  const std::string dir = std::string(PILEGRASP_SOURCE_DIR) + "/configs/grippers/";
  const GripperDescription robotiq = load_gripper_description(dir + "robotiq_2f85.yaml");
  const GripperDescription franka = load_gripper_description(dir + "franka_hand.yaml");
  CHECK(robotiq.name == "robotiq_2f85");
  CHECK(robotiq.max_stroke == 0.085);
  CHECK(robotiq.interference_distance == Approx(robotiq.finger_thickness + robotiq.approach_clearance));
  CHECK(franka.name == "franka_hand");
  CHECK(franka.max_stroke == 0.080);
  // A 74 mm chord fits the 2F-85 with its pads' clearance (74 + 2 x 5 mm) but not the Franka
  // Hand; an 82 mm one exceeds the Franka Hand's stroke outright.
  std::vector<GraspHypothesis> hyps(2);
  hyps[0].width_m = 0.074;
  hyps[1].width_m = 0.082;
  CHECK(g::apply_stroke_filter(robotiq, hyps) == 1);
  CHECK_FALSE(hyps[0].rejected());
  CHECK(hyps[1].rejected_reason == "stroke: width 0.0820 m plus approach_clearance 0.0050 m each side exceeds max_stroke 0.0850 m");
  hyps[1].rejected_reason.clear();
  CHECK(g::apply_stroke_filter(franka, hyps) == 2);
  CHECK(hyps[0].rejected_reason == "stroke: width 0.0740 m plus approach_clearance 0.0050 m each side exceeds max_stroke 0.0800 m");
  CHECK(hyps[1].rejected_reason == "stroke: width 0.0820 m exceeds max_stroke 0.0800 m");
}

TEST_CASE("the plugin library exports every step and runs them through the interfaces") {
  PluginRegistry registry({PILEGRASP_PLUGIN_BUILD_DIR});
  registry.scan();
  auto make = [&](PluginKind kind, const std::string& name) {
    return Parameters::defaults(registry.find(kind, name).entry.schema);
  };
  PluginContext ctx;
  auto sampler = registry.create<GraspSampler>("parallel_lines", make(PluginKind::GraspSampler, "parallel_lines"), ctx);
  auto stroke = registry.create<GraspFilter>("stroke", make(PluginKind::GraspFilter, "stroke"), ctx);
  auto collision = registry.create<GraspFilter>("finger_collision", make(PluginKind::GraspFilter, "finger_collision"), ctx);
  auto reach = registry.create<GraspFilter>("reachability", make(PluginKind::GraspFilter, "reachability"), ctx);
  auto cone = registry.create<GraspFilter>("friction_cone", make(PluginKind::GraspFilter, "friction_cone"), ctx);
  auto ranker = registry.create<ObjectRanker>("interference", make(PluginKind::ObjectRanker, "interference"), ctx);

  Scene scene;
  scene.objects.push_back(object(1, box(0, 0, 0.04, 0.04), 0.05));
  scene.objects.push_back(object(2, box(0.047, 0, 0.087, 0.04), 0.05));
  scene.objects.push_back(object(3, box(0.3, 0.3, 0.33, 0.33), 0.05));
  std::vector<GraspHypothesis> hyps;
  for (const auto& o : scene.objects) {
    auto h = sampler->sample(scene, o);
    hyps.insert(hyps.end(), h.begin(), h.end());
  }
  // The plugin gives what the library gives.
  CHECK(hyps.size() == sample_all(scene).size());
  for (auto* f : {stroke.get(), collision.get(), reach.get(), cone.get()}) f->apply(scene, hyps);
  const ObjectRanking r = ranker->rank(scene, hyps);
  CHECK(r.order.front() == 3);
  CHECK(std::any_of(hyps.begin(), hyps.end(), [](const GraspHypothesis& h) {
    return h.rejected_reason.rfind("finger_collision:", 0) == 0;
  }));
}

TEST_CASE("the optimised interference ranking equals the straightforward one on the benchmark pile") {
  // The public ranker skips GEOS queries by envelope bounds on boundary chunks; the reference
  // asks GEOS for every candidate pad and object. Both compare the same segment pairs, so
  // they agree to rounding: 1e-9 m is ~1e7 ulps of 0.1 m, far above any rounding difference
  // and far below any geometric one (5 mm sampling).
  const Scene pile = g::bench::pile_scene();
  for (const double cap : {0.1, 0.02, 0.005}) {
    for (const double depth : {0.02, 0.035}) {
      INFO("max_clearance_score " << cap << ", grasp_depth " << depth);
      g::ParallelLinesOptions sampling;
      sampling.grasp_depth = depth;
      auto fast = sample_all(pile, sampling);
      g::apply_stroke_filter(pile.gripper, fast);
      g::apply_finger_collision_filter(pile, fast);
      auto slow = fast;
      const g::InterferenceOptions options{.max_clearance_score = cap};
      const ObjectRanking a = g::rank_by_interference(pile, fast, options);
      const ObjectRanking b = g::detail::rank_by_interference_reference(pile, slow, options);
      REQUIRE(fast.size() == slow.size());
      int scored = 0, below_cap = 0, negative = 0, mismatched = 0;
      for (std::size_t i = 0; i < fast.size(); ++i) {
        const double x = fast[i].interference_score, y = slow[i].interference_score;
        if (std::isnan(x) || std::isnan(y)) {
          mismatched += std::isnan(x) != std::isnan(y);
          continue;
        }
        ++scored;
        below_cap += y < cap;
        negative += y < 0;
        mismatched += !(std::abs(x - y) <= kTol);
      }
      CHECK(mismatched == 0);
      CHECK(scored > 2000);
      CHECK(below_cap > 0);
      if (cap == 0.1) CHECK(negative > 0);
      CHECK(a.interference == b.interference);
      CHECK(a.order == b.order);
      REQUIRE(a.global_scores.size() == b.global_scores.size());
      for (std::size_t i = 0; i < a.global_scores.size(); ++i)
        CHECK(a.global_scores[i] == Approx(b.global_scores[i]).margin(11 * kTol));
    }
  }
}


TEST_CASE("own-object test: a ragged contour of a straight-sided object is no bulge") {
  // Issue 6: the simulated two-layer whiteboard eraser lying on its side (sim_paper.yaml,
  // seed 5), as table_watershed reported it from the simulated Kinect: two touching strips
  // (handle and felt, 20 x 130 mm each) whose sides are ragged by 2-6 mm (staircase and depth
  // noise). Testing every wiggle as the object's own material rejected every hypothesis the
  // neighbour test left (no_feasible_grasp).
  const Polygon2d felt = {{-0.07345, -0.02910}, {-0.05896, -0.03117}, {-0.05896, -0.02290}, {-0.05696, -0.02190}, {-0.05696, -0.00169}, {-0.05495, 0.00332}, {-0.05595, 0.02027}, {-0.05395, 0.02327}, {-0.05495, 0.03531}, {-0.05295, 0.03930}, {-0.05395, 0.05525}, {-0.05095, 0.05926}, {-0.05195, 0.07321}, {-0.04990, 0.07526}, {-0.05190, 0.08226}, {-0.04975, 0.08441}, {-0.05426, 0.08892}, {-0.07308, 0.08787}, {-0.07101, 0.07857}, {-0.07330, 0.07627}, {-0.07106, 0.07515}, {-0.07397, 0.06546}, {-0.07297, 0.05054}, {-0.07496, 0.04756}, {-0.07496, 0.02356}, {-0.07699, 0.02051}, {-0.07501, 0.01157}, {-0.07830, 0.00827}, {-0.07596, 0.00710}, {-0.07596, 0.00350}, {-0.07896, -0.00450}, {-0.07896, -0.03020}};
  const Polygon2d handle = {{-0.03706, -0.03348}, {-0.04035, -0.03019}, {-0.04035, -0.02861}, {-0.03828, -0.02654}, {-0.03928, -0.02354}, {-0.03621, -0.02046}, {-0.03835, -0.01725}, {-0.03835, -0.01371}, {-0.03631, -0.01269}, {-0.03733, -0.00454}, {-0.03426, -0.00045}, {-0.03635, 0.00372}, {-0.03635, 0.01429}, {-0.03435, 0.01529}, {-0.03435, 0.02868}, {-0.03624, 0.03435}, {-0.03435, 0.03529}, {-0.03435, 0.04448}, {-0.03235, 0.04848}, {-0.03235, 0.07933}, {-0.02920, 0.08143}, {-0.03132, 0.08566}, {-0.03028, 0.08982}, {-0.03335, 0.09187}, {-0.03335, 0.09429}, {-0.04283, 0.09113}, {-0.04797, 0.09319}, {-0.05363, 0.08752}, {-0.05044, 0.08539}, {-0.05246, 0.07935}, {-0.05035, 0.07829}, {-0.05035, 0.07575}, {-0.05233, 0.07278}, {-0.05335, 0.06563}, {-0.05335, 0.03681}, {-0.05536, 0.03479}, {-0.05436, 0.02168}, {-0.05749, 0.01436}, {-0.05535, 0.01329}, {-0.05535, 0.00591}, {-0.05774, 0.00460}, {-0.05535, 0.00329}, {-0.05535, 0.00087}, {-0.05836, -0.00114}, {-0.05736, -0.02120}, {-0.05940, -0.02325}, {-0.05624, -0.03590}, {-0.04700, -0.03590}, {-0.04385, -0.03800}};
  Scene scene;
  scene.objects.push_back(object(1, handle, 0.05344));
  scene.objects.push_back(object(2, felt, 0.04826));
  std::vector<GraspHypothesis> sampled;
  for (const auto& o : scene.objects) {
    const auto h = g::sample_parallel_lines(o, {});
    sampled.insert(sampled.end(), h.begin(), h.end());
  }
  REQUIRE(sampled.size() > 100);
  const auto survivors = [&](const g::FingerCollisionOptions& options) {
    auto h = sampled;
    g::apply_stroke_filter(scene.gripper, h);
    g::apply_finger_collision_filter(scene, h, options);
    g::apply_friction_cone_filter(scene, h);
    return static_cast<int>(std::count_if(h.begin(), h.end(), [](const GraspHypothesis& x) { return !x.rejected(); }));
  };
  // The old behaviour: nothing survives.
  CHECK(survivors({.include_own_object = true, .own_object_tolerance = 0.0}) == 0);
  // Letting the contour reach up to 3 mm into a pad keeps chords across the strips. (The
  // default is 1 mm: with a 2-3 mm erosion, the earlier form of this tolerance, the pads of the
  // tape roll's off-centre chords came down on its outer wall in the precondition test;
  // docs/results.md.)
  CHECK(survivors({.include_own_object = true, .own_object_tolerance = 0.003}) > 0);
  CHECK(survivors({.include_own_object = true}) <= survivors({.include_own_object = true, .own_object_tolerance = 0.003}));
}

TEST_CASE("own-object test: the object must reach more than the tolerance into a pad, or bury a corner deeper") {
  // A 40 mm square with a 5 mm tab on its left side (y in [0.025, 0.030]) sticking out to
  // x = -(0.005 + depth). A 0-deg grasp along y = 0.02 has contact 1 at (0, 0.02), so pad 1
  // covers x in [-0.020, -0.005] (5 mm clearance, 5 mm opening margin, 10 mm thick) and
  // y in [0.009, 0.031] (22 mm wide): the tab reaches `depth` into it past its near side and
  // ends 1 mm short of its +y side. Inset by the tolerance t, the pad keeps x <= -0.005 - t
  // and y <= 0.031 - t: the tab meets it when depth > t (and t < 6 mm).
  GripperDescription gripper;
  gripper.approach_clearance = 0.005;
  gripper.opening_margin = 0.005;
  gripper.finger_thickness = 0.010;
  gripper.finger_width = 0.022;
  const auto with_tab = [](double depth, double y0 = 0.025, double y1 = 0.030) {
    return Polygon2d{{0, 0}, {0.04, 0}, {0.04, 0.04}, {0, 0.04}, {0, y1}, {-0.005 - depth, y1}, {-0.005 - depth, y0}, {0, y0}};
  };
  GraspHypothesis grasp;
  grasp.object_id = 1;
  grasp.contacts[0] = {Eigen::Vector3d(0, 0.02, 0.03), Eigen::Vector3d(-1, 0, 0)};
  grasp.contacts[1] = {Eigen::Vector3d(0.04, 0.02, 0.03), Eigen::Vector3d(1, 0, 0)};
  grasp.width_m = 0.04;
  grasp.yaw_rad = 0;
  grasp.centre = Eigen::Vector3d(0.02, 0.02, 0.03);
  grasp.approach_height_m = 0.03;
  const auto verdict_on = [&](const Polygon2d& outline, double tolerance) {
    Scene scene;
    scene.gripper = gripper;
    scene.objects.push_back(object(1, outline, 0.04));
    const g::FingerCollisionOptions options{.include_own_object = true, .own_object_tolerance = tolerance};
    std::vector<GraspHypothesis> fast{grasp}, reference{grasp};
    g::apply_finger_collision_filter(scene, fast, options);
    g::detail::apply_finger_collision_filter_reference(scene, reference, options);
    g::detail::release_scene_geometry();
    CHECK(fast[0].rejected_reason == reference[0].rejected_reason);
    return fast[0].rejected_reason;
  };
  const auto verdicts = [&](double depth, double tolerance, double y0 = 0.025, double y1 = 0.030) {
    return verdict_on(with_tab(depth, y0, y1), tolerance);
  };
  CHECK(verdicts(0.002, 0.0) == "finger_collision: finger 1 overlaps its own object 1");
  CHECK(verdicts(0.002, 0.001) == "finger_collision: finger 1 overlaps its own object 1");
  CHECK(verdicts(0.002, 0.003).empty());    // 2 mm in: within a 3 mm tolerance
  CHECK(verdicts(0.0005, 0.001).empty());   // 0.5 mm in: within the default
  CHECK(verdicts(0.015, 0.0055) == "finger_collision: finger 1 overlaps its own object 1");
  CHECK(verdicts(0.015, 0.0065).empty());   // the tab ends 1 mm short of the pad's side: 6 mm short of the inset one
  // A tab across the pad's middle (y in [0.016, 0.024]): an inset of 7.4 mm leaves the pad
  // x in [-0.0126, -0.0124], y in [0.0164, 0.0236]; 7.6 mm, over half its 15 mm length, leaves nothing.
  CHECK(verdicts(0.015, 0.0074, 0.016, 0.024) == "finger_collision: finger 1 overlaps its own object 1");
  CHECK(verdicts(0.015, 0.0076, 0.016, 0.024).empty());

  // An oblique side, x + y = 0.026 - 0.0012 sqrt(2), cuts off pad 1's corner (-0.005, 0.031)
  // 1.2 mm inside the object (the distance to that side; the others are 8 mm or more away).
  // The pad inset by 1 mm keeps its corner 1.41 mm along the diagonal, outside the object: the
  // corner rule rejects it. With 1.5 mm both rules let it pass.
  const double cut = 0.026 - 0.0012 * std::sqrt(2.0);
  const Polygon2d oblique = {{0, 0}, {0.04, 0}, {0.04, 0.04}, {-0.015, 0.04}, {-0.015, cut + 0.015}, {0, cut}};
  CHECK(verdict_on(oblique, 0.0) == "finger_collision: finger 1 overlaps its own object 1");
  CHECK(verdict_on(oblique, 0.001) == "finger_collision: finger 1 overlaps its own object 1");
  CHECK(verdict_on(oblique, 0.0015).empty());
  // Beyond half a pad side only the corner rule is left: a corner 1.2 mm deep passes 7.6 mm.
  CHECK(verdict_on(oblique, 0.0076).empty());
}

TEST_CASE("the tolerant own-object test still rejects pads on a real bulge") {
  // A 60 mm disc: chords near its rim put the pads' corners deep into the disc (the case the
  // own-object test exists for: off-centre chords across a disc or a roll's wall). A chord
  // 25 mm off the centre puts the inner pad corner 5 mm into the disc, so the disc reaches far
  // more than the 1 mm tolerance into the pad; the friction cone filter drops the moderately
  // off-centre ones anyway.
  Scene scene;
  scene.objects.push_back(object(1, circle(0, 0, 0.03, 64), 0.04));
  auto h = g::sample_parallel_lines(scene.objects[0], {});
  g::apply_finger_collision_filter(scene, h, {.include_own_object = true});
  int central_kept = 0, rim_rejected = 0, rim = 0;
  for (const auto& x : h) {
    const double offset = std::abs(Eigen::Vector2d(-std::sin(x.yaw_rad), std::cos(x.yaw_rad)).dot(x.centre.head<2>()));
    if (offset < 0.003) central_kept += x.rejected() ? 0 : 1;
    if (offset > 0.025) {
      ++rim;
      if (x.rejected_reason.find("its own object 1") != std::string::npos) ++rim_rejected;
    }
  }
  CHECK(central_kept > 0);
  REQUIRE(rim > 0);
  CHECK(rim_rejected == rim);
  CHECK_THROWS_WITH(g::apply_finger_collision_filter(scene, h, {.include_own_object = true, .own_object_tolerance = -1}),
                    Catch::Contains("own_object_tolerance"));
}

namespace {

/// A random pile (explicit seed): boxes, discs and a ring of random size, orientation and
/// height, dropped into a 0.3 x 0.3 m area so that many touch or overlap, contours with the
/// segmenter's vertex spacing and noise.
Scene random_pile(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  const auto uni = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  Scene pile;
  for (int k = 0; k < 11; ++k) {
    Polygon2d shape;
    std::vector<Polygon2d> holes;
    const int kind = k % 4;
    if (kind == 3) {
      const double r = uni(0.03, 0.045);
      shape = g::bench::ellipse(r, r, 40);
      holes.push_back(g::bench::ellipse(0.6 * r, 0.6 * r, 30, false));
    } else if (kind == 2) {
      shape = g::bench::ellipse(uni(0.015, 0.04), uni(0.015, 0.04), 32);
    } else {
      shape = g::bench::rect(uni(0.02, 0.1), uni(0.02, 0.06));
    }
    const double x = uni(0, 0.3), y = uni(0, 0.3), deg = uni(0, 180);
    DetectedObject o;
    o.id = k + 1;
    o.polygon_m = g::bench::densify(g::bench::place(shape, x, y, deg), 0.005, 0.0005, rng);
    for (const auto& h : holes) o.holes_m.push_back(g::bench::densify(g::bench::place(h, x, y, deg), 0.005, 0.0005, rng));
    o.top_height_m = uni(0.02, 0.08);
    pile.objects.push_back(std::move(o));
  }
  return pile;
}

}  // namespace

TEST_CASE("the optimised interference ranking equals the straightforward one on seeded random piles") {
  // Random piles (random_pile). The public ranker (envelope-culled CGAL segment
  // distances, GEOS for overlaps and penetration) must give the reference's scores
  // (GEOS for every candidate pad and object) to rounding: both take the minimum over the same
  // segment pairs, computed by two libraries in double precision, so they differ by a few
  // ulps of the 0.1 m cap (~1e-17 m); 1e-12 m leaves 1e5 of margin and is 1e7 below the
  // sampling scale. Matrix and order must be identical.
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    INFO("seed " << seed);
    const Scene pile = random_pile(seed);
    auto fast = sample_all(pile);
    g::apply_stroke_filter(pile.gripper, fast);
    g::apply_finger_collision_filter(pile, fast);
    auto slow = fast;
    const ObjectRanking a = g::rank_by_interference(pile, fast);
    const ObjectRanking b = g::detail::rank_by_interference_reference(pile, slow);
    REQUIRE(fast.size() == slow.size());
    int scored = 0, negative = 0, mismatched = 0;
    double worst = 0;
    for (std::size_t i = 0; i < fast.size(); ++i) {
      const double x = fast[i].interference_score, y = slow[i].interference_score;
      CHECK(fast[i].rejected_reason == slow[i].rejected_reason);
      if (std::isnan(x) || std::isnan(y)) {
        mismatched += std::isnan(x) != std::isnan(y);
        continue;
      }
      ++scored;
      negative += y < 0;
      worst = std::max(worst, std::abs(x - y));
      mismatched += !(std::abs(x - y) <= 1e-12);
    }
    INFO(scored << " scored, " << negative << " penetrating, largest difference " << worst << " m");
    CHECK(mismatched == 0);
    CHECK(scored > 1000);
    CHECK(negative > 0);
    CHECK(a.interference == b.interference);
    CHECK(a.order == b.order);
    REQUIRE(a.global_scores.size() == b.global_scores.size());
    for (std::size_t i = 0; i < a.global_scores.size(); ++i)
      CHECK(a.global_scores[i] == Approx(b.global_scores[i]).margin(1e-11));
  }
}

namespace {

/// Scores of `object_id`'s sampled in-stroke hypotheses through both rankers (which must agree).
std::vector<GraspHypothesis> scored(const Scene& scene, int object_id) {
  std::vector<GraspHypothesis> h;
  for (const auto& o : scene.objects)
    if (o.id == object_id) h = g::sample_parallel_lines(o, {});
  auto slow = h;
  g::rank_by_interference(scene, h);
  g::detail::rank_by_interference_reference(scene, slow);
  for (std::size_t i = 0; i < h.size(); ++i) {
    INFO("hypothesis " << i);
    if (std::isnan(h[i].interference_score)) {
      CHECK(std::isnan(slow[i].interference_score));
      continue;
    }
    // Two libraries, the same minimum over the same segments: rounding only (see above).
    CHECK(std::abs(h[i].interference_score - slow[i].interference_score) <= 1e-12);
  }
  return h;
}

}  // namespace

TEST_CASE("a pad overlapping two objects scores minus the larger penetration") {
  // Object 1 is grasped; pad 2 of its grasps along x spans x in [0.045, 0.055]. Object 2
  // touches object 1 (first in neighbour-gap order) and enters pad 2 by 1 mm; object 3 is
  // 8 mm from object 1 and enters it by 7 mm (pad corners 7 mm inside object 3). The score is
  // the minimum signed distance over all other objects: -7 mm, not the first overlap's -1 mm.
  const DetectedObject grasped = object(1, box(0, 0, 0.04, 0.04), 0.05);
  const DetectedObject shallow = object(2, box(0.04, -0.1, 0.046, 0.2), 0.05);
  const DetectedObject deep = object(3, box(0.048, -0.1, 0.2, 0.2), 0.05);
  Scene both, only_shallow, only_deep;
  for (Scene* s : {&both, &only_shallow, &only_deep}) s->gripper.opening_margin = 0;  // pads as placed
  both.objects = {grasped, shallow, deep};
  only_shallow.objects = {grasped, shallow};
  only_deep.objects = {grasped, deep};
  const auto h = scored(both, 1), hs = scored(only_shallow, 1), hd = scored(only_deep, 1);
  REQUIRE(h.size() == hs.size());
  REQUIRE(h.size() == hd.size());
  int along_x = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (std::isnan(h[i].interference_score)) continue;
    CHECK(h[i].interference_score == Approx(std::min(hs[i].interference_score, hd[i].interference_score)).margin(kTol));
    if (near_angle(h[i].yaw_rad, 0)) {
      ++along_x;
      CHECK(hs[i].interference_score == Approx(-0.001).margin(kTol));
      CHECK(h[i].interference_score == Approx(-0.007).margin(kTol));
    }
  }
  CHECK(along_x > 0);
}

TEST_CASE("reasons write fixed-point numbers exactly as std::to_chars does") {
  // The filters' reasons format thousands of numbers per plan with detail::write_fixed; its
  // text must be to_chars's (printf's "%.Nf") for every double, including exact ties (to even),
  // values a few ulps either side of a rounding midpoint, negatives that round to zero, and
  // magnitudes where the fast path hands over to to_chars.
  const auto expected = [](double v, int precision) {
    char buf[400];
    return std::string(buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, precision).ptr);
  };
  const auto written = [](double v, int precision) {
    char buf[32];
    return std::string(buf, g::detail::write_fixed(buf, v, precision));
  };
  std::vector<double> values{0.0, -0.0, 0.25, 0.75, 0.125, 2.5, 0.5, 1.5, -0.25, -0.04, -0.05, 0.05, 0.15, 0.35, 1e-300,
                             -1e-300, 999999999.99995, 1e9, -1e9, 1e20, std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const double magnitude = std::pow(10.0, -6 + 15 * unit(rng));
    values.push_back((i % 2 ? -1 : 1) * magnitude * unit(rng));
  }
  // Midpoints k + 0.5 at each precision and their neighbours within a few ulps.
  for (int precision = 0; precision <= 6; ++precision)
    for (int k = 0; k < 300; ++k) {
      double mid = (k * 37 + 0.5) / std::pow(10.0, precision);
      for (int ulps = 0; ulps < 3; ++ulps) mid = std::nextafter(mid, 0.0);
      for (int ulps = 0; ulps < 7; ++ulps, mid = std::nextafter(mid, 1e300)) values.push_back(mid);
    }
  int compared = 0;
  for (const double v : values)
    for (int precision = 0; precision <= 6; ++precision) {
      INFO(std::hexfloat << v << std::defaultfloat << " with " << precision << " digits");
      REQUIRE(written(v, precision) == expected(v, precision));
      ++compared;
    }
  CHECK(compared > 100000);
  CHECK(written(1e300, 4) == "1e+300");  // beyond 31 characters of fixed-point text: the shortest form
  CHECK(written(-1e30, 1) == "-1e+30");
  CHECK(written(0.25, 1) == "0.2");   // a tie goes to the even digit
  CHECK(written(-0.04, 1) == "-0.0"); // the sign of a negative value that rounds to zero stays
}

TEST_CASE("a pad shared by several pairs of one line scores as it does on its own") {
  // A line across a ring meets it four times: two wall grasps and the outer one, which shares
  // each of its pads with a wall grasp. The ranker scores such a pad once per run and reuses the
  // result when the other pad leaves the bound no higher; each score must still be the one the
  // hypothesis gets when it is ranked alone (no other pad of its run scored before it) and the
  // reference's. Neighbours: one touching the ring on +x (pads land on it: penetrations), one
  // 12 mm below it (clear distances), one low enough for the fingers to pass over it.
  const DetectedObject ring = object(1, circle(0, 0, 0.03, 64), 0.04, {circle(0, 0, 0.018, 64, false)});
  Scene scene;
  scene.objects = {ring, object(2, box(0.03, -0.02, 0.08, 0.05), 0.05), object(3, box(-0.06, -0.1, 0.02, -0.042), 0.05),
                   object(4, box(-0.09, -0.03, -0.035, 0.03), 0.001)};
  const std::vector<GraspHypothesis> h = scored(scene, 1);  // checks the reference's scores too
  // Pads that occur in more than one in-stroke hypothesis (same direction, finger and contact).
  std::map<std::tuple<double, int, double, double>, int> uses;
  for (const auto& x : h)
    if (!std::isnan(x.interference_score))
      for (int f = 0; f < 2; ++f)
        ++uses[{x.yaw_rad, f, x.contacts[f].position.x(), x.contacts[f].position.y()}];
  int sharing = 0, negative = 0, positive = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    INFO("hypothesis " << i);
    if (std::isnan(h[i].interference_score)) continue;
    bool shared = false;
    for (int f = 0; f < 2; ++f)
      shared = shared || uses[{h[i].yaw_rad, f, h[i].contacts[f].position.x(), h[i].contacts[f].position.y()}] > 1;
    if (!shared) continue;
    ++sharing;
    negative += h[i].interference_score < 0;
    positive += h[i].interference_score > 0 && h[i].interference_score < 0.1;
    std::vector<GraspHypothesis> alone{h[i]};
    g::rank_by_interference(scene, alone);
    CHECK(alone[0].interference_score == h[i].interference_score);  // the same minimum, bit for bit
  }
  CHECK(sharing > 100);
  CHECK(negative > 10);
  CHECK(positive > 10);
}

TEST_CASE("penetration depth into a repaired self-crossing contour (GEOSClipByRect fails on it) is computed") {
  // A self-crossing contour repaired by GEOSMakeValid into a multipolygon whose pieces meet
  // the pad's corner: GEOS 3.11's GEOSClipByRect builds a 3-point ring there and fails. The
  // gripper is scaled so every coordinate is a binary fraction (the failure needs the exact
  // coincidence): pad 2 of the hand-made grasp is the box [1.25, 1.75] x [0, 1]. Object 2
  // (the self-crossing one) is the second object the pad overlaps, after the shallow object 3.
  Scene scene;
  scene.gripper.max_stroke = 2.0;
  scene.gripper.finger_thickness = 0.5;
  scene.gripper.approach_clearance = 0.25;
  scene.gripper.finger_width = 1.0;
  scene.objects.push_back(object(1, box(0, 0, 1, 1), 1.0));
  const auto unit = [](double u, double v) { return Eigen::Vector2d(1.25 + 0.5 * u, v); };
  scene.objects.push_back(
      object(2, {unit(1, 0), unit(0.75, 0.5), unit(1.5, 1), unit(0, 0), unit(1.5, 0.5), unit(1.5, 1.5)}, 1.0));
  scene.objects.push_back(object(3, box(1.0, 0.875, 1.25 + 1.0 / 64, 3.0), 1.0));
  GraspHypothesis grasp;
  grasp.object_id = 1;
  grasp.yaw_rad = 0.0;
  grasp.width_m = 1.0;
  grasp.approach_height_m = 0.5;
  grasp.contacts[0].position = Eigen::Vector3d(0, 0.5, 0.5);
  grasp.contacts[0].normal = Eigen::Vector3d(-1, 0, 0);
  grasp.contacts[1].position = Eigen::Vector3d(1, 0.5, 0.5);
  grasp.contacts[1].normal = Eigen::Vector3d(1, 0, 0);
  grasp.centre = Eigen::Vector3d(0.5, 0.5, 0.5);
  std::vector<GraspHypothesis> fast{grasp}, slow{grasp};
  REQUIRE_NOTHROW(g::detail::rank_by_interference_reference(scene, slow));
  REQUIRE_NOTHROW(g::rank_by_interference(scene, fast));
  // Object 3 enters the pad by 1/64 m; object 2's pieces reach deeper (its vertex (1.625, 0.5)
  // lies 0.125 m inside the pad's near side, its vertex... at most half the pad's 0.5 m).
  CHECK(slow[0].interference_score < -1.0 / 64);
  CHECK(slow[0].interference_score >= -0.25);
  CHECK(std::abs(fast[0].interference_score - slow[0].interference_score) <= 1e-12);
}

TEST_CASE("the optimised finger-collision filter rejects what the straightforward one rejects, for the same reasons") {
  // The public filter decides most pads by envelopes and CGAL point-in-polygon tests where
  // those are exact, on the frame's cached geometry; the reference asks GEOS for every
  // candidate pad and object. Rejections are discrete: they must be identical.
  std::vector<Scene> piles{g::bench::pile_scene()};
  for (std::uint64_t seed = 1; seed <= 12; ++seed) piles.push_back(random_pile(seed));
  for (std::size_t p = 0; p < piles.size(); ++p) {
    for (const bool own : {false, true}) {
      for (const double tolerance : {0.0, 0.001, 0.003, 0.008}) {
        INFO("pile " << p << ", include_own_object " << own << ", own_object_tolerance " << tolerance);
        const g::FingerCollisionOptions options{.include_own_object = own, .own_object_tolerance = tolerance};
        auto fast = sample_all(piles[p]);
        g::apply_stroke_filter(piles[p].gripper, fast);
        auto slow = fast;
        const int a = g::apply_finger_collision_filter(piles[p], fast, options);
        const int b = g::detail::apply_finger_collision_filter_reference(piles[p], slow, options);
        CHECK(a == b);
        CHECK(a > 0);
        int mismatched = 0;
        for (std::size_t i = 0; i < fast.size(); ++i) mismatched += fast[i].rejected_reason != slow[i].rejected_reason;
        CHECK(mismatched == 0);
        g::rank_by_interference(piles[p], fast);  // frees the frame's geometry, as in a plan
      }
    }
  }
}

TEST_CASE("the frame geometry is built once per scene, shared by the filter and the ranker, and rebuilt for a new scene") {
  Scene scene = g::bench::pile_scene();
  const g::FingerCollisionOptions options{.include_own_object = true};
  const auto plan_once = [&](const Scene& s, std::vector<GraspHypothesis>& h) {
    h = sample_all(s);
    g::apply_stroke_filter(s.gripper, h);
    g::apply_finger_collision_filter(s, h, options);
    return g::rank_by_interference(s, h);
  };
  const auto reference = [&](const Scene& s, std::vector<GraspHypothesis>& h) {
    h = sample_all(s);
    g::apply_stroke_filter(s.gripper, h);
    g::detail::apply_finger_collision_filter_reference(s, h, options);
    return g::detail::rank_by_interference_reference(s, h);
  };
  const auto same = [](const std::vector<GraspHypothesis>& a, const std::vector<GraspHypothesis>& b) {
    REQUIRE(a.size() == b.size());
    int mismatched = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double x = a[i].interference_score, y = b[i].interference_score;
      mismatched += a[i].rejected_reason != b[i].rejected_reason ||
                    (std::isnan(x) ? !std::isnan(y) : !(std::abs(x - y) <= 1e-12));
    }
    return mismatched;
  };
  std::vector<GraspHypothesis> fast, slow;
  const int before = g::detail::scene_geometry_builds();
  plan_once(scene, fast);
  CHECK(g::detail::scene_geometry_builds() == before + 1);  // the ranker reused the filter's
  reference(scene, slow);
  CHECK(g::detail::scene_geometry_builds() == before + 1);  // the reference paths build their own
  CHECK(same(fast, slow) == 0);

  // Filter on one scene, rank a changed one: the ranker must not see the filter's geometry.
  std::vector<GraspHypothesis> h = sample_all(scene);
  g::apply_finger_collision_filter(scene, h, options);
  CHECK(g::detail::scene_geometry_builds() == before + 2);
  Scene moved = scene;
  for (auto& v : moved.objects[3].polygon_m) v.x() += 0.01;
  moved.objects[5].top_height_m += 0.01;
  std::vector<GraspHypothesis> moved_fast = sample_all(moved), moved_slow = moved_fast;
  const ObjectRanking a = g::rank_by_interference(moved, moved_fast);
  const ObjectRanking b = g::detail::rank_by_interference_reference(moved, moved_slow);
  CHECK(g::detail::scene_geometry_builds() == before + 3);
  CHECK(same(moved_fast, moved_slow) == 0);
  CHECK(a.interference == b.interference);
  CHECK(a.order == b.order);

  // A whole plan on the changed scene equals the reference there too.
  plan_once(moved, fast);
  reference(moved, slow);
  CHECK(same(fast, slow) == 0);
}

TEST_CASE("the material grid answers point-in-polygon as CGAL does from the rings, at and near the boundary") {
  // The filter's and the ranker's in_material decides most points from a per-object grid of
  // cells, each decided once; only cells a boundary segment's envelope touches ask CGAL. Points
  // on, just inside and just outside every edge and vertex (down to 1e-13 m, far inside any
  // cell's slack), and random points, must get CGAL's own answer from the rings.
  std::vector<DetectedObject> objects;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    const Scene pile = random_pile(seed);
    objects.insert(objects.end(), pile.objects.begin(), pile.objects.end());
  }
  objects.push_back(object(90, box(0, 0, 0.2, 0.0004), 0.02));  // a sliver thinner than a cell
  objects.push_back(object(91, circle(0.5, 0.5, 0.04, 40), 0.03, {circle(0.5, 0.5, 0.03, 30, false)}));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0, 1);
  int inside = 0, outside = 0;
  for (const DetectedObject& o : objects) {
    INFO("object " << o.id);
    std::vector<Eigen::Vector2d> points;
    double xmin = INFINITY, ymin = INFINITY, xmax = -INFINITY, ymax = -INFINITY;
    std::vector<Polygon2d> rings{o.polygon_m};
    rings.insert(rings.end(), o.holes_m.begin(), o.holes_m.end());
    for (const Polygon2d& ring : rings) {
      for (std::size_t k = 0; k < ring.size(); ++k) {
        const Eigen::Vector2d a = ring[k], b = ring[(k + 1) % ring.size()];
        xmin = std::min(xmin, a.x()), ymin = std::min(ymin, a.y()), xmax = std::max(xmax, a.x()), ymax = std::max(ymax, a.y());
        const Eigen::Vector2d normal = Eigen::Vector2d(b.y() - a.y(), a.x() - b.x()).normalized();
        points.push_back(a);
        for (const double t : {0.25, 0.5}) {
          const Eigen::Vector2d on = a + t * (b - a);
          points.push_back(on);
          for (const double d : {1e-13, 1e-10, 1e-6, 1e-3}) {
            points.push_back(on + d * normal);
            points.push_back(on - d * normal);
          }
        }
      }
    }
    for (int k = 0; k < 3000; ++k)
      points.emplace_back(xmin - 0.01 + (xmax - xmin + 0.02) * u01(rng), ymin - 0.01 + (ymax - ymin + 0.02) * u01(rng));
    const std::vector<bool> by_grid = g::detail::in_material(o, points, true);
    const std::vector<bool> by_rings = g::detail::in_material(o, points, false);
    REQUIRE(by_grid.size() == points.size());
    int mismatched = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      mismatched += by_grid[k] != by_rings[k];
      (by_rings[k] ? inside : outside) += 1;
    }
    CHECK(mismatched == 0);
  }
  CHECK(inside > 10000);
  CHECK(outside > 10000);
}

TEST_CASE("the filters and the ranker give the same results on one thread as on all of them") {
  // Work is split into runs of one object and direction whatever the thread count, so the
  // results are bit for bit the same (scores compared with ==, not a tolerance).
  const g::FingerCollisionOptions options{.include_own_object = true};
  const auto run = [&](const Scene& s, std::vector<GraspHypothesis>& h) {
    h = sample_all(s);
    g::apply_stroke_filter(s.gripper, h);
    g::apply_friction_cone_filter(s, h);
    g::apply_finger_collision_filter(s, h, options);
    g::apply_reachability_filter(s, h);
    return g::rank_by_interference(s, h);
  };
  for (const std::uint64_t seed : {1u, 2u}) {
    INFO("seed " << seed);
    Scene pile = random_pile(seed);
    // A pure function, as Cell::reachable must be (the filter calls it from several threads).
    pile.reachable = [](const Pose& p) { return p.position.x() < 0.15; };
    std::vector<GraspHypothesis> serial, parallel;
    ObjectRanking one;
    {
      const tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
      one = run(pile, serial);
    }
    const ObjectRanking all = run(pile, parallel);
    REQUIRE(serial.size() == parallel.size());
    int differ = 0, scored = 0;
    for (std::size_t i = 0; i < serial.size(); ++i) {
      const double a = serial[i].interference_score, b = parallel[i].interference_score;
      differ += serial[i].rejected_reason != parallel[i].rejected_reason || (std::isnan(a) ? !std::isnan(b) : !(a == b));
      scored += !std::isnan(a);
    }
    for (const std::string prefix : {"stroke:", "friction_cone:", "finger_collision:", "reachability:"}) {
      INFO(prefix);  // every filter rejected something
      CHECK(std::count_if(serial.begin(), serial.end(), [&](const GraspHypothesis& h) { return h.rejected_reason.rfind(prefix, 0) == 0; }) > 0);
    }
    CHECK(differ == 0);
    CHECK(scored > 1000);
    CHECK(one.interference == all.interference);
    CHECK(one.order == all.order);
    REQUIRE(one.global_scores.size() == all.global_scores.size());
    for (std::size_t i = 0; i < one.global_scores.size(); ++i)
      CHECK((one.global_scores[i] == all.global_scores[i] || (std::isnan(one.global_scores[i]) && std::isnan(all.global_scores[i]))));
  }
}
