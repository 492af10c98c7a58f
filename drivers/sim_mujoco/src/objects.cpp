#include <pilegrasp/sim/objects.hpp>

#include "mesh_io.hpp"

#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>

namespace pilegrasp::sim {
namespace {

namespace fs = std::filesystem;
using Shape = ObjectPart::Shape;
using Vec3 = Eigen::Vector3d;
constexpr double kPi = 3.141592653589793;

ObjectPart part(Shape shape, Vec3 size, Vec3 position, Vec3 colour,
                Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity()) {
  ObjectPart p;
  p.shape = shape;
  p.size = size;
  p.position = position;
  p.orientation = orientation;
  p.colour = colour;
  return p;
}

ObjectPart patterned(ObjectPart p, ColourPattern pattern, Vec3 colour2, double period) {
  p.pattern = pattern;
  p.colour2 = colour2;
  p.pattern_period = period;
  return p;
}

Eigen::Quaterniond about(const Vec3& axis, double angle) { return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized())); }

/// An annular sector (convex for a small angle): one of the parts of a ring.
ObjectPart ring_sector(double r_in, double r_out, double half_height, double a0, double a1, Vec3 colour) {
  ObjectPart p;
  p.shape = Shape::ConvexMesh;
  for (double a : {a0, a1})
    for (double r : {r_in, r_out})
      for (double z : {-half_height, half_height}) p.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
  p.colour = colour;
  return p;
}

// Colours: none green, because the table is green (paper §3: the background colour is chosen
// so that objects separate from it).
const Vec3 kYellow{0.95, 0.80, 0.10}, kOrange{0.95, 0.45, 0.05}, kRed{0.80, 0.10, 0.10}, kBlue{0.10, 0.25, 0.80},
    kPurple{0.50, 0.15, 0.60}, kWhite{0.92, 0.92, 0.90}, kBlack{0.08, 0.08, 0.08}, kGrey{0.55, 0.55, 0.58},
    kBeige{0.85, 0.75, 0.55}, kBrown{0.45, 0.28, 0.12}, kPink{0.95, 0.55, 0.70}, kCyan{0.15, 0.65, 0.85};

}  // namespace

