// `pilegrasp run --dry-run --frames DIR` on the hardware config: plans from recorded frames,
// connects to nothing and prints only PORT<TAB>payload lines, exactly what the drivers send.
#include <catch2/catch.hpp>

#include "synthetic_scene.hpp"
#include "test_util.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

using namespace pilegrasp;
using namespace pilegrasp::testing;
using test_util::run_cli;
using test_util::TempDir;

namespace {

const std::string kConfig = std::string(PILEGRASP_SOURCE_DIR) + "/configs/cell_ur5_2f85_kinect.yaml";
// configs/cell_ur5_2f85_kinect.yaml: table origin at (0, -0.55, 0) in the robot base frame.
const Eigen::Vector3d kTableInBase(0.0, -0.55, 0.0);
const Rgb kTableGreen{33, 140, 56};  // the simulated cell's table colour, which the paper config separates

void write_frame(const TempDir& dir, int index, const std::vector<Shape>& shapes, const SyntheticCamera& cam) {
  RenderOptions opt;
  opt.table_color = kTableGreen;
  opt.seed = 10 + static_cast<std::uint64_t>(index);
  const RenderedScene scene = render(shapes, cam, opt);
  const int w = scene.frame.width(), h = scene.frame.height();
  cv::Mat bgr(h, w, CV_8UC3), depth(h, w, CV_16UC1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      bgr.at<cv::Vec3b>(v, u) = cv::Vec3b(scene.frame.color[3 * i + 2], scene.frame.color[3 * i + 1], scene.frame.color[3 * i]);
      const float z = scene.frame.depth[i];
      depth.at<std::uint16_t>(v, u) = std::isfinite(z) ? static_cast<std::uint16_t>(std::lround(z * 1000.0)) : 0;
    }
  REQUIRE(cv::imwrite((dir.path() / ("color_" + std::to_string(index) + ".png")).string(), bgr));
  REQUIRE(cv::imwrite((dir.path() / ("depth_" + std::to_string(index) + ".png")).string(), depth));
}

void write_camera_file(const TempDir& dir, const SyntheticCamera& cam) {
  std::ostringstream y;
  y.precision(12);
  const auto& k = cam.intrinsics;
  y << "width: " << k.width << "\nheight: " << k.height << "\nfx: " << k.fx << "\nfy: " << k.fy << "\ncx: " << k.cx << "\ncy: " << k.cy
    << "\ndepth_scale: 0.001\ncamera_to_table: [";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) y << (r || c ? ", " : "") << cam.camera_to_table(r, c);
  y << "]\n";
  dir.write("camera.yaml", y.str());
}

/// A loopback listener: the dry run must never connect to it.
struct Listener {
  int fd = -1;
  int port = 0;
  Listener() {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    REQUIRE(::listen(fd, 8) == 0);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
    ::fcntl(fd, F_SETFL, O_NONBLOCK);
  }
  ~Listener() { ::close(fd); }
  bool connected() const {
    const int c = ::accept(fd, nullptr, nullptr);
    if (c >= 0) ::close(c);
    return c >= 0;
  }
};

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

struct MoveL {
  Eigen::Vector3d position;
  double speed = 0;
};

/// The movel targets of the RTDE `U` lines (command 3), in order.
std::vector<MoveL> movel_targets(const std::vector<std::string>& lines, const std::string& port) {
  std::vector<MoveL> out;
  const std::regex value(R"(=(-?[0-9]+(\.[0-9]+)?))");
  for (const auto& l : lines) {
    if (l.rfind(port + "\tU input_int_register_24=3 ", 0) != 0) continue;
    std::vector<double> v;
    for (auto it = std::sregex_iterator(l.begin(), l.end(), value); it != std::sregex_iterator(); ++it) v.push_back(std::stod((*it)[1]));
    REQUIRE(v.size() == 10);  // command, sequence, x y z rx ry rz, speed, acceleration
    out.push_back({Eigen::Vector3d(v[2], v[3], v[4]), v[8]});
  }
  return out;
}

}  // namespace

