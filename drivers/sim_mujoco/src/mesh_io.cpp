#include "mesh_io.hpp"

#include <pilegrasp/status.hpp>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

namespace pilegrasp::sim {
namespace {

std::string lower_extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::vector<Eigen::Vector3d> read_obj(std::istream& in) {
  std::vector<Eigen::Vector3d> v;
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[0] != 'v' || (line[1] != ' ' && line[1] != '\t')) continue;
    std::istringstream s(line.substr(2));
    Eigen::Vector3d p;
    if (s >> p.x() >> p.y() >> p.z()) v.push_back(p);
  }
  return v;
}

std::vector<Eigen::Vector3d> read_stl(const std::string& bytes) {
  std::vector<Eigen::Vector3d> v;
  // Binary STL: 80-byte header, uint32 count, 50 bytes per triangle. Some binary files start
  // with "solid" too, so the size decides.
  if (bytes.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (bytes.size() == 84 + static_cast<std::size_t>(count) * 50) {
      v.reserve(count * 3);
      for (std::uint32_t t = 0; t < count; ++t) {
        const char* tri = bytes.data() + 84 + static_cast<std::size_t>(t) * 50 + 12;
        for (int k = 0; k < 3; ++k) {
          float xyz[3];
          std::memcpy(xyz, tri + 12 * k, 12);
          v.emplace_back(xyz[0], xyz[1], xyz[2]);
        }
      }
      return v;
    }
  }
  std::istringstream in(bytes);
  std::string word;
  while (in >> word) {
    if (word == "vertex") {
      Eigen::Vector3d p;
      if (in >> p.x() >> p.y() >> p.z()) v.push_back(p);
    }
  }
  return v;
}

}  // namespace

std::vector<Eigen::Vector3d> read_mesh_vertices(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError("sim_mujoco: cannot open mesh file '" + path + "'");
  std::ostringstream buffer;
  buffer << file.rdbuf();
  const std::string ext = lower_extension(path);
  std::vector<Eigen::Vector3d> v;
  if (ext == "obj") {
    std::istringstream in(buffer.str());
    v = read_obj(in);
  } else if (ext == "stl") {
    v = read_stl(buffer.str());
  } else {
    throw InputError("sim_mujoco: mesh file '" + path + "' is neither .obj nor .stl");
  }
  if (v.size() < 4) throw InputError("sim_mujoco: mesh file '" + path + "' has fewer than 4 vertices");
  return v;
}

}  // namespace pilegrasp::sim
