// The simulated Kinect's fakenect dump replayed through the real kinect driver (drivers/kinect
// over libfreenect's fakenect library) in a subprocess with a hard deadline, as
// tests/hardware/test_kinect.cpp runs it: the driver must read back exactly the depth the
// simulation wrote, and the box top and the table plane must come out at their true heights.
#include <catch2/catch.hpp>
#include <pilegrasp/sim/sim_devices.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

extern char** environ;

using namespace pilegrasp;
using namespace pilegrasp::sim;

namespace {

using Clock = std::chrono::steady_clock;
const char* kFakenectLib = "/usr/lib/x86_64-linux-gnu/fakenect";

struct ProbeRun {
  std::string output;
  bool killed = false;
  int exit_code = -1;
  int signal = 0;
};

/// Runs the probe with the fakenect library and dump, killing it after `hard_deadline_s`.
ProbeRun run_probe(const std::string& dump, const std::vector<std::string>& args, double hard_deadline_s) {
  int pipefd[2];
  REQUIRE(::pipe(pipefd) == 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipefd[1], 1);
  posix_spawn_file_actions_addclose(&actions, pipefd[0]);
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string kv(*e);
    if (kv.rfind("LD_LIBRARY_PATH=", 0) == 0 || kv.rfind("FAKENECT_PATH=", 0) == 0) continue;
    env.push_back(kv);
  }
  env.push_back(std::string("LD_LIBRARY_PATH=") + kFakenectLib);
  env.push_back("FAKENECT_PATH=" + dump);
  std::vector<char*> envp, argv;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string exe = SIM_KINECT_PROBE;
  argv.push_back(exe.data());
  std::vector<std::string> a = args;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const auto t0 = Clock::now();
  REQUIRE(posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), envp.data()) == 0);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipefd[1]);
  ProbeRun r;
  int status = 0;
  char buf[4096];
  while (true) {
    pollfd p{pipefd[0], POLLIN, 0};
    if (::poll(&p, 1, 20) > 0) {
      const ssize_t n = ::read(pipefd[0], buf, sizeof(buf));
      if (n > 0) r.output.append(buf, static_cast<std::size_t>(n));
    }
    if (::waitpid(pid, &status, WNOHANG) == pid) break;
    if (std::chrono::duration<double>(Clock::now() - t0).count() > hard_deadline_s) {
      ::kill(pid, SIGKILL);  // only the probe this test started
      ::waitpid(pid, &status, 0);
      r.killed = true;
      break;
    }
  }
  ssize_t n;
  while ((n = ::read(pipefd[0], buf, sizeof(buf))) > 0) r.output.append(buf, static_cast<std::size_t>(n));
  ::close(pipefd[0]);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return r;
}

struct WrittenFrame {
  double time_s = 0;
  std::vector<std::uint16_t> raw;
  unsigned long long colour_sum = 0;
};

}  // namespace