TEST_CASE("run --dry-run --frames plans recorded frames and prints only the messages it would send", "[dry-run][cli]") {
  TempDir frames;
  const SyntheticCamera cam = overhead_camera(0.75);
  const std::vector<Shape> pile = {make_box(-0.08, 0.02, 0.05, 0.07, 0.05, 0.3, {200, 60, 40}),
                                   make_box(0.07, -0.04, 0.06, 0.04, 0.04, -0.2, {40, 60, 200}),
                                   make_cylinder(0.02, 0.10, 0.03, 0.06, {220, 200, 40})};
  write_frame(frames, 0, pile, cam);
  write_frame(frames, 1, {pile[1], pile[2]}, cam);
  write_frame(frames, 10, {pile[2]}, cam);  // natural order: 10 comes after 1
  write_camera_file(frames, cam);
  Listener robot;
  const std::string p = std::to_string(robot.port);
  const auto r = run_cli("run --dry-run --frames " + frames.path().string() + " --config " + kConfig +
                         " --set devices.arm.params.host=127.0.0.1 --set devices.arm.params.dashboard_port=" + p +
                         " --set devices.arm.params.rtde_port=" + p + " --set devices.arm.params.script_port=" + p);
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(!robot.connected());
  CHECK(r.err.find("attempt 3:") != std::string::npos);
  CHECK(r.err.find("end_of_frames") != std::string::npos);

  const auto lines = lines_of(r.out);
  REQUIRE(!lines.empty());
  std::map<std::string, int> per_port;
  const std::regex six_decimals(R"(-?[0-9]+\.[0-9]{6}$)");
  for (const auto& l : lines) {
    const auto tab = l.find('\t');
    REQUIRE(tab != std::string::npos);
    const std::string port = l.substr(0, tab);
    CHECK((port == p || port == "/dev/ttyUSB0"));
    CHECK(tab + 1 < l.size());
    ++per_port[port];
    if (port == p && l.compare(tab + 1, 2, "U ") == 0) {
      // Every RTDE number is printed with %.6f.
      std::istringstream words(l.substr(tab + 3));
      for (std::string w; words >> w;) {
        const std::string v = w.substr(w.find('=') + 1);
        if (v.find('.') != std::string::npos) CHECK(std::regex_match(v, six_decimals));
      }
    }
  }
  CHECK(per_port[p] > 0);
  CHECK(per_port["/dev/ttyUSB0"] > 0);

  // The gripper: the manual's reset and activation frames first (Robotiq manual §4.7 example),
  // each followed by the FC04 status read.
  std::vector<std::string> gripper;
  for (const auto& l : lines)
    if (l.rfind("/dev/ttyUSB0\t", 0) == 0) gripper.push_back(l.substr(13));
  REQUIRE(gripper.size() >= 4);
  CHECK(gripper[0] == "09 10 03 E8 00 03 06 00 00 00 00 00 00 73 30");
  CHECK(gripper[1] == "09 04 07 D0 00 03 B1 CE");
  CHECK(gripper[2] == "09 10 03 E8 00 03 06 01 00 00 00 00 00 72 E1");
  CHECK(gripper[3] == "09 04 07 D0 00 03 B1 CE");

  // The arm: three attempts of approach, descent, lift, bin, retreat; every target inside the
  // config's safety box; each descent lands on one of the recorded objects.
  const auto moves = movel_targets(lines, p);
  REQUIRE(moves.size() == 15);
  for (const auto& m : moves) {
    CHECK(m.position.x() >= -0.60);
    CHECK(m.position.x() <= 0.60);
    CHECK(m.position.y() >= -0.90);
    CHECK(m.position.y() <= -0.20);
    CHECK(m.position.z() >= 0.005);
    CHECK(m.position.z() <= 0.60);
    CHECK(m.speed <= 0.5);
  }
  for (int attempt = 0; attempt < 3; ++attempt) {
    const Eigen::Vector3d in_table = moves[5 * attempt + 1].position - kTableInBase;
    bool on_an_object = false;
    for (const auto& s : pile) {
      // Point in the object's footprint, grown by 5 mm for the contour's pixel quantisation.
      const double d = (in_table.head<2>() - s.centre).norm();
      const double reach = s.kind == Shape::Kind::Box ? 0.5 * s.size.norm() + 0.005 : s.radius + 0.005;
      if (d <= reach && in_table.z() < s.top() && in_table.z() > 0.0) on_an_object = true;
    }
    CHECK(on_an_object);
  }
  // Attempt 3 sees only the cylinder: it is the target.
  const Eigen::Vector3d last = moves[11].position - kTableInBase;
  CHECK((last.head<2>() - pile[2].centre).norm() < pile[2].radius + 0.005);
}

TEST_CASE("run --dry-run explains what is missing or wrong", "[dry-run][cli][errors]") {
  TempDir empty;
  auto r = run_cli("run --dry-run --config " + kConfig);
  CHECK(r.code != 0);
  CHECK(r.err.find("--dry-run needs --frames DIR") != std::string::npos);
  r = run_cli("run --frames " + empty.path().string() + " --config " + kConfig);
  CHECK(r.code != 0);
  CHECK(r.err.find("--frames needs --dry-run") != std::string::npos);
  r = run_cli("run --dry-run --frames " + empty.path().string() + " --config " + kConfig);
  CHECK(r.code != 0);
  CHECK(r.err.find("no frames") != std::string::npos);
  TempDir orphan;
  orphan.write("color_0.png", "not read");
  r = run_cli("run --dry-run --frames " + orphan.path().string() + " --config " + kConfig);
  CHECK(r.code != 0);
  CHECK(r.err.find("color_0.png: no depth partner depth_0.png or depth_0.npy") != std::string::npos);
  TempDir no_camera;
  write_frame(no_camera, 0, {make_box(0, 0, 0.05, 0.05, 0.05, 0, {200, 60, 40})}, overhead_camera(0.75));
  r = run_cli("run --dry-run --frames " + no_camera.path().string() + " --config " + kConfig);
  CHECK(r.code != 0);
  CHECK(r.err.find("needs a camera file") != std::string::npos);
  CHECK(r.out.empty());  // nothing was "sent"
}
