#pragma once
// Synthetic table-top scenes for perception tests: boxes, cylinders and rings (a cylinder with
// a hole) standing on the table plane z = 0, ray-cast into colour + depth with a pinhole camera.
// Usable by other components' tests (include this header, compile synthetic_scene.cpp, link OpenCV).
#include <pilegrasp/types.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace pilegrasp::testing {

using Rgb = std::array<std::uint8_t, 3>;

struct Shape {
  enum class Kind { Box, Cylinder, Ring };
  Kind kind = Kind::Box;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< table frame, m
  double yaw = 0.0;                                  ///< rad (boxes)
  Eigen::Vector2d size = Eigen::Vector2d(0.05, 0.05); ///< box x, y extent, m
  double radius = 0.03;                              ///< cylinder / ring outer radius, m
  double inner_radius = 0.0;                         ///< ring hole radius, m
  double base = 0.0;                                 ///< bottom height (stacking), m
  double height = 0.05;                              ///< m
  Rgb color{200, 60, 40};
  [[nodiscard]] double top() const { return base + height; }
};

Shape make_box(double x, double y, double sx, double sy, double height, double yaw, Rgb color, double base = 0.0);
Shape make_cylinder(double x, double y, double radius, double height, Rgb color, double base = 0.0);
Shape make_ring(double x, double y, double outer, double inner, double height, Rgb color);

struct SyntheticCamera {
  CameraIntrinsics intrinsics;
  Eigen::Matrix4d camera_to_table = Eigen::Matrix4d::Identity();
};

/// A camera looking straight down from `height` above the table point (x, y); image x along
/// table x, image y along table -y.
SyntheticCamera overhead_camera(double height = 0.8, double x = 0.0, double y = 0.0, int width = 640,
                                int image_height = 480, double focal = 525.0);
/// A camera at `position` (table frame) looking at `target`, image x roughly horizontal.
SyntheticCamera look_at_camera(const Eigen::Vector3d& position, const Eigen::Vector3d& target, int width = 640,
                               int image_height = 480, double focal = 525.0);

struct RenderOptions {
  Rgb table_color{60, 160, 60};
  double depth_noise_sd = 0.0;       ///< m, Gaussian
  double color_noise_sd = 0.0;       ///< grey levels, Gaussian per channel
  double invalid_fraction = 0.0;     ///< random pixels without depth
  bool zero_for_invalid = false;     ///< invalid depth written as 0 instead of NaN
  double table_half_extent = 10.0;   ///< m; rays missing the table get no depth
  std::uint64_t seed = 1;
  bool give_camera_to_table = true;  ///< false: the segmenter must fit the table plane
};

struct RenderedScene {
  RgbdFrame frame;
  std::vector<int> labels;  ///< per pixel: 0 = table / nothing, i + 1 = shapes[i]
};

RenderedScene render(const std::vector<Shape>& shapes, const SyntheticCamera& camera, const RenderOptions& options = {});

/// Top-view outline (table frame, counter-clockwise) and holes (clockwise) of a shape.
Polygon2d footprint(const Shape& shape, int segments = 180);
std::vector<Polygon2d> footprint_holes(const Shape& shape, int segments = 180);

/// IoU of two polygons with holes, by rasterising both on a `cell` grid.
double polygon_iou(const Polygon2d& a, const std::vector<Polygon2d>& a_holes, const Polygon2d& b,
                   const std::vector<Polygon2d>& b_holes, double cell = 0.0002);

/// An 11-object pile (boxes, cylinders, a ring; touching, some stacked) for benchmarks.
std::vector<Shape> eleven_object_pile(std::uint64_t seed = 7);

}  // namespace pilegrasp::testing
