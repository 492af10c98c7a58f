#pragma once
// Kinect v1 depth noise for a simulated sensor (hardware-protocols notes §3.5): axial noise
// growing with z^2 (Nguyen, Izadi & Lovell 2012), lateral jitter, 11-bit disparity
// quantisation (glpclview model), and invalid pixels at projector shadows, depth edges and
// grazing angles.
#include <pilegrasp/sim/sim_cell.hpp>

#include <cstdint>
#include <random>
#include <vector>

namespace pilegrasp::sim {

struct KinectNoiseSettings {
  bool enabled = true;
  double baseline = 0.075;          ///< m, IR projector to camera, along camera +x
  double min_depth = 0.5;           ///< m, nearer is invalid
  double max_incidence_deg = 80.0;  ///< beyond this angle to the normal, invalid
  double edge_jump = 0.02;          ///< m, a neighbour this much nearer/farther makes an edge pixel
  double edge_dropout = 0.3;        ///< probability an edge pixel is invalid
  double colour_sigma = 2.0;        ///< RGB noise, grey levels
};

constexpr std::uint16_t kKinectRawInvalid = 2047;
/// Axial standard deviation (m) at depth z (m) and incidence theta (rad).
double kinect_axial_sigma(double z, double theta);
/// Lateral standard deviation in pixels.
double kinect_lateral_sigma_px(double theta);
/// Depth step of one raw disparity unit at z (m).
double kinect_depth_step(double z);
/// 11-bit raw value for depth z, kKinectRawInvalid when out of range.
std::uint16_t kinect_raw_from_depth(double z);
/// Depth (m) of a raw value, NaN for invalid values.
double kinect_depth_from_raw(std::uint16_t raw);

struct KinectImage {
  std::vector<float> depth;        ///< m, NaN invalid
  std::vector<std::uint16_t> raw;  ///< 11-bit, 2047 invalid
  std::vector<std::uint8_t> rgb;
};

/// Applies the model to a clean render (noise off: quantisation and invalid ranges only).
KinectImage apply_kinect_noise(const RenderBuffers& clean, const CameraIntrinsics& intrinsics, const KinectNoiseSettings& s,
                               std::mt19937_64& rng);

/// Writes frames as a libfreenect 0.5 `fakenect` dump (INDEX.txt, d-*.pgm 11-bit little-endian,
/// r-*.ppm, a-*.dump), so the real Kinect driver can replay simulated scenes.
class FakenectWriter {
 public:
  /// Creates the folder; throws InputError naming it on failure.
  explicit FakenectWriter(std::string directory);
  void write(const KinectImage& image, int width, int height, double time_s);
  [[nodiscard]] int frames() const { return frames_; }

 private:
  std::string directory_;
  int frames_ = 0;
};

}  // namespace pilegrasp::sim
