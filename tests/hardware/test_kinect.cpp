// Kinect driver: depth conversion and registration (unit level, seeded test doubles for the
// deadline and the pairing), then replay of rendered fakenect dumps through the real
// libfreenect sync path in a subprocess with a hard deadline.
#include <catch2/catch.hpp>

#include "emulators/fakenect_writer.hpp"

#include <pilegrasp/kinect/kinect.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <thread>

extern char** environ;

using namespace pilegrasp;
using namespace pilegrasp::kinect;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Serves queued frames; blocks forever (like fakenect past the end) when it runs out.
class ScriptedSource final : public RawSource {
 public:
  std::vector<std::uint32_t> depth_ts, rgb_ts;
  std::uint16_t raw = 800;
  std::atomic<bool> release{false};
  int get_depth(RawImage& out) override { return next(depth_ts, out, true); }
  int get_video(RawImage& out) override { return next(rgb_ts, out, false); }
 private:
  int next(std::vector<std::uint32_t>& q, RawImage& out, bool depth) {
    if (q.empty()) {
      while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      return -1;
    }
    out.timestamp = q.front();
    q.erase(q.begin());
    if (depth) out.depth.assign(kWidth * kHeight, raw);
    else out.rgb.assign(kWidth * kHeight * 3, 7);
    return 0;
  }
};

struct ProcessResult {
  std::string output;
  bool exited = false;
  int exit_code = -1;
  int signal = 0;
  bool killed_by_test = false;
  double seconds = 0;
};

/// Runs the probe with extra environment, killing it at `hard_deadline_s`.
ProcessResult run_probe(const std::vector<std::string>& env_extra, const std::vector<std::string>& args, double hard_deadline_s) {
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
  env.insert(env.end(), env_extra.begin(), env_extra.end());
  std::vector<char*> envp, argv;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string exe = KINECT_PROBE;
  argv.push_back(exe.data());
  std::vector<std::string> a = args;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const auto t0 = Clock::now();
  REQUIRE(posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), envp.data()) == 0);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipefd[1]);
  ProcessResult r;
  int status = 0;
  while (true) {
    pollfd p{pipefd[0], POLLIN, 0};
    if (::poll(&p, 1, 20) > 0) {
      char buf[4096];
      const ssize_t n = ::read(pipefd[0], buf, sizeof(buf));
      if (n > 0) r.output.append(buf, static_cast<std::size_t>(n));
    }
    if (::waitpid(pid, &status, WNOHANG) == pid) break;
    if (since(t0) > hard_deadline_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      r.killed_by_test = true;
      break;
    }
  }
  char buf[4096];
  ssize_t n;
  while ((n = ::read(pipefd[0], buf, sizeof(buf))) > 0) r.output.append(buf, static_cast<std::size_t>(n));
  ::close(pipefd[0]);
  r.seconds = since(t0);
  r.exited = WIFEXITED(status);
  r.exit_code = r.exited ? WEXITSTATUS(status) : -1;
  r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return r;
}

std::vector<std::vector<std::string>> lines_starting(const std::string& out, const std::string& word) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<std::string> cols;
    std::string c;
    while (ls >> c) cols.push_back(c);
    if (!cols.empty() && cols[0] == word) rows.push_back(cols);
  }
  return rows;
}

std::string make_dump(const std::string& name, int frames, bool all_invalid) {
  const std::string dir = std::string(PILEGRASP_BINARY_DIR) + "/hardware-fakenect/" + name;
  std::filesystem::remove_all(dir);
  test::TableBoxScene scene;
  std::vector<test::FakenectFrame> fs;
  for (int i = 0; i < frames; ++i) {
    auto f = test::render_table_box(scene, 1000 + static_cast<std::uint64_t>(i));
    if (all_invalid) f.depth.assign(f.depth.size(), kRawNoValue);
    // 0.4 s between frames: fakenect replays at the recorded pace and the sync API keeps only
    // the newest frame, so a 30 fps dump would skip frames while the driver registers one.
    f.time_s = 100.0 + 0.4 * i;
    f.depth_timestamp = 1000000u + static_cast<std::uint32_t>(i) * 2000000u;  // ~30 fps at 60 MHz
    f.rgb_timestamp = f.depth_timestamp + 1200;  // RGB exposure lags depth slightly
    fs.push_back(std::move(f));
  }
  test::write_fakenect_dump(dir, fs);
  return dir;
}
const char* kFakenectLib = "/usr/lib/x86_64-linux-gnu/fakenect";
}  // namespace

