#include <pilegrasp/sim/kinect_noise.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pilegrasp::sim {
namespace {
constexpr double kHalfPi = 1.5707963267948966;
// glpclview: z = 1 / (-0.0030711 raw + 3.3309495)
constexpr double kRawA = -0.0030711, kRawB = 3.3309495;

/// Standard normal samples from a seeded table indexed by xorshift64*: a frame needs ~1.5 M
/// draws, and std::normal_distribution costs ~150 ms for that on this machine.
class FastGauss {
 public:
  explicit FastGauss(std::mt19937_64& rng) : state_(rng() | 1ULL) {
    static const std::vector<double> table = [] {
      std::mt19937_64 table_rng(0x9e3779b97f4a7c15ULL);
      std::normal_distribution<double> g(0.0, 1.0);
      std::vector<double> t(1 << 16);
      for (auto& x : t) x = g(table_rng);
      return t;
    }();
    table_ = &table;
  }
  double operator()() { return (*table_)[next() >> 48]; }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t next() {
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    return state_ * 0x2545F4914F6CDD1DULL;
  }
  std::uint64_t state_;
  const std::vector<double>* table_;
};
}  // namespace

double kinect_axial_sigma(double z, double theta) {
  double s = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
  const double limit = 60.0 * kHalfPi / 90.0;
  if (theta > limit) s += 0.0001 * theta * theta / (std::sqrt(z) * (kHalfPi - theta) * (kHalfPi - theta));
  return s;
}

double kinect_lateral_sigma_px(double theta) { return 0.8 + 0.035 * theta / std::max(1e-3, kHalfPi - theta); }

double kinect_depth_step(double z) { return -kRawA * z * z; }

std::uint16_t kinect_raw_from_depth(double z) {
  if (!(z > 0) || !std::isfinite(z)) return kKinectRawInvalid;
  const double raw = std::round((1.0 / z - kRawB) / kRawA);
  if (raw < 0 || raw >= 1084) return kKinectRawInvalid;  // 1084 and beyond: infinitely far
  return static_cast<std::uint16_t>(raw);
}

double kinect_depth_from_raw(std::uint16_t raw) {
  if (raw >= 1084) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 / (kRawA * raw + kRawB);
}

KinectImage apply_kinect_noise(const RenderBuffers& clean, const CameraIntrinsics& in, const KinectNoiseSettings& s,
                               std::mt19937_64& rng) {
  const int w = in.width, h = in.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  KinectImage out;
  out.depth.assign(n, std::numeric_limits<float>::quiet_NaN());
  out.raw.assign(n, kKinectRawInvalid);
  out.rgb = clean.rgb;
  FastGauss gauss(rng);
  const double cos_max = std::cos(s.max_incidence_deg * kHalfPi / 90.0);

  std::vector<char> invalid(n, 0);
  if (s.enabled) {
    // Projector shadows: the projector sits at +baseline on the camera x axis. A point whose
    // projector column u - f b / z is not left of every point to its right is hidden from it.
    const double fb = in.fx * s.baseline;
    for (int v = 0; v < h; ++v) {
      double running_min = std::numeric_limits<double>::infinity();
      for (int u = w - 1; u >= 0; --u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        const double z = clean.depth[i];
        if (!std::isfinite(z)) continue;
        const double up = u - fb / z;
        if (running_min < up - 0.25) invalid[i] = 1;
        running_min = std::min(running_min, up);
      }
    }
    // Depth edges drop out at random; grazing angles return nothing.
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        const double z = clean.depth[i];
        if (!std::isfinite(z)) continue;
        if (clean.cos_incidence[i] < cos_max) invalid[i] = 1;
        bool edge = false;
        for (auto [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          const double zn = clean.depth[static_cast<std::size_t>(vv) * w + uu];
          edge = edge || !std::isfinite(zn) || std::abs(zn - z) > s.edge_jump;
        }
        if (edge && gauss.uniform() < s.edge_dropout) invalid[i] = 1;
      }
  }
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      if (invalid[i]) continue;
      std::size_t src = i;
      double z = clean.depth[i];
      if (!std::isfinite(z)) continue;
      if (s.enabled) {
        // Below ~25 deg the angle terms change sigma by < 2 %: skip the acos there.
        const double cos_i = clean.cos_incidence[i];
        const double sl = cos_i > 0.9 ? 0.8 : kinect_lateral_sigma_px(std::acos(std::clamp(cos_i, 0.0, 1.0)));
        const int us = std::clamp(u + static_cast<int>(std::lround(sl * gauss())), 0, w - 1);
        const int vs = std::clamp(v + static_cast<int>(std::lround(sl * gauss())), 0, h - 1);
        src = static_cast<std::size_t>(vs) * w + us;
        z = clean.depth[src];
        if (!std::isfinite(z) || invalid[src]) continue;
        const double cos_src = clean.cos_incidence[src];
        const double theta_src = cos_src > 0.5 ? 0.0 : std::acos(std::clamp(cos_src, 0.0, 1.0));  // only > 60 deg matters
        z += kinect_axial_sigma(z, theta_src) * gauss();
      }
      if (z < s.min_depth) continue;
      const std::uint16_t raw = kinect_raw_from_depth(z);
      if (raw == kKinectRawInvalid) continue;
      out.raw[i] = raw;
      out.depth[i] = static_cast<float>(kinect_depth_from_raw(raw));
    }
  if (s.enabled && s.colour_sigma > 0)
    for (auto& c : out.rgb) c = static_cast<std::uint8_t>(std::clamp(c + s.colour_sigma * gauss(), 0.0, 255.0));
  return out;
}

}  // namespace pilegrasp::sim