std::vector<ObjectSpec> paper11_objects() {
  std::vector<ObjectSpec> out;
  // Bath duck (APC): ellipsoid body, head, beak. 9 x 7 x 8.5 cm, rubber, hollow.
  {
    ObjectSpec o{"bath_duck", {}, 0.055, 0.8, 0.005};
    o.parts.push_back(part(Shape::Ellipsoid, {0.045, 0.034, 0.028}, {0, 0, 0.028}, kYellow));
    o.parts.push_back(part(Shape::Sphere, {0.021, 0, 0}, {0.026, 0, 0.064}, kYellow));
    o.parts.push_back(part(Shape::Ellipsoid, {0.013, 0.010, 0.005}, {0.050, 0, 0.062}, kOrange));
    out.push_back(o);
  }
  // Squeakair ball (APC): 6.4 cm felt ball with a two-colour seam pattern.
  {
    ObjectSpec o{"squeaky_ball", {}, 0.045, 0.7, 0.005};
    o.parts.push_back(patterned(part(Shape::Sphere, {0.032, 0, 0}, {0, 0, 0}, kYellow), ColourPattern::StripesZ, kRed, 0.016));
    out.push_back(o);
  }
  // Squeaking eggs (APC): three plastic eggs on a card tray.
  {
    ObjectSpec o{"squeaking_eggs", {}, 0.10, 0.5, 0.005};
    o.parts.push_back(part(Shape::Box, {0.070, 0.027, 0.004}, {0, 0, 0.004}, kWhite));
    const Vec3 egg{0.020, 0.020, 0.027};
    const Eigen::Quaterniond lying = about(Vec3::UnitY(), kPi / 2);
    o.parts.push_back(part(Shape::Ellipsoid, egg, {-0.045, 0, 0.026}, kOrange, lying));
    o.parts.push_back(part(Shape::Ellipsoid, egg, {0.0, 0, 0.026}, kPurple, lying));
    o.parts.push_back(part(Shape::Ellipsoid, egg, {0.045, 0, 0.026}, kCyan, lying));
    out.push_back(o);
  }
  // Whiteboard eraser (APC): grey felt block under a blue handle.
  {
    ObjectSpec o{"whiteboard_eraser", {}, 0.075, 0.6, 0.005};
    o.parts.push_back(part(Shape::Box, {0.065, 0.025, 0.007}, {0, 0, 0.007}, kGrey));
    o.parts.push_back(part(Shape::Box, {0.060, 0.022, 0.011}, {0, 0, 0.025}, kBlue));
    out.push_back(o);
  }
  // Spoons: two nested plastic spoons (one rigid object): handles and bowls.
  {
    ObjectSpec o{"spoons", {}, 0.03, 0.4, 0.004};
    const Eigen::Quaterniond along_x = about(Vec3::UnitY(), kPi / 2);
    o.parts.push_back(part(Shape::Capsule, {0.0065, 0.050, 0}, {-0.035, 0, 0.0065}, kRed, along_x));
    o.parts.push_back(part(Shape::Ellipsoid, {0.028, 0.019, 0.009}, {0.040, 0, 0.009}, kRed));
    o.parts.push_back(part(Shape::Capsule, {0.006, 0.048, 0}, {-0.037, 0.004, 0.016}, kWhite, along_x));
    out.push_back(o);
  }
  // Plastic toy: a small car, body, cabin and four wheels.
  {
    ObjectSpec o{"plastic_toy", {}, 0.07, 0.5, 0.005};
    o.parts.push_back(part(Shape::Box, {0.045, 0.022, 0.012}, {0, 0, 0.022}, kRed));
    o.parts.push_back(part(Shape::Box, {0.022, 0.020, 0.010}, {-0.005, 0, 0.044}, kBlue));
    const Eigen::Quaterniond axle = about(Vec3::UnitX(), kPi / 2);
    for (double x : {-0.028, 0.028})
      for (double y : {-0.022, 0.022}) o.parts.push_back(part(Shape::Cylinder, {0.011, 0.005, 0}, {x, y, 0.011}, kBlack, axle));
    out.push_back(o);
  }
  // Roll of tape: a ring with a hole, twelve convex sectors (MuJoCo collides a mesh as its hull).
  {
    ObjectSpec o{"tape_roll", {}, 0.09, 0.6, 0.005};
    const int sectors = 12;
    for (int i = 0; i < sectors; ++i) {
      const double a0 = 2 * kPi * i / sectors, a1 = 2 * kPi * (i + 1) / sectors;
      o.parts.push_back(ring_sector(0.038, 0.052, 0.013, a0, a1, i % 2 ? kBeige : Vec3{0.80, 0.70, 0.50}));
    }
    out.push_back(o);
  }
  // Marker pen: black body, white cap.
  {
    ObjectSpec o{"marker", {}, 0.018, 0.4, 0.004};
    const Eigen::Quaterniond along_x = about(Vec3::UnitY(), kPi / 2);
    o.parts.push_back(part(Shape::Cylinder, {0.009, 0.045, 0}, {-0.015, 0, 0}, kBlack, along_x));
    o.parts.push_back(part(Shape::Cylinder, {0.0095, 0.02, 0}, {0.05, 0, 0}, kWhite, along_x));
    out.push_back(o);
  }
  // Kitchen sponge: yellow foam with a blue scrubbing layer.
  {
    ObjectSpec o{"sponge", {}, 0.015, 0.9, 0.006};
    o.parts.push_back(part(Shape::Box, {0.045, 0.032, 0.013}, {0, 0, 0.013}, kYellow));
    o.parts.push_back(part(Shape::Box, {0.045, 0.032, 0.004}, {0, 0, 0.030}, kBlue));
    out.push_back(o);
  }
  // Small bottle: white cylinder with a pink label band and a neck.
  {
    ObjectSpec o{"bottle", {}, 0.06, 0.45, 0.005};
    o.parts.push_back(patterned(part(Shape::Cylinder, {0.027, 0.040, 0}, {0, 0, 0}, kWhite), ColourPattern::HalfZ, kPink, 0.0));
    o.parts.push_back(part(Shape::Cylinder, {0.012, 0.012, 0}, {0, 0, 0.052}, kBlue));
    out.push_back(o);
  }
  // Wooden block with grain stripes.
  {
    ObjectSpec o{"wooden_block", {}, 0.06, 0.55, 0.005};
    o.parts.push_back(patterned(part(Shape::Box, {0.035, 0.024, 0.018}, {0, 0, 0}, {0.75, 0.55, 0.30}), ColourPattern::StripesX,
                                kBrown, 0.012));
    out.push_back(o);
  }
  return out;
}