TEST_CASE("raw 11-bit depth converts to metres; invalid readings are NaN, never 0 m", "[kinect]") {
  CHECK(std::isnan(raw_to_metres(2047)));
  CHECK(std::isnan(raw_to_metres(0)));     // 0.30 m: below the 0.4 m minimum range
  CHECK(std::isnan(raw_to_metres(1084)));  // model depth not positive
  CHECK(raw_to_metres(metres_to_raw(1.0)) == Approx(1.0).margin(0.0035));  // one raw step at 1 m is ~3.1 mm
  for (int raw = 0; raw <= 2047; ++raw) {
    const float z = raw_to_metres(static_cast<std::uint16_t>(raw));
    CHECK((std::isnan(z) || z >= 0.4f));
  }
  CHECK(metres_to_raw(-1) == kRawNoValue);
  CHECK(metres_to_raw(std::nan("")) == kRawNoValue);
}

TEST_CASE("registration moves depth into the colour camera and keeps the nearest surface", "[kinect]") {
  Registration r;
  r.depth = r.color = CameraIntrinsics{kWidth, kHeight, 500, 500, 320, 240};
  std::vector<float> d(kWidth * kHeight, std::numeric_limits<float>::quiet_NaN());
  d[240 * kWidth + 320] = 1.0f;
  d[240 * kWidth + 330] = 2.0f;
  auto same = register_to_color(d, r);
  CHECK(same[240 * kWidth + 320] == 1.0f);
  r.depth_to_color.translation() = Eigen::Vector3d(0.02, 0, 0);  // 500 px * 0.02 m / 1 m = 10 px
  auto shifted = register_to_color(d, r);
  CHECK(std::isnan(shifted[240 * kWidth + 320]));
  CHECK(shifted[240 * kWidth + 330] == 1.0f);  // 1 m point lands on 330; the 2 m point (5 px) lands on 335
  CHECK(shifted[240 * kWidth + 335] == 2.0f);
}

TEST_CASE("kinect grabber pairs depth and RGB by timestamp when RGB lags one frame", "[kinect]") {
  auto src = std::make_unique<ScriptedSource>();
  auto* raw = src.get();
  raw->depth_ts = {100000, 200000, 300000, 400000};
  raw->rgb_ts = {201000, 301000, 401000};  // the first RGB frame is dropped
  KinectSettings s;
  s.max_skew_ticks = 5000;
  KinectGrabber g(std::move(src), s);
  auto f1 = g.grab(std::chrono::milliseconds(500));
  REQUIRE(f1.ok());
  CHECK(f1->timestamp_s == Approx(200000 / 60e6));
  auto f2 = g.grab(std::chrono::milliseconds(500));
  REQUIRE(f2.ok());
  CHECK(f2->timestamp_s == Approx(300000 / 60e6));
  CHECK(f2->sequence == 2);
  raw->release = true;
}