TEST_CASE("sim_kinect fakenect dump replayed through the kinect driver: box top and table at their true heights",
          "[sim][camera][fakenect]") {
  if (!std::filesystem::exists(std::string(kFakenectLib) + "/libfreenect.so.0.5")) {
    WARN("skipped: fakenect replay library not installed (package libfreenect0.5)");
    return;
  }
  // A known scene: a 12 x 10 x 6 cm box on the table, the camera 0.7 m above, looking down.
  auto cell = std::make_unique<SimCell>();
  {
    Parameters p = Parameters::defaults(SimCell::schema());
    p.set("objects", std::string("random:1"));
    PluginContext ctx;
    ctx.seed = 1;
    cell->configure(p, ctx);
  }
  const double half_height = 0.03;
  Pose at;
  at.position = Eigen::Vector3d(0.02, -0.01, half_height);
  cell->load_scene({{box_object("box", {0.06, 0.05, half_height}, 0.3, 0.6, {0.9, 0.6, 0.1}), at}}, 0.5);
  const double top = cell->object_pose(0).position.z() + half_height;

  const std::filesystem::path dump = std::filesystem::path(PILEGRASP_BINARY_DIR) / "sim-fakenect" / "box";
  std::filesystem::remove_all(dump);
  SimKinect camera;
  Parameters cp = Parameters::defaults(SimKinect::schema());
  cp.set("fakenect_dir", dump.string());
  PluginContext cctx;
  cctx.cell = cell.get();
  cctx.seed = 5;
  camera.configure(cp, cctx);
  // Six frames 0.4 s apart: fakenect replays at the recorded pace and the sync API keeps only
  // the newest frame; two are read, and spare frames follow them (tests/hardware does the same).
  std::vector<WrittenFrame> written;
  RgbdFrame first;
  for (int i = 0; i < 6; ++i) {
    if (i > 0) cell->step(0.4);
    auto f = camera.grab(std::chrono::milliseconds(1000));
    REQUIRE(f.ok());
    WrittenFrame w;
    w.time_s = f->timestamp_s;
    w.raw = camera.last_raw_depth();
    for (const auto c : f->color) w.colour_sum += c;
    written.push_back(std::move(w));
    if (i == 0) first = f.value();
  }
  const RenderBuffers clean = camera.last_clean_render();  // the box has not moved: same geometry
  const CameraIntrinsics k = first.intrinsics;

  const std::string prefix = (dump.parent_path() / "replayed").string();
  const auto r = run_probe(dump.string(),
                           {"2", "3000", prefix, std::to_string(k.fx), std::to_string(k.fy), std::to_string(k.cx), std::to_string(k.cy)},
                           30.0);
  INFO(r.output);
  REQUIRE_FALSE(r.killed);
  std::vector<std::vector<std::string>> rows;
  {
    std::istringstream in(r.output);
    for (std::string line; std::getline(in, line);) {
      std::istringstream ls(line);
      std::vector<std::string> cols;
      for (std::string c; ls >> c;) cols.push_back(c);
      if (!cols.empty() && cols[0] == "FRAME") rows.push_back(cols);
    }
  }
  REQUIRE(rows.size() == 2);
  for (const auto& row : rows) {
    // Which written frame: the driver's timestamp is the dump's 60 MHz device stamp.
    const double ts = std::stod(row[2]);
    const WrittenFrame* source = nullptr;
    for (const auto& w : written)
      if (std::abs(w.time_s - ts) < 2.0 / 60e6) source = &w;
    INFO("replayed frame stamped " << ts << " s");
    REQUIRE(source != nullptr);
    CHECK(std::stoull(row[4]) == source->colour_sum);  // the colour image came through unchanged

    std::vector<float> depth(static_cast<std::size_t>(k.width) * k.height);
    {
      std::ifstream in(row[3], std::ios::binary);
      in.read(reinterpret_cast<char*>(depth.data()), static_cast<std::streamsize>(depth.size() * sizeof(float)));
      REQUIRE(in.gcount() == static_cast<std::streamsize>(depth.size() * sizeof(float)));
    }
    // 1. Bit-level: the driver's 11-bit conversion reproduces the simulation's depth at every
    // pixel (same glpclview model; float rounding only), and invalid is invalid.
    std::size_t mismatched = 0;
    for (std::size_t i = 0; i < depth.size(); ++i) {
      const double expected = kinect_depth_from_raw(source->raw[i]);
      const bool same = std::isnan(expected) ? std::isnan(depth[i]) : std::abs(depth[i] - expected) < 1e-6;
      mismatched += !same;
    }
    CHECK(mismatched == 0);

    // 2. Geometry against the truth. Pixels well inside the box top and well inside the table
    // (6 px from any other surface: lateral jitter is 0.8 px, shadows lie beside the edges).
    const Eigen::Matrix4d cam_to_table = first.camera_to_table;
    auto height_of = [&](int u, int v, float z) {
      const Eigen::Vector4d p = cam_to_table * Eigen::Vector4d((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z, 1);
      return p.z();
    };
    const int margin = 6;
    auto interior = [&](int u, int v, int id) {
      for (int dv = -margin; dv <= margin; dv += margin)
        for (int du = -margin; du <= margin; du += margin)
          if (clean.object_id[static_cast<std::size_t>(v + dv) * k.width + u + du] != id) return false;
      return true;
    };
    double box_sum = 0, box_sq = 0, table_sum = 0, table_sq = 0;
    std::size_t box_n = 0, table_n = 0;
    for (int v = margin; v < k.height - margin; ++v)
      for (int u = margin; u < k.width - margin; ++u) {
        const float z = depth[static_cast<std::size_t>(v) * k.width + u];
        if (!std::isfinite(z)) continue;
        if (interior(u, v, 0)) {
          const double h = height_of(u, v, z);
          box_sum += h, box_sq += h * h, ++box_n;
        } else if (interior(u, v, -1)) {
          const double h = height_of(u, v, z);
          table_sum += h, table_sq += h * h, ++table_n;
        }
      }
    REQUIRE(box_n > 1000);
    REQUIRE(table_n > 50000);
    // Per-pixel sigma: Nguyen axial noise at the true depth plus the 11-bit step's uniform
    // rounding error (q^2/12). The noise draws come from a fixed 65536-entry Gaussian table,
    // whose own mean is off zero by ~sigma/256, so the mean's tolerance is
    // 3 sigma sqrt(1/N + 1/65536). (Rounding in disparity is unbiased to < 1e-6 m here:
    // sigma > q dithers it, and the 1/z curvature adds q^2/(12 z) = 0.3 um.)
    auto sigma_at = [](double z) { return std::sqrt(std::pow(kinect_axial_sigma(z, 0), 2) + std::pow(kinect_depth_step(z), 2) / 12); };
    const double camera_z = cam_to_table(2, 3);
    const double box_sigma = sigma_at(camera_z - top), table_sigma = sigma_at(camera_z);
    const double box_mean = box_sum / box_n, table_mean = table_sum / table_n;
    const double box_tol = 3 * box_sigma * std::sqrt(1.0 / box_n + 1.0 / 65536);
    const double table_tol = 3 * table_sigma * std::sqrt(1.0 / table_n + 1.0 / 65536);
    INFO("box top " << box_mean << " (true " << top << ", N " << box_n << ", tol " << box_tol << "); table " << table_mean
                    << " (true 0, N " << table_n << ", tol " << table_tol << ")");
    CHECK(std::abs(box_mean - top) <= box_tol);
    CHECK(std::abs(table_mean) <= table_tol);
    // The spread is the noise model's (not zero, not doubled): within 0.7-1.3 sigma.
    const double box_spread = std::sqrt(box_sq / box_n - box_mean * box_mean);
    const double table_spread = std::sqrt(table_sq / table_n - table_mean * table_mean);
    INFO("spread box " << box_spread << " vs sigma " << box_sigma << ", table " << table_spread << " vs " << table_sigma);
    CHECK(box_spread > 0.7 * box_sigma);
    CHECK(box_spread < 1.3 * box_sigma);
    CHECK(table_spread > 0.7 * table_sigma);
    CHECK(table_spread < 1.3 * table_sigma);
  }
}