std::vector<ObjectSpec> random_objects(int count, std::uint64_t seed) {
  if (count < 1 || count > 60) throw InputError("sim_mujoco: random:N needs 1 <= N <= 60, got " + std::to_string(count));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const std::vector<Vec3> palette{kYellow, kOrange, kRed, kBlue, kPurple, kWhite, kBlack, kGrey, kBeige, kBrown, kPink, kCyan};
  std::vector<ObjectSpec> out;
  for (int i = 0; i < count; ++i) {
    ObjectSpec o;
    o.name = "random_" + std::to_string(i);
    const int parts = 1 + static_cast<int>(unit(rng) * 3) % 3;
    // Radii: the smallest axis at most 3 cm, so a width under 85 mm always exists.
    double volume = 0;
    for (int k = 0; k < parts; ++k) {
      ObjectPart p;
      p.shape = Shape::ConvexMesh;
      const Vec3 radii{0.015 + 0.025 * unit(rng), 0.012 + 0.018 * unit(rng), 0.010 + 0.015 * unit(rng)};
      const int points = 10 + static_cast<int>(unit(rng) * 10);
      const Vec3 offset = k == 0 ? Vec3::Zero() : Vec3{(unit(rng) - 0.5) * 0.06, (unit(rng) - 0.5) * 0.02, (unit(rng) - 0.5) * 0.01};
      for (int j = 0; j < points; ++j) {
        Vec3 d{gauss(rng), gauss(rng), gauss(rng)};
        d.normalize();
        p.vertices.push_back(offset + d.cwiseProduct(radii));
      }
      p.colour = palette[static_cast<std::size_t>(unit(rng) * palette.size()) % palette.size()];
      p.colour2 = palette[static_cast<std::size_t>(unit(rng) * palette.size()) % palette.size()];
      p.pattern = unit(rng) < 0.4 ? ColourPattern::StripesX : ColourPattern::Solid;
      p.pattern_period = 0.01 + 0.02 * unit(rng);
      volume += 4.0 / 3.0 * kPi * radii.prod() * 0.6;  // a hull of a few points fills ~60 % of its ellipsoid
      o.parts.push_back(p);
    }
    const double density = 300 + 500 * unit(rng);
    o.mass = std::clamp(density * volume, 0.01, 0.4);
    o.friction = 0.4 + 0.4 * unit(rng);
    out.push_back(o);
  }
  return out;
}

