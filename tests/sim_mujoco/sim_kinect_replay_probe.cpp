// Replays a fakenect dump written by sim_kinect through the real kinect driver (libfreenect
// sync API, with LD_LIBRARY_PATH pointing at the fakenect library) and writes each frame's
// depth (float32 metres, 640x480, NaN invalid) to OUT-<n>.f32; prints one line per frame.
// Run by test_sim_kinect_replay in a subprocess with a hard deadline: fakenect 0.5.3 can hang
// or segfault past the end of a dump.
// Usage: sim_kinect_replay_probe FRAMES DEADLINE_MS OUT_PREFIX FX FY CX CY
#include <pilegrasp/kinect/kinect.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

using namespace pilegrasp;

int main(int argc, char** argv) {
  if (argc < 8) {
    std::fprintf(stderr, "usage: %s FRAMES DEADLINE_MS OUT_PREFIX FX FY CX CY\n", argv[0]);
    return 2;
  }
  const int frames = std::atoi(argv[1]);
  const auto deadline = std::chrono::milliseconds(std::atoi(argv[2]));
  const std::string out = argv[3];
  kinect::KinectSettings s;
  // The simulated Kinect renders depth on the colour camera's grid: one camera for both, so
  // the driver's registration is the identity and its pixels line up with the simulation's.
  const CameraIntrinsics k{kinect::kWidth, kinect::kHeight, std::atof(argv[4]), std::atof(argv[5]), std::atof(argv[6]),
                           std::atof(argv[7])};
  s.registration.depth = s.registration.color = k;
  s.max_skew_ticks = 5000;
  kinect::KinectGrabber grabber(kinect::make_freenect_source(0), s);
  for (int n = 0; n < frames; ++n) {
    auto r = grabber.grab(deadline);
    if (!r.ok()) {
      std::printf("ERROR %d %s\n", static_cast<int>(r.status().code), r.status().message.c_str());
      std::fflush(stdout);
      _exit(0);  // a wedged libfreenect thread may never return: skip destructors
    }
    const auto& f = r.value();
    const std::string file = out + "-" + std::to_string(n) + ".f32";
    std::ofstream o(file, std::ios::binary);
    o.write(reinterpret_cast<const char*>(f.depth.data()), static_cast<std::streamsize>(f.depth.size() * sizeof(float)));
    unsigned long long colour_sum = 0;
    for (const auto c : f.color) colour_sum += c;
    std::printf("FRAME %d %.9f %s %llu\n", n, f.timestamp_s, file.c_str(), colour_sum);
    std::fflush(stdout);
  }
  std::printf("DONE\n");
  std::fflush(stdout);
  _exit(0);
}
