#include <pilegrasp/kinect/kinect.hpp>

#include <libfreenect.h>
#include <libfreenect_sync.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

namespace pilegrasp::kinect {

using Clock = std::chrono::steady_clock;
constexpr double kA = -0.0030711, kB = 3.3309495;  // FN examples/glpclview.c
constexpr std::size_t kPixels = static_cast<std::size_t>(kWidth) * kHeight;

float raw_to_metres(std::uint16_t raw, double min_m, double max_m) {
  if (raw >= kRawNoValue) return std::numeric_limits<float>::quiet_NaN();
  const double denom = kA * raw + kB;
  if (denom <= 0) return std::numeric_limits<float>::quiet_NaN();  // raw >= 1084: beyond range
  const double z = 1.0 / denom;
  if (z < min_m || z > max_m) return std::numeric_limits<float>::quiet_NaN();
  return static_cast<float>(z);
}

std::uint16_t metres_to_raw(double z) {
  if (!std::isfinite(z) || z <= 0) return kRawNoValue;
  const double raw = std::round((1.0 / z - kB) / kA);
  if (raw < 0 || raw >= kRawNoValue) return kRawNoValue;
  return static_cast<std::uint16_t>(raw);
}

std::vector<float> register_to_color(const std::vector<float>& depth, const Registration& r) {
  const auto& d = r.depth;
  const auto& c = r.color;
  std::vector<float> out(static_cast<std::size_t>(c.width) * c.height, std::numeric_limits<float>::quiet_NaN());
  const Eigen::Matrix3d R = r.depth_to_color.linear();
  const Eigen::Vector3d t = r.depth_to_color.translation();
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      const float z = depth[static_cast<std::size_t>(v) * d.width + u];
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d p((u - d.cx) * z / d.fx, (v - d.cy) * z / d.fy, z);
      const Eigen::Vector3d q = R * p + t;
      if (q.z() <= 0) continue;
      const long uc = std::lround(c.fx * q.x() / q.z() + c.cx), vc = std::lround(c.fy * q.y() / q.z() + c.cy);
      if (uc < 0 || vc < 0 || uc >= c.width || vc >= c.height) continue;
      float& slot = out[static_cast<std::size_t>(vc) * c.width + static_cast<std::size_t>(uc)];
      const float zc = static_cast<float>(q.z());
      if (!(slot <= zc)) slot = zc;  // z-buffer: the nearest surface wins (NaN slot always loses)
    }
  return out;
}

// ---------------------------------------------------------------------------------------
namespace {
class FreenectSource final : public RawSource {
 public:
  explicit FreenectSource(int index) : index_(index) {}
  int get_depth(RawImage& out) override {
    void* data = nullptr;
    std::uint32_t ts = 0;
    // 11-bit only: MM and REGISTERED abort in the 0.5.3 replay library.
    const int rc = freenect_sync_get_depth(&data, &ts, index_, FREENECT_DEPTH_11BIT);
    if (rc != 0 || !data) return rc ? rc : -1;
    out.depth.resize(kPixels);
    std::memcpy(out.depth.data(), data, kPixels * sizeof(std::uint16_t));
    out.timestamp = ts;
    return 0;
  }
  int get_video(RawImage& out) override {
    void* data = nullptr;
    std::uint32_t ts = 0;
    const int rc = freenect_sync_get_video(&data, &ts, index_, FREENECT_VIDEO_RGB);
    if (rc != 0 || !data) return rc ? rc : -1;
    out.rgb.resize(kPixels * 3);
    std::memcpy(out.rgb.data(), data, kPixels * 3);
    out.timestamp = ts;
    return 0;
  }
  void reset() override { freenect_sync_stop(); }
 private:
  int index_;
};
}  // namespace

std::unique_ptr<RawSource> make_freenect_source(int device_index) { return std::make_unique<FreenectSource>(device_index); }