namespace {

std::vector<Vec3> unique_vertices(const std::vector<Vec3>& v, double scale) {
  std::set<std::array<long long, 3>> seen;
  std::vector<Vec3> out;
  for (const auto& p : v) {
    const std::array<long long, 3> key{std::llround(p.x() * 1e7), std::llround(p.y() * 1e7), std::llround(p.z() * 1e7)};
    if (seen.insert(key).second) out.push_back(p * scale);
  }
  return out;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::optional<double> first_number_after(const std::string& text, const std::regex& re) {
  std::smatch m;
  if (std::regex_search(text, m, re)) return std::stod(m[1].str());
  return std::nullopt;
}

bool is_mesh_file(const fs::path& p) {
  std::string ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".obj" || ext == ".stl";
}

ObjectSpec mesh_object(std::string name, const std::vector<fs::path>& files, double scale, double mass, double friction,
                       std::size_t colour_index) {
  const std::vector<Vec3> palette{kYellow, kOrange, kRed, kBlue, kPurple, kWhite, kBeige, kPink, kCyan, kBrown, kGrey};
  ObjectSpec o;
  o.name = std::move(name);
  o.mass = mass;
  o.friction = friction;
  std::size_t k = 0;
  for (const auto& f : files) {
    ObjectPart p;
    p.shape = Shape::ConvexMesh;
    p.vertices = unique_vertices(read_mesh_vertices(f.string()), scale);
    p.colour = palette[(colour_index + k) % palette.size()];
    p.colour2 = palette[(colour_index + k + 3) % palette.size()];
    p.pattern = k % 2 ? ColourPattern::Solid : ColourPattern::StripesZ;
    p.pattern_period = 0.02;
    o.parts.push_back(std::move(p));
    ++k;
  }
  // Centre the object on its vertices, so the spawn radius is about the body origin.
  Vec3 centre = Vec3::Zero();
  std::size_t n = 0;
  for (const auto& p : o.parts)
    for (const auto& v : p.vertices) {
      centre += v;
      ++n;
    }
  centre /= static_cast<double>(std::max<std::size_t>(n, 1));
  for (auto& p : o.parts)
    for (auto& v : p.vertices) v -= centre;
  return o;
}

}  // namespace

std::vector<ObjectSpec> mesh_objects(const std::string& directory, int max_objects, std::uint64_t seed, double density,
                                     double friction, double scale) {
  const fs::path dir(directory);
  if (!fs::is_directory(dir)) throw InputError("sim_mujoco: objects 'meshes:" + directory + "': not a directory");
  struct Candidate {
    std::string name;
    std::vector<fs::path> files;
    double scale;
    std::optional<double> mass;
  };
  std::vector<Candidate> found;
  const std::regex mass_attr(R"re(mass\s*=\s*"([0-9.eE+-]+)")re");
  const std::regex mass_value(R"re(<mass\s+value\s*=\s*"([0-9.eE+-]+)")re");
  const std::regex mesh_tag(R"re(<mesh\s+filename\s*=\s*"([^"]+)"(?:\s+scale\s*=\s*"([0-9.eE+-]+))?)re");
  std::vector<fs::path> entries;
  for (const auto& e : fs::recursive_directory_iterator(dir)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  std::set<fs::path> used;
  // YCB style: <name>.xml beside a folder <name>/ holding *coacd*.stl convex parts.
  for (const auto& p : entries) {
    if (p.extension() != ".xml" || !fs::is_directory(p.parent_path() / p.stem())) continue;
    std::vector<fs::path> parts;
    for (const auto& q : fs::directory_iterator(p.parent_path() / p.stem()))
      if (q.path().filename().string().find("coacd") != std::string::npos && is_mesh_file(q.path())) parts.push_back(q.path());
    if (parts.empty()) continue;
    std::sort(parts.begin(), parts.end());
    for (const auto& q : fs::directory_iterator(p.parent_path() / p.stem())) used.insert(q.path());
    found.push_back({p.stem().string(), parts, scale, first_number_after(read_text(p), mass_attr)});
  }
  // URDF: one mesh (collided as its hull) with a scale and a mass.
  for (const auto& p : entries) {
    if (p.extension() != ".urdf" || fs::exists(p.parent_path() / (p.stem().string() + ".xml"))) continue;
    const std::string text = read_text(p);
    std::smatch m;
    if (!std::regex_search(text, m, mesh_tag)) continue;
    const fs::path mesh = p.parent_path() / m[1].str();
    if (!fs::exists(mesh) || !is_mesh_file(mesh)) continue;
    const double s = m[2].matched ? std::stod(m[2].str()) : 1.0;
    used.insert(mesh);
    found.push_back({p.stem().string(), {mesh}, s * scale, first_number_after(text, mass_value)});
  }
  // Plain mesh files not claimed above: one convex object each.
  for (const auto& p : entries) {
    if (!fs::is_regular_file(p) || !is_mesh_file(p) || used.count(p)) continue;
    if (p.filename().string().find("textured") != std::string::npos) continue;  // YCB visual meshes
    found.push_back({p.stem().string(), {p}, scale, std::nullopt});
  }
  if (found.empty()) throw InputError("sim_mujoco: objects 'meshes:" + directory + "': no OBJ/STL objects found");
  std::mt19937_64 rng(seed);
  std::shuffle(found.begin(), found.end(), rng);
  if (static_cast<int>(found.size()) > max_objects) found.resize(static_cast<std::size_t>(max_objects));
  std::vector<ObjectSpec> out;
  for (std::size_t i = 0; i < found.size(); ++i) {
    // Mass from the file when given; else density x hull volume, resolved when the world is
    // compiled (mass <= 0 marks "use density").
    ObjectSpec o = mesh_object(found[i].name, found[i].files, found[i].scale, found[i].mass.value_or(-density), friction, i);
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<ObjectSpec> objects_from_spec(const std::string& spec, std::uint64_t seed, int max_mesh_objects,
                                          double mesh_density, double mesh_friction, double mesh_scale) {
  if (spec == "paper11") return paper11_objects();
  if (spec.rfind("random:", 0) == 0) {
    const std::string n = spec.substr(7);
    std::size_t used = 0;
    int count = 0;
    try {
      count = std::stoi(n, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != n.size()) throw InputError("sim_mujoco: objects '" + spec + "': N in random:N must be an integer");
    return random_objects(count, seed);
  }
  std::string dir = spec.rfind("meshes:", 0) == 0 ? spec.substr(7) : spec;
  if (!fs::is_directory(dir))
    throw InputError("sim_mujoco: objects '" + spec + "': expected paper11, random:N, meshes:DIR or a directory");
  return mesh_objects(dir, max_mesh_objects, seed, mesh_density, mesh_friction, mesh_scale);
}

ObjectSpec box_object(const std::string& name, const Eigen::Vector3d& half_size, double mass, double friction,
                      const Eigen::Vector3d& colour) {
  ObjectSpec o{name, {}, mass, friction, 0.005};
  o.parts.push_back(part(Shape::Box, half_size, Vec3::Zero(), colour));
  return o;
}

double bounding_radius(const ObjectSpec& object) {
  double r = 0;
  for (const auto& p : object.parts) {
    switch (p.shape) {
      case Shape::Box: r = std::max(r, p.position.norm() + p.size.norm()); break;
      case Shape::Sphere: r = std::max(r, p.position.norm() + p.size.x()); break;
      case Shape::Capsule: r = std::max(r, p.position.norm() + p.size.x() + p.size.y()); break;
      case Shape::Cylinder: r = std::max(r, p.position.norm() + std::hypot(p.size.x(), p.size.y())); break;
      case Shape::Ellipsoid: r = std::max(r, p.position.norm() + p.size.maxCoeff()); break;
      case Shape::ConvexMesh:
        for (const auto& v : p.vertices) r = std::max(r, (p.position + p.orientation * v).norm());
        break;
    }
  }
  return r;
}

}  // namespace pilegrasp::sim
