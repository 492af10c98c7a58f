#include "fakenect_writer.hpp"

#include <pilegrasp/kinect/kinect.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

namespace pilegrasp::test {

void write_fakenect_dump(const std::string& dir, const std::vector<FakenectFrame>& frames) {
  std::filesystem::create_directories(dir);
  std::ofstream index(dir + "/INDEX.txt");
  for (const auto& f : frames) {
    char name[128];
    std::snprintf(name, sizeof(name), "d-%f-%u.pgm", f.time_s, f.depth_timestamp);
    {
      std::ofstream o(dir + "/" + name, std::ios::binary);
      o << "P5 640 480 65535\n";
      // Little-endian (host order), not PGM's big-endian: fakenect reads raw memory.
      for (const std::uint16_t v : f.depth) {
        const char b[2] = {static_cast<char>(v & 0xFF), static_cast<char>(v >> 8)};
        o.write(b, 2);
      }
    }
    index << name << "\n";
    std::snprintf(name, sizeof(name), "r-%f-%u.ppm", f.time_s + 0.001, f.rgb_timestamp);
    {
      std::ofstream o(dir + "/" + name, std::ios::binary);
      o << "P6 640 480 255\n";
      o.write(reinterpret_cast<const char*>(f.rgb.data()), static_cast<std::streamsize>(f.rgb.size()));
    }
    index << name << "\n";
    std::snprintf(name, sizeof(name), "a-%f-%u.dump", f.time_s + 0.002, f.depth_timestamp);
    {
      std::ofstream o(dir + "/" + name, std::ios::binary);
      const char tilt[12] = {};  // freenect_raw_tilt_state: level, no motion
      o.write(tilt, sizeof(tilt));
    }
    index << name << "\n";
  }
  if (!index) throw std::runtime_error("cannot write fakenect dump in " + dir);
}

FakenectFrame render_table_box(const TableBoxScene& s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d n = s.plane_normal.normalized();
  FakenectFrame f;
  f.depth.assign(640 * 480, kinect::kRawNoValue);
  f.rgb.assign(640 * 480 * 3, 0);
  int box_left_px = 640;
  std::vector<bool> box(640 * 480, false);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d ray((u - s.cx) / s.fx, (v - s.cy) / s.fy, 1.0);
      const double nr = n.dot(ray);
      if (nr >= 0) continue;
      double z = -s.plane_distance / nr;  // ray hits the table at t = z (ray has unit z)
      const double z_top = -(s.plane_distance - s.box_height) / nr;
      const Eigen::Vector3d top = ray * z_top;
      const std::size_t i = static_cast<std::size_t>(v) * 640 + u;
      if (top.x() >= s.box_min.x() && top.x() <= s.box_max.x() && top.y() >= s.box_min.y() && top.y() <= s.box_max.y()) {
        z = z_top;
        box[i] = true;
        box_left_px = std::min(box_left_px, u);
      }
      // Nguyen, Izadi & Lovell 2012 axial noise (theta < 60 deg): 1.2 mm + 1.9 mm (z - 0.4)^2.
      const double sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
      f.depth[i] = kinect::metres_to_raw(z + sigma * unit(rng));
      const std::uint8_t grey = static_cast<std::uint8_t>(110 + ((u / 16 + v / 16) % 2) * 30);
      f.rgb[3 * i] = box[i] ? 200 : grey;
      f.rgb[3 * i + 1] = box[i] ? 30 : grey;
      f.rgb[3 * i + 2] = box[i] ? 30 : grey;
    }
  // The projector-camera baseline leaves a shadow beside depth edges: invalid readings.
  for (int v = 0; v < 480; ++v)
    for (int u = 1; u < 640; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * 640 + u;
      if (box[i] && !box[i - 1])
        for (int k = 1; k <= s.shadow_width_px && u - k >= 0; ++k) f.depth[i - static_cast<std::size_t>(k)] = kinect::kRawNoValue;
    }
  (void)box_left_px;
  return f;
}

}  // namespace pilegrasp::test