// ---------------------------------------------------------------------------------------
struct KinectGrabber::Impl {
  std::unique_ptr<RawSource> source;
  KinectSettings s;
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::function<void()>> jobs;
  bool stop = false, busy = false;
  std::thread worker;
  std::deque<RawImage> depth_q, rgb_q;
  std::uint64_t sequence = 0;

  struct Job {
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    int rc = -1;
    RawImage image;
  };

  void loop() {
    std::unique_lock<std::mutex> lock(m);
    while (true) {
      cv.wait(lock, [&] { return stop || !jobs.empty(); });
      if (stop) return;
      auto job = std::move(jobs.front());
      jobs.pop_front();
      busy = true;
      lock.unlock();
      job();  // may block forever inside libfreenect
      lock.lock();
      busy = false;
    }
  }

  /// Runs one sync call on the worker; Timeout if it has not returned by `end`.
  Result<RawImage> call(bool depth, Clock::time_point end) {
    auto job = std::make_shared<Job>();
    {
      std::lock_guard<std::mutex> lock(m);
      jobs.emplace_back([this, job, depth] {
        RawImage img;
        const int rc = depth ? source->get_depth(img) : source->get_video(img);
        if (rc != 0) source->reset();  // reopen on the next call (device lost / unplugged)
        std::lock_guard<std::mutex> l(job->m);
        job->rc = rc;
        job->image = std::move(img);
        job->done = true;
        job->cv.notify_all();
      });
    }
    cv.notify_all();
    std::unique_lock<std::mutex> l(job->m);
    if (!job->cv.wait_until(l, end, [&] { return job->done; }))
      return Status::error(ErrorCode::Timeout, std::string("kinect: no ") + (depth ? "depth" : "RGB") +
                                                   " frame before the deadline (device lost, or end of a recording)");
    if (job->rc != 0)
      return Status::error(ErrorCode::Disconnected, std::string("kinect: freenect_sync_get_") + (depth ? "depth" : "video") +
                                                        " failed (" + std::to_string(job->rc) + "): no device, or device lost");
    return std::move(job->image);
  }

  std::optional<RgbdFrame> pair() {
    for (auto d = depth_q.rbegin(); d != depth_q.rend(); ++d)
      for (auto c = rgb_q.rbegin(); c != rgb_q.rend(); ++c) {
        const std::uint32_t skew = d->timestamp > c->timestamp ? d->timestamp - c->timestamp : c->timestamp - d->timestamp;
        if (skew > s.max_skew_ticks) continue;
        RgbdFrame f;
        f.intrinsics = s.registration.color;
        std::vector<float> metres(kPixels);
        for (std::size_t i = 0; i < kPixels; ++i) metres[i] = raw_to_metres(d->depth[i], s.min_depth_m, s.max_depth_m);
        f.depth = register_to_color(metres, s.registration);
        f.color = std::move(c->rgb);
        f.timestamp_s = d->timestamp / s.tick_rate_hz;
        f.sequence = ++sequence;
        // Drop what is used and everything older.
        depth_q.erase(depth_q.begin(), d.base());
        rgb_q.erase(rgb_q.begin(), c.base());
        return f;
      }
    return std::nullopt;
  }
};

KinectGrabber::KinectGrabber(std::unique_ptr<RawSource> source, KinectSettings settings) : impl_(std::make_shared<Impl>()) {
  impl_->source = std::move(source);
  impl_->s = std::move(settings);
  impl_->worker = std::thread([impl = impl_] { impl->loop(); });  // the thread keeps Impl alive if detached
}

KinectGrabber::~KinectGrabber() {
  bool stuck;
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    impl_->stop = true;
    stuck = impl_->busy;
  }
  impl_->cv.notify_all();
  // A sync call that never returns cannot be interrupted: leave that thread behind.
  if (stuck) impl_->worker.detach();
  else impl_->worker.join();
}

bool KinectGrabber::wedged() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->busy;
}