TEST_CASE("kinect grabber returns Timeout by its own deadline when libfreenect blocks", "[kinect][fault]") {
  auto src = std::make_unique<ScriptedSource>();
  auto* raw = src.get();
  {
    KinectGrabber g(std::move(src), KinectSettings{});
    const auto t0 = Clock::now();
    auto r = g.grab(std::chrono::milliseconds(300));
    REQUIRE_FALSE(r.ok());
    CHECK(r.status().code == ErrorCode::Timeout);
    CHECK(since(t0) >= 0.3 * 0.9);
    CHECK(since(t0) < 2 * 0.3);
    CHECK(g.wedged());
    const auto t1 = Clock::now();
    CHECK(g.grab(std::chrono::milliseconds(200)).status().code == ErrorCode::Timeout);  // still bounded
    CHECK(since(t1) < 2 * 0.2);
  }  // destroying a wedged grabber does not hang
  raw->release = true;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

TEST_CASE("kinect all-invalid depth is a DeviceFault", "[kinect][fault]") {
  auto src = std::make_unique<ScriptedSource>();
  auto* raw = src.get();
  raw->raw = kRawNoValue;
  raw->depth_ts = {100};
  raw->rgb_ts = {100};
  KinectGrabber g(std::move(src), KinectSettings{});
  auto r = g.grab(std::chrono::milliseconds(300));
  REQUIRE_FALSE(r.ok());
  CHECK(r.status().code == ErrorCode::DeviceFault);
  raw->release = true;
}

TEST_CASE("fakenect replay: geometry recovered, skew handled, no MM/REGISTERED abort", "[kinect][fakenect]") {
  if (!std::filesystem::exists(std::string(kFakenectLib) + "/libfreenect.so.0.5")) {
    WARN("fakenect replay library not installed (package libfreenect0.5); skipping");
    return;
  }
  // Reads 4: frame 0 cannot pair (its RGB is dropped), RGB lags by one, and two spare frames
  // follow what is read (debian-build.md), so 7 frames.
  const std::string dir = make_dump("scene", 7, false);
  const auto r = run_probe({std::string("LD_LIBRARY_PATH=") + kFakenectLib, "FAKENECT_PATH=" + dir}, {"4", "2000"}, 20.0);
  INFO(r.output);
  REQUIRE_FALSE(r.killed_by_test);
  CHECK(r.exited);  // exit 134 would mean the driver asked for MM or REGISTERED depth
  CHECK(r.exit_code == 0);
  const auto frames = lines_starting(r.output, "FRAME");
  REQUIRE(frames.size() == 4);
  test::TableBoxScene truth;
  const Eigen::Vector3d n = truth.plane_normal.normalized();
  double last_ts = -1;
  for (const auto& f : frames) {
    const double ts = std::stod(f[2]);
    CHECK(ts > last_ts);  // strictly newer depth each time
    last_ts = ts;
    CHECK(std::stoul(f[4]) == 0);  // no 0 m depth anywhere
    const double nan_fraction = std::stod(f[3]) / (640.0 * 480.0);
    CHECK(nan_fraction > 0.005);  // the shadow strip and registration holes are invalid
    CHECK(nan_fraction < 0.2);
    const Eigen::Vector3d fitted(std::stod(f[5]), std::stod(f[6]), std::stod(f[7]));
    // 1 deg / 5 mm: the fit averages ~70k points with 1.9 mm noise and 3 mm quantisation.
    CHECK(std::acos(std::min(1.0, fitted.dot(n))) < M_PI / 180);
    CHECK(std::stod(f[8]) == Approx(truth.plane_distance).margin(0.005));
    CHECK(std::stod(f[9]) == Approx(truth.box_height).margin(0.005));
    // Box centre in the colour frame: depth-frame centre + 25 mm baseline along x; 1 cm.
    CHECK(std::stod(f[10]) == Approx(0.5 * (truth.box_min.x() + truth.box_max.x()) + 0.025).margin(0.01));
    CHECK(std::stod(f[11]) == Approx(0.5 * (truth.box_min.y() + truth.box_max.y())).margin(0.01));
  }
}

TEST_CASE("fakenect replay past the end: the frame deadline fires, nothing hangs", "[kinect][fakenect][fault]") {
  if (!std::filesystem::exists(std::string(kFakenectLib) + "/libfreenect.so.0.5")) {
    WARN("fakenect replay library not installed; skipping");
    return;
  }
  const std::string dir = make_dump("short", 3, false);
  const auto r = run_probe({std::string("LD_LIBRARY_PATH=") + kFakenectLib, "FAKENECT_PATH=" + dir}, {"8", "1000"}, 20.0);
  INFO(r.output);
  REQUIRE_FALSE(r.killed_by_test);  // the test's hard deadline never had to act
  const auto frames = lines_starting(r.output, "FRAME");
  CHECK(frames.size() >= 1);
  CHECK(frames.size() <= 3);
  const auto errors = lines_starting(r.output, "ERROR");
  if (r.signal == SIGSEGV && errors.empty()) {
    // fakenect 0.5.3 sometimes segfaults past the end of a dump (debian-build.md); the
    // driver cannot prevent that in-process, which is why replays run in a subprocess.
    WARN("fakenect crashed past the end of the dump before the deadline fired");
    return;
  }
  REQUIRE(errors.size() == 1);
  CHECK(errors[0][1] == "Timeout");
  CHECK(std::stod(errors[0][2]) < 2 * 1.0);  // reported within 2x the 1 s frame deadline
}

TEST_CASE("fakenect all-invalid dump is reported as a device fault", "[kinect][fakenect][fault]") {
  if (!std::filesystem::exists(std::string(kFakenectLib) + "/libfreenect.so.0.5")) {
    WARN("fakenect replay library not installed; skipping");
    return;
  }
  const std::string dir = make_dump("invalid", 4, true);
  const auto r = run_probe({std::string("LD_LIBRARY_PATH=") + kFakenectLib, "FAKENECT_PATH=" + dir}, {"1", "2000"}, 20.0);
  INFO(r.output);
  REQUIRE_FALSE(r.killed_by_test);
  const auto errors = lines_starting(r.output, "ERROR");
  REQUIRE(errors.size() == 1);
  CHECK(errors[0][1] == "DeviceFault");
}

TEST_CASE("real libfreenect with no device reports the error cleanly and quickly", "[kinect][fault]") {
  const auto r = run_probe({}, {"1", "3000"}, 20.0);
  INFO(r.output);
  REQUIRE_FALSE(r.killed_by_test);
  const auto errors = lines_starting(r.output, "ERROR");
  REQUIRE(errors.size() == 1);
  // No USB device: freenect_sync fails (Disconnected); a USB stack that never answers would
  // be a Timeout. Either way within 2x the 3 s deadline.
  CHECK((errors[0][1] == "Disconnected" || errors[0][1] == "Timeout"));
  CHECK(std::stod(errors[0][2]) < 2 * 3.0);
}
