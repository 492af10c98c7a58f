#pragma once
// Writes fakenect (libfreenect 0.5.3 replay) dumps from rendered scenes: INDEX.txt, depth
// `P5 640 480 65535` with little-endian 11-bit values, RGB `P6 640 480 255`, 12-byte tilt files.
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace pilegrasp::test {

struct FakenectFrame {
  std::vector<std::uint16_t> depth;  ///< 640x480 raw 11-bit
  std::vector<std::uint8_t> rgb;     ///< 640x480x3
  double time_s = 0;
  std::uint32_t depth_timestamp = 0, rgb_timestamp = 0;
};

void write_fakenect_dump(const std::string& dir, const std::vector<FakenectFrame>& frames);

/// A table plane seen by the depth camera with a box on it (top face only, seen from above).
struct TableBoxScene {
  Eigen::Vector3d plane_normal{0.0, -0.06, -1.0};  ///< towards the camera (normalised on use)
  double plane_distance = 1.0;                      ///< n . p = -d for table points, camera frame
  double box_height = 0.10;                         ///< m above the table
  Eigen::Vector2d box_min{-0.10, -0.06}, box_max{0.06, 0.07};  ///< box top extent in camera x, y
  int shadow_width_px = 8;                          ///< invalid strip left of the box (IR shadow)
  double fx = 580, fy = 580, cx = 319.5, cy = 239.5;  ///< depth camera
};
/// Renders one frame with Nguyen et al. 2012 axial noise (seeded) and 11-bit quantisation.
FakenectFrame render_table_box(const TableBoxScene& scene, std::uint64_t seed);

}  // namespace pilegrasp::test
