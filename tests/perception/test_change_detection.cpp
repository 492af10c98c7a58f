// Change detection between iterations on noisy synthetic frames.
#include <catch2/catch.hpp>

#include "synthetic_scene.hpp"

#include <pilegrasp_perception/perception.hpp>

#include <algorithm>

using namespace pilegrasp;
using namespace pilegrasp::testing;
namespace pp = pilegrasp::perception;

namespace {

// Kinect-like noise: 2 mm depth, 4 grey levels colour, 1% drop-outs; every frame its own seed.
RenderOptions noisy(std::uint64_t seed) {
  RenderOptions ro;
  ro.depth_noise_sd = 0.002;
  ro.color_noise_sd = 4;
  ro.invalid_fraction = 0.01;
  ro.seed = seed;
  return ro;
}

std::vector<Shape> three_objects() {
  return {make_box(-0.1, 0.05, 0.06, 0.05, 0.04, 0.3, {200, 50, 40}),
          make_cylinder(0.08, 0.06, 0.03, 0.05, {40, 60, 200}),
          make_box(0.0, -0.08, 0.08, 0.04, 0.03, -0.2, {230, 210, 40})};
}

const DetectedObject& nearest(const std::vector<DetectedObject>& objects, double x, double y) {
  REQUIRE(!objects.empty());
  return *std::min_element(objects.begin(), objects.end(), [&](const auto& a, const auto& b) {
    return (a.centroid_m.template head<2>() - Eigen::Vector2d(x, y)).norm() <
           (b.centroid_m.template head<2>() - Eigen::Vector2d(x, y)).norm();
  });
}

}  // namespace

TEST_CASE("first frame: every object is changed and gets an id", "[perception][change]") {
  const auto scene = render(three_objects(), overhead_camera(), noisy(1));
  auto objects = pp::segment_table_watershed(scene.frame, {});
  int next_id = 1;
  const auto report = pp::detect_changes(nullptr, {}, scene.frame, objects, {}, next_id);
  CHECK(report.changed_ids.size() == 3);
  CHECK(report.kept_ids.empty());
  CHECK(next_id == 4);
}

TEST_CASE("a still but noisy scene reports nothing changed", "[perception][change]") {
  const auto a = render(three_objects(), overhead_camera(), noisy(1));
  const auto b = render(three_objects(), overhead_camera(), noisy(2));
  auto prev = pp::segment_table_watershed(a.frame, {});
  int next_id = 1;
  pp::detect_changes(nullptr, {}, a.frame, prev, {}, next_id);
  auto cur = pp::segment_table_watershed(b.frame, {});
  REQUIRE(cur.size() == 3);
  const auto report = pp::detect_changes(&a.frame, prev, b.frame, cur, {}, next_id);
  CHECK(report.changed_ids.empty());
  CHECK(report.kept_ids.size() == 3);
  CHECK(std::count(report.changed_region.data.begin(), report.changed_region.data.end(), 255) == 0);
  for (const auto& o : cur) {
    CHECK_FALSE(o.changed);
    // Same id as the previous object at the same place.
    CHECK(nearest(prev, o.centroid_m.x(), o.centroid_m.y()).id == o.id);
  }
}

TEST_CASE("moving one object flags exactly that object", "[perception][change]") {
  auto shapes = three_objects();
  const auto a = render(shapes, overhead_camera(), noisy(3));
  shapes[1].centre += Eigen::Vector2d(0.0, -0.05);  // the cylinder slides 5 cm
  const auto b = render(shapes, overhead_camera(), noisy(4));
  auto prev = pp::segment_table_watershed(a.frame, {});
  int next_id = 1;
  pp::detect_changes(nullptr, {}, a.frame, prev, {}, next_id);
  auto cur = pp::segment_table_watershed(b.frame, {});
  REQUIRE(cur.size() == 3);
  const auto report = pp::detect_changes(&a.frame, prev, b.frame, cur, {}, next_id);
  REQUIRE(report.changed_ids.size() == 1);
  CHECK(report.kept_ids.size() == 2);
  const auto& moved = nearest(cur, 0.08, 0.01);
  CHECK(moved.changed);
  CHECK(report.changed_ids[0] == moved.id);
  CHECK(moved.id == 4);  // no IoU >= 0.5 with its old mask: a new id
  CHECK(nearest(cur, -0.1, 0.05).id == nearest(prev, -0.1, 0.05).id);
  CHECK(nearest(cur, 0.0, -0.08).id == nearest(prev, 0.0, -0.08).id);
}

TEST_CASE("a nudged object keeps its id but is changed; a removed one frees nothing", "[perception][change]") {
  auto shapes = three_objects();
  const auto a = render(shapes, overhead_camera(), noisy(5));
  shapes[0].centre += Eigen::Vector2d(0.006, 0.0);  // 6 mm: IoU stays above 0.5
  shapes.erase(shapes.begin() + 2);                  // the yellow box was picked
  const auto b = render(shapes, overhead_camera(), noisy(6));
  auto prev = pp::segment_table_watershed(a.frame, {});
  int next_id = 1;
  pp::detect_changes(nullptr, {}, a.frame, prev, {}, next_id);
  auto cur = pp::segment_table_watershed(b.frame, {});
  REQUIRE(cur.size() == 2);
  const auto report = pp::detect_changes(&a.frame, prev, b.frame, cur, {}, next_id);
  const auto& nudged = nearest(cur, -0.094, 0.05);
  CHECK(nudged.id == nearest(prev, -0.1, 0.05).id);
  CHECK(nudged.changed);
  CHECK_FALSE(nearest(cur, 0.08, 0.06).changed);
  CHECK(report.changed_ids.size() == 1);
  CHECK(report.kept_ids.size() == 1);
}

TEST_CASE("mask IoU", "[perception][change]") {
  Mask a = Mask::full_frame(4, 1), b = Mask::full_frame(4, 1);
  a.data = {255, 255, 0, 0};
  b.data = {0, 255, 255, 0};
  CHECK(pp::mask_iou(a, b) == Approx(1.0 / 3.0));
  CHECK(pp::mask_iou(a, a) == Approx(1.0));
  CHECK(pp::mask_iou(a, Mask::full_frame(2, 1, 255)) == 0.0);  // another frame size
  // The same pixels stored over other rectangles give the same IoU.
  Mask a_roi = Mask::region(4, 1, 0, 0, 2, 1, 255);   // pixels 0, 1
  Mask b_roi = Mask::region(4, 1, 1, 0, 3, 1);        // pixels 1..3, of which 1 and 2 set
  b_roi.data = {255, 255, 0};
  CHECK(pp::mask_iou(a_roi, b_roi) == Approx(1.0 / 3.0));
  CHECK(pp::mask_iou(a_roi, b) == Approx(1.0 / 3.0));
  CHECK(pp::mask_iou(Mask::region(4, 1, 3, 0, 1, 1, 255), a_roi) == 0.0);  // disjoint rectangles
}

TEST_CASE("a mask stores only its rectangle", "[perception][change]") {
  Mask m = Mask::region(10, 8, 3, 2, 4, 3);
  REQUIRE(m.consistent());
  CHECK(m.data.size() == 12);
  m.at_roi(4, 3) = 255;
  CHECK(m.at(4, 3) == 255);
  CHECK(m.at(3, 2) == 0);
  CHECK(m.at(0, 0) == 0);   // outside the rectangle reads as 0
  CHECK(m.at(9, 7) == 0);
  CHECK_FALSE(m.empty());
  CHECK(Mask{}.empty());
  m.roi_width = 8;  // would reach past the frame's right edge
  CHECK_FALSE(m.consistent());
}
