// Runs the kinect driver against libfreenect (real or fakenect, chosen by LD_LIBRARY_PATH) and
// prints one line per frame; run by test_kinect in a subprocess with a hard deadline, because
// fakenect 0.5.3 hangs or crashes past the end of a dump.
// Usage: kinect_replay_probe FRAMES DEADLINE_MS
#include <pilegrasp/kinect/kinect.hpp>

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <unistd.h>

using namespace pilegrasp;

namespace {
const char* code_word(ErrorCode c) {
  switch (c) {
    case ErrorCode::Timeout: return "Timeout";
    case ErrorCode::Disconnected: return "Disconnected";
    case ErrorCode::DeviceFault: return "DeviceFault";
    case ErrorCode::EndOfStream: return "EndOfStream";
    default: return "Other";
  }
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s FRAMES DEADLINE_MS\n", argv[0]);
    return 2;
  }
  const int frames = std::atoi(argv[1]);
  const auto deadline = std::chrono::milliseconds(std::atoi(argv[2]));
  kinect::KinectSettings s;
  s.registration.depth_to_color.translation() = Eigen::Vector3d(0.025, 0, 0);
  s.max_skew_ticks = 5000;
  kinect::KinectGrabber grabber(kinect::make_freenect_source(0), s);
  const auto k = s.registration.color;
  for (int n = 0; n < frames; ++n) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = grabber.grab(deadline);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok()) {
      std::printf("ERROR %s %.3f %s\n", code_word(r.status().code), elapsed, r.status().message.c_str());
      std::fflush(stdout);
      _exit(0);  // a wedged libfreenect thread may never return: skip destructors
    }
    const auto& f = r.value();
    // Plane fit (least squares z = a x + b y + c on back-projected points), twice: the second
    // pass keeps points within 2 cm of the first fit (the table, not the box).
    std::size_t nan = 0, zero = 0;
    std::vector<Eigen::Vector3d> pts;
    for (int v = 0; v < f.height(); v += 2)
      for (int u = 0; u < f.width(); u += 2) {
        const float z = f.depth_at(u, v);
        if (!std::isfinite(z)) continue;
        if (z == 0.0f) ++zero;
        pts.emplace_back((u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z);
      }
    for (const float z : f.depth) nan += std::isfinite(z) ? 0 : 1;
    Eigen::Vector3d coef(0, 0, 0);
    for (int pass = 0; pass < 2; ++pass) {
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (const auto& p : pts) {
        const Eigen::Vector3d row(p.x(), p.y(), 1.0);
        if (pass == 1 && std::abs(p.z() - coef.dot(row)) > 0.02) continue;
        A += row * row.transpose();
        b += row * p.z();
      }
      coef = A.ldlt().solve(b);
    }
    // Plane as n . p = -d with n towards the camera: z - a x - b y - c = 0.
    Eigen::Vector3d normal(coef.x(), coef.y(), -1.0);
    const double norm = normal.norm();
    normal /= norm;
    const double d = coef.z() / norm;
    double height_sum = 0, cx = 0, cy = 0;
    std::size_t box = 0;
    for (const auto& p : pts) {
      const double h = normal.dot(p) + d;  // height above the table (table: n.p = -d), towards the camera
      if (h > 0.05) {
        height_sum += h;
        cx += p.x();
        cy += p.y();
        ++box;
      }
    }
    std::printf("FRAME %llu %.6f %zu %zu %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.3f\n", static_cast<unsigned long long>(f.sequence),
                f.timestamp_s, nan, zero, normal.x(), normal.y(), normal.z(), d, box ? height_sum / box : 0.0,
                box ? cx / box : 0.0, box ? cy / box : 0.0, elapsed);
    std::fflush(stdout);
  }
  std::printf("DONE\n");
  std::fflush(stdout);
  _exit(0);
}
