#pragma once
// Kinect v1 on libfreenect 0.5.3 (sync API): 11-bit raw depth converted to metres here (never
// MM/REGISTERED: the fakenect replay library aborts on them), 2047 -> NaN, depth registered
// to the colour camera, depth/RGB paired by timestamp, and an own deadline around the sync
// calls (they block with no timeout). libfreenect stays in the .cpp.
#include <pilegrasp/devices.hpp>

#include <Eigen/Geometry>

#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

namespace pilegrasp::kinect {

inline constexpr int kWidth = 640;
inline constexpr int kHeight = 480;
inline constexpr std::uint16_t kRawNoValue = 2047;

/// glpclview model z = 1 / (-0.0030711 raw + 3.3309495); NaN for 2047, for raw values whose
/// model depth is not positive, and outside [min_m, max_m].
float raw_to_metres(std::uint16_t raw, double min_m = 0.4, double max_m = 8.0);
/// Inverse (rounded); 2047 when z is not representable.
std::uint16_t metres_to_raw(double z);

struct Registration {
  CameraIntrinsics depth{kWidth, kHeight, 580.0, 580.0, 319.5, 239.5};
  CameraIntrinsics color{kWidth, kHeight, 525.0, 525.0, 319.5, 239.5};
  Eigen::Isometry3d depth_to_color = Eigen::Isometry3d::Identity();  ///< p_color = T * p_depth
};
/// Depth (metres, depth camera grid) -> depth on the colour grid; nearest surface wins.
std::vector<float> register_to_color(const std::vector<float>& depth_m, const Registration& r);

struct RawImage {
  std::vector<std::uint16_t> depth;  ///< 640x480 11-bit
  std::vector<std::uint8_t> rgb;     ///< 640x480x3
  std::uint32_t timestamp = 0;
};

/// Where raw frames come from (libfreenect, or a test double). Calls may block.
class RawSource {
 public:
  virtual ~RawSource() = default;
  /// 0 on success (libfreenect convention), non-zero on failure.
  virtual int get_depth(RawImage& out) = 0;
  virtual int get_video(RawImage& out) = 0;
  /// After a failure: drop the device so the next call reopens it.
  virtual void reset() {}
};
std::unique_ptr<RawSource> make_freenect_source(int device_index);

struct KinectSettings {
  Registration registration;
  double min_depth_m = 0.4;
  double max_depth_m = 8.0;
  std::uint32_t max_skew_ticks = 20000;  ///< |t_depth - t_rgb| accepted as one frame
  double tick_rate_hz = 60e6;            ///< device timestamp ticks per second (for timestamp_s)
  bool fail_on_all_invalid = true;
};

/// Pairs depth and RGB by timestamp under a deadline; all sync calls run on one worker thread.
class KinectGrabber {
 public:
  KinectGrabber(std::unique_ptr<RawSource> source, KinectSettings settings);
  ~KinectGrabber();
  Result<RgbdFrame> grab(std::chrono::milliseconds deadline);
  [[nodiscard]] bool wedged() const;  ///< a sync call has not returned (device lost / end of replay)
 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

class KinectCamera final : public pilegrasp::Camera {
 public:
  static ParamSchema schema();
  void attach(std::unique_ptr<KinectGrabber> grabber) { grabber_ = std::move(grabber); }
 protected:
  void do_configure(const Parameters& p) override;
  Result<RgbdFrame> do_grab(std::chrono::milliseconds deadline) override;
 private:
  std::unique_ptr<KinectGrabber> grabber_;
};

}  // namespace pilegrasp::kinect