Result<RgbdFrame> KinectGrabber::grab(std::chrono::milliseconds deadline) {
  const auto end = Clock::now() + deadline;
  auto& i = *impl_;
  for (int round = 0; round < 16; ++round) {
    auto d = i.call(true, end);
    if (!d.ok()) return d.status();
    i.depth_q.push_back(std::move(d.value()));
    auto c = i.call(false, end);
    if (!c.ok()) return c.status();
    i.rgb_q.push_back(std::move(c.value()));
    while (i.depth_q.size() > 4) i.depth_q.pop_front();
    while (i.rgb_q.size() > 4) i.rgb_q.pop_front();
    if (auto f = i.pair()) {
      const bool any_valid = std::any_of(f->depth.begin(), f->depth.end(), [](float z) { return std::isfinite(z); });
      if (!any_valid && i.s.fail_on_all_invalid)
        return Status::error(ErrorCode::DeviceFault, "kinect: every depth pixel is invalid (lens covered, too close, or IR projector off)");
      return std::move(*f);
    }
  }
  return Status::error(ErrorCode::DeviceFault, "kinect: depth and RGB timestamps never came within the allowed skew");
}

// ---------------------------------------------------------------------------------------
ParamSchema KinectCamera::schema() {
  return {
      ParamBuilder("device_index").integer(0).range(0, 16).unit("1").doc("libfreenect device index"),
      ParamBuilder("depth_intrinsics").numbers({580.0, 580.0, 319.5, 239.5}, 4).unit("px").doc("depth camera fx fy cx cy (640x480)"),
      ParamBuilder("color_intrinsics").numbers({525.0, 525.0, 319.5, 239.5}, 4).unit("px").doc("colour camera fx fy cx cy; frames are registered to it"),
      ParamBuilder("depth_to_color").numbers({0.025, 0.0, 0.0, 0.0, 0.0, 0.0}, 6).unit("m, rad").doc("p_color = T p_depth as x y z rx ry rz"),
      ParamBuilder("min_depth").number(0.4).range(0.0, 10).unit("m").doc("nearer readings are invalid (NaN)"),
      ParamBuilder("max_depth").number(8.0).range(0.1, 20).unit("m").doc("farther readings are invalid (NaN)"),
      ParamBuilder("max_skew").integer(20000).range(0, 1e9).unit("1").doc("largest |depth - RGB| timestamp difference (device ticks) of one frame"),
      ParamBuilder("tick_rate").number(60e6).range(1, 1e10).unit("Hz").doc("device timestamp ticks per second"),
      ParamBuilder("fail_on_all_invalid").boolean(true).doc("a frame with no valid depth is a DeviceFault"),
  };
}

void KinectCamera::do_configure(const Parameters& p) {
  KinectSettings s;
  const auto intr = [](const std::vector<double>& v) { return CameraIntrinsics{kWidth, kHeight, v[0], v[1], v[2], v[3]}; };
  s.registration.depth = intr(p.get_doubles("depth_intrinsics"));
  s.registration.color = intr(p.get_doubles("color_intrinsics"));
  const auto& t = p.get_doubles("depth_to_color");
  s.registration.depth_to_color = Pose{Eigen::Vector3d(t[0], t[1], t[2]), Eigen::Vector3d(t[3], t[4], t[5])}.isometry();
  s.min_depth_m = p.get_double("min_depth");
  s.max_depth_m = p.get_double("max_depth");
  if (s.min_depth_m >= s.max_depth_m) throw ConfigError("", "kinect: min_depth must be below max_depth");
  s.max_skew_ticks = static_cast<std::uint32_t>(p.get_int("max_skew"));
  s.tick_rate_hz = p.get_double("tick_rate");
  s.fail_on_all_invalid = p.get_bool("fail_on_all_invalid");
  grabber_ = std::make_unique<KinectGrabber>(make_freenect_source(static_cast<int>(p.get_int("device_index"))), s);
}

Result<RgbdFrame> KinectCamera::do_grab(std::chrono::milliseconds deadline) {
  if (!grabber_) return Status::error(ErrorCode::NotReady, "kinect: not configured");
  return grabber_->grab(deadline);
}

}  // namespace pilegrasp::kinect
