#include <pilegrasp/sim/kinect_noise.hpp>

#include <pilegrasp/status.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace pilegrasp::sim {

FakenectWriter::FakenectWriter(std::string directory) : directory_(std::move(directory)) {
  std::error_code ec;
  std::filesystem::create_directories(directory_, ec);
  if (ec || !std::filesystem::is_directory(directory_))
    throw InputError("sim_kinect: cannot create fakenect folder '" + directory_ + "': " + ec.message());
  std::ofstream(std::filesystem::path(directory_) / "INDEX.txt", std::ios::trunc);
}

void FakenectWriter::write(const KinectImage& image, int width, int height, double time_s) {
  namespace fs = std::filesystem;
  // fakenect parses "%c-%lf-%u-%*s": kind, time in seconds, device timestamp.
  const auto stamp = static_cast<unsigned>(time_s * 60e6) & 0xffffffffu;  // 60 MHz device clock
  auto name = [&](char kind, const char* extension) {
    char buffer[96];
    std::snprintf(buffer, sizeof(buffer), "%c-%.6f-%u.%s", kind, time_s, stamp, extension);
    return std::string(buffer);
  };
  const std::string depth_name = name('d', "pgm"), rgb_name = name('r', "ppm"), accel_name = name('a', "dump");
  {
    std::ofstream f(fs::path(directory_) / depth_name, std::ios::binary);
    f << "P5 " << width << ' ' << height << " 65535\n";
    // Host (little-endian) order, not PGM's big-endian: that is what fakenect reads.
    f.write(reinterpret_cast<const char*>(image.raw.data()), static_cast<std::streamsize>(image.raw.size() * 2));
  }
  {
    std::ofstream f(fs::path(directory_) / rgb_name, std::ios::binary);
    f << "P6 " << width << ' ' << height << " 255\n";
    f.write(reinterpret_cast<const char*>(image.rgb.data()), static_cast<std::streamsize>(image.rgb.size()));
  }
  {
    // freenect_raw_tilt_state: int16 accelerometer x, y, z; int8 tilt angle; status (12 bytes).
    unsigned char tilt[12] = {0};
    const std::int16_t one_g = 819;  // raw counts per g
    tilt[2] = static_cast<unsigned char>(one_g & 0xff);
    tilt[3] = static_cast<unsigned char>(one_g >> 8);
    std::ofstream f(fs::path(directory_) / accel_name, std::ios::binary);
    f.write(reinterpret_cast<const char*>(tilt), sizeof(tilt));
  }
  std::ofstream index(fs::path(directory_) / "INDEX.txt", std::ios::app);
  index << depth_name << '\n' << rgb_name << '\n' << accel_name << '\n';
  ++frames_;
}

}  // namespace pilegrasp::sim
