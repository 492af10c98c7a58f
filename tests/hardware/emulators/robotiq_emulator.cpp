#include "robotiq_emulator.hpp"

#include <utility>  // before Asio: Boost 1.74 needs std::exchange under C++20
#include <boost/asio.hpp>

#include <fcntl.h>
#include <pty.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace pilegrasp::test {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------
GripperModel::GripperModel(GripperModelOptions o) : o_(o) {}

void GripperModel::write(const std::array<std::uint8_t, 6>& b) {
  ++writes_;
  const int act = b[0] & 1, gto = (b[0] >> 3) & 1;
  if (act && !rACT_) {  // rising edge: (re)activate, clears major faults
    gFLT_ = 0;
    gACT_ = 1;
    gSTA_ = 1;
    gOBJ_ = 0;
    activation_left_ = o_.activation_time_s;
    moving_ = false;
  } else if (!act) {
    gACT_ = 0;
    gSTA_ = 0;
    gGTO_ = 0;
    gOBJ_ = 0;
    moving_ = false;
  }
  rACT_ = act;
  rGTO_ = gto;
  rPR_ = b[3];
  rSP_ = b[4];
  rFR_ = b[5];
  if (!gto) return;
  if (gFLT_ >= 0x0A) return;  // major fault: ignores motion until reactivated
  if (!act) { gFLT_ = 7; return; }
  if (gSTA_ != 3) { gFLT_ = 5; return; }
  if (gFLT_ < 0x0A) gFLT_ = 0;
  pending_gPR_ = rPR_;  // applied one cycle later: the next read still shows the old status
}

std::array<std::uint8_t, 6> GripperModel::read() {
  const std::uint8_t status = static_cast<std::uint8_t>(gACT_ | (gGTO_ << 3) | (gSTA_ << 4) | (gOBJ_ << 6));
  std::array<std::uint8_t, 6> out{status, 0, static_cast<std::uint8_t>(gFLT_), static_cast<std::uint8_t>(gPR_),
                                  static_cast<std::uint8_t>(std::lround(gPO_)), static_cast<std::uint8_t>(gCU_)};
  if (pending_gPR_) {
    gPR_ = *pending_gPR_;
    pending_gPR_.reset();
    gGTO_ = 1;
    gOBJ_ = 0;
    moving_ = true;
    gCU_ = 0x10;
  }
  return out;
}

void GripperModel::advance(double dt) {
  if (gSTA_ == 1) {
    activation_left_ -= dt;
    if (activation_left_ <= 0) gSTA_ = 3;
  }
  if (!moving_ || gFLT_ >= 0x0A) return;
  // 20..150 mm/s over rSP 0..255, at 85 mm / 255 counts.
  const double counts_per_s = (20.0 + rSP_ / 255.0 * 130.0) * 255.0 / 85.0;
  const double target = std::clamp<double>(rPR_, o_.open_limit, o_.closed_limit);
  const double dir = target > gPO_ ? 1 : -1;
  double next = gPO_ + dir * counts_per_s * dt;
  if ((dir > 0 && next >= target) || (dir < 0 && next <= target)) next = target;
  if (dir > 0 && object_at_ && next >= *object_at_ && gPO_ <= *object_at_) {
    gPO_ = *object_at_;
    moving_ = false;
    gOBJ_ = 2;
    gCU_ = std::max(1, rFR_ / 8);
    return;
  }
  if (dir < 0 && obstacle_at_ && next <= *obstacle_at_ && gPO_ >= *obstacle_at_) {
    gPO_ = *obstacle_at_;
    moving_ = false;
    gOBJ_ = 1;
    gCU_ = std::max(1, rFR_ / 8);
    return;
  }
  gPO_ = next;
  if (gPO_ == target) {
    moving_ = false;
    gOBJ_ = 3;
    gCU_ = 0;
  }
}

void GripperModel::inject_fault(int f) {
  gFLT_ = f;
  if (f >= 0x0A) { moving_ = false; gCU_ = 0; }
}

void GripperModel::force_state(int gACT, int gGTO, int gSTA, int gOBJ, int gPR, int gPO, int gCU) {
  gACT_ = gACT; gGTO_ = gGTO; gSTA_ = gSTA; gOBJ_ = gOBJ; gPR_ = gPR; gPO_ = gPO; gCU_ = gCU;
  moving_ = false;
  pending_gPR_.reset();
}

// ---------------------------------------------------------------------------------------
namespace {
std::uint16_t crc(const std::uint8_t* d, std::size_t n) {
  std::uint16_t c = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= d[i];
    for (int k = 0; k < 8; ++k) c = (c & 1) ? std::uint16_t((c >> 1) ^ 0xA001) : std::uint16_t(c >> 1);
  }
  return c;
}
void append_crc(std::vector<std::uint8_t>& f) {
  const auto c = crc(f.data(), f.size());
  f.push_back(std::uint8_t(c & 0xFF));
  f.push_back(std::uint8_t(c >> 8));
}
}  // namespace

struct RobotiqRtuEmulator::Impl {
  GripperModel model;
  int slave;
  int master = -1, slave_fd = -1;
  std::string path;
  mutable std::mutex m;
  std::atomic<bool> stop{false}, no_reply{false}, closed{false};
  std::atomic<double> delay{0};
  int frames = 0, bad = 0;
  std::vector<std::vector<std::uint8_t>> sent;
  std::array<std::uint8_t, 6> command_image{};
  std::thread thread;
  Clock::time_point last = Clock::now();

  Impl(GripperModelOptions o, int s) : model(o), slave(s) {}

  void advance() {
    const auto now = Clock::now();
    model.advance(std::chrono::duration<double>(now - last).count());
    last = now;
  }

  /// Returns the frame length needed, 0 if unknown function (drop), -1 if more bytes needed.
  static long frame_length(const std::vector<std::uint8_t>& b) {
    if (b.size() < 2) return -1;
    switch (b[1]) {
      case 3: case 4: return 8;
      case 16: return b.size() < 7 ? -1 : 9 + b[6];
      case 23: return b.size() < 11 ? -1 : 13 + b[10];
      default: return 0;
    }
  }

  std::optional<std::vector<std::uint8_t>> handle(const std::vector<std::uint8_t>& f) {
    const auto u16 = [&](std::size_t i) { return unsigned(f[i] << 8 | f[i + 1]); };
    const std::uint8_t fc = f[1];
    std::vector<std::uint8_t> r{std::uint8_t(slave), fc};
    const auto write_regs = [&](unsigned addr, unsigned n, const std::uint8_t* data) {
      if (addr != 0x03E8 || n < 1 || n > 3) return false;
      for (unsigned i = 0; i < 2 * n; ++i) command_image[i] = data[i];
      model.write(command_image);
      return true;
    };
    const auto read_regs = [&](unsigned addr, unsigned n) {
      if (addr != 0x07D0 || n < 1 || n > 3) return false;
      const auto st = model.read();
      r.push_back(std::uint8_t(2 * n));
      for (unsigned i = 0; i < 2 * n; ++i) r.push_back(st[i]);
      return true;
    };
    if (fc == 3 || fc == 4) {
      if (!read_regs(u16(2), u16(4))) return std::nullopt;  // exceptions are not supported
    } else if (fc == 16) {
      if (f[6] != 2 * u16(4) || !write_regs(u16(2), u16(4), &f[7])) return std::nullopt;
      r.insert(r.end(), f.begin() + 2, f.begin() + 6);
    } else if (fc == 23) {
      if (f[10] != 2 * u16(8) || !write_regs(u16(6), u16(8), &f[11])) return std::nullopt;
      if (!read_regs(u16(2), u16(4))) return std::nullopt;
    }
    append_crc(r);
    return r;
  }

  void run() {
    std::vector<std::uint8_t> buf;
    auto last_byte = Clock::now();
    while (!stop) {
      if (closed) { std::this_thread::sleep_for(std::chrono::milliseconds(5)); continue; }
      pollfd p{master, POLLIN, 0};
      const int rc = ::poll(&p, 1, 2);
      std::lock_guard<std::mutex> lock(m);
      advance();
      if (rc > 0 && (p.revents & POLLIN)) {
        std::uint8_t tmp[256];
        const ssize_t n = ::read(master, tmp, sizeof(tmp));
        if (n > 0) {
          buf.insert(buf.end(), tmp, tmp + n);
          last_byte = Clock::now();
        }
      } else if (!buf.empty() && Clock::now() - last_byte > std::chrono::milliseconds(20)) {
        buf.clear();  // an incomplete frame followed by silence is garbage
      }
      while (!buf.empty()) {
        const long len = frame_length(buf);
        if (len == 0) { buf.clear(); break; }
        if (len < 0 || static_cast<long>(buf.size()) < len) break;
        std::vector<std::uint8_t> f(buf.begin(), buf.begin() + len);
        buf.erase(buf.begin(), buf.begin() + len);
        const std::uint16_t c = crc(f.data(), f.size() - 2);
        if (f[f.size() - 2] != (c & 0xFF) || f[f.size() - 1] != (c >> 8)) { ++bad; buf.clear(); break; }
        if (f[0] != slave) continue;  // another slave's frame: silence
        ++frames;
        if (no_reply) continue;
        auto reply = handle(f);
        if (!reply) continue;
        if (delay > 0) {
          m.unlock();
          std::this_thread::sleep_for(std::chrono::duration<double>(delay.load()));
          m.lock();
        }
        sent.push_back(*reply);
        if (!closed) (void)!::write(master, reply->data(), reply->size());
      }
    }
  }
};

RobotiqRtuEmulator::RobotiqRtuEmulator(GripperModelOptions o, int slave) : impl_(std::make_unique<Impl>(o, slave)) {
  char name[256] = {0};
  if (::openpty(&impl_->master, &impl_->slave_fd, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
  termios t{};
  ::tcgetattr(impl_->slave_fd, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(impl_->slave_fd, TCSANOW, &t);
  impl_->path = name;
  impl_->thread = std::thread([this] { impl_->run(); });
}

RobotiqRtuEmulator::~RobotiqRtuEmulator() {
  impl_->stop = true;
  impl_->thread.join();
  if (!impl_->closed) ::close(impl_->master);
  ::close(impl_->slave_fd);
}

std::string RobotiqRtuEmulator::device() const { return impl_->path; }
void RobotiqRtuEmulator::with_model(const std::function<void(GripperModel&)>& f) {
  std::lock_guard<std::mutex> lock(impl_->m);
  f(impl_->model);
}
void RobotiqRtuEmulator::set_no_reply(bool on) { impl_->no_reply = on; }
void RobotiqRtuEmulator::set_reply_delay(double s) { impl_->delay = s; }
void RobotiqRtuEmulator::close_line() {
  std::lock_guard<std::mutex> lock(impl_->m);
  if (impl_->closed) return;
  impl_->closed = true;
  ::close(impl_->master);
  ::close(impl_->slave_fd);  // last references: the driver's reads now fail (hang-up)
  impl_->slave_fd = ::open("/dev/null", O_RDONLY);
}
int RobotiqRtuEmulator::frames_received() const { std::lock_guard<std::mutex> l(impl_->m); return impl_->frames; }
int RobotiqRtuEmulator::bad_crc_frames() const { std::lock_guard<std::mutex> l(impl_->m); return impl_->bad; }
std::vector<std::vector<std::uint8_t>> RobotiqRtuEmulator::replies() const { std::lock_guard<std::mutex> l(impl_->m); return impl_->sent; }

// ---------------------------------------------------------------------------------------
namespace asio = boost::asio;
using asio::ip::tcp;

struct RobotiqUrcapEmulator::Impl {
  GripperModel model;
  std::mt19937_64 rng;
  asio::io_context io;
  tcp::acceptor acceptor{io};
  std::thread thread;
  std::mutex m;
  bool estop = false;
  int acks_nl = 0, acks_bare = 0;
  Clock::time_point last = Clock::now();
  std::array<int, 7> image{};  // ACT GTO ATR ARD POS SPE FOR

  struct Conn : std::enable_shared_from_this<Conn> {
    Impl* owner;
    tcp::socket socket;
    asio::steady_timer timer;
    std::string in;
    std::deque<std::string> out;
    bool writing = false;
    std::array<char, 512> rbuf{};
    std::string chunk;
    explicit Conn(Impl* o) : owner(o), socket(o->io), timer(o->io) {}
    void start() {
      auto self = shared_from_this();
      socket.async_read_some(asio::buffer(rbuf), [self](const boost::system::error_code& e, std::size_t n) {
        if (e) return;
        std::lock_guard<std::mutex> lock(self->owner->m);
        self->in.append(self->rbuf.data(), n);
        std::size_t nl;
        while ((nl = self->in.find('\n')) != std::string::npos) {
          const std::string line = self->in.substr(0, nl);
          self->in.erase(0, nl + 1);
          self->queue(self->owner->answer(line));
        }
        self->start();
      });
    }
    /// Replies go out in 1..3 random fragments with a short pause between them.
    void queue(const std::string& reply) {
      std::string rest = reply;
      std::uniform_int_distribution<int> parts(1, 3);
      for (int k = parts(owner->rng); k > 1 && rest.size() > 1; --k) {
        const std::size_t cut = std::uniform_int_distribution<std::size_t>(1, rest.size() - 1)(owner->rng);
        out.push_back(rest.substr(0, cut));
        rest.erase(0, cut);
      }
      out.push_back(rest);
      if (!writing) pump();
    }
    void pump() {
      if (out.empty()) { writing = false; return; }
      writing = true;
      chunk = out.front();
      out.pop_front();
      auto self = shared_from_this();
      asio::async_write(socket, asio::buffer(chunk), [self](const boost::system::error_code& e, std::size_t) {
        if (e) return;
        self->timer.expires_after(std::chrono::microseconds(500));
        self->timer.async_wait([self](const boost::system::error_code&) {
          std::lock_guard<std::mutex> lock(self->owner->m);
          self->pump();
        });
      });
    }
  };

  explicit Impl(GripperModelOptions o, std::uint64_t seed) : model(o), rng(seed) {}

  std::string answer(const std::string& line_in) {
    const auto now = Clock::now();
    model.advance(std::chrono::duration<double>(now - last).count());
    last = now;
    std::string line = line_in;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ss(line);
    std::string verb;
    ss >> verb;
    if (verb == "SET") {
      static const std::map<std::string, int> slot = {{"ACT", 0}, {"GTO", 1}, {"ATR", 2}, {"ARD", 3}, {"POS", 4}, {"SPE", 5}, {"FOR", 6}};
      std::string var;
      int value = 0;
      while (ss >> var >> value)
        if (auto it = slot.find(var); it != slot.end()) image[static_cast<std::size_t>(it->second)] = value;
      const std::array<std::uint8_t, 6> bytes{std::uint8_t(image[0] | image[1] << 3 | image[2] << 4 | image[3] << 5), 0, 0,
                                              std::uint8_t(image[4]), std::uint8_t(image[5]), std::uint8_t(image[6])};
      model.write(bytes);
      const bool newline = std::bernoulli_distribution(0.5)(rng);  // both forms occur in the field
      (newline ? acks_nl : acks_bare)++;
      return newline ? "ack\n" : "ack";
    }
    if (verb == "GET") {
      std::string var;
      ss >> var;
      if (estop) return "?\n";
      const auto st = model.read();
      int v = -1;
      if (var == "ACT") v = st[0] & 1;
      else if (var == "GTO") v = (st[0] >> 3) & 1;
      else if (var == "STA") v = (st[0] >> 4) & 3;
      else if (var == "OBJ") v = (st[0] >> 6) & 3;
      else if (var == "FLT") v = st[2] & 0x0F;
      else if (var == "PRE") v = st[3];
      else if (var == "POS") v = st[4];
      else if (var == "CUR") v = st[5];
      if (v < 0) return "?\n";
      return var + " " + std::to_string(v) + "\n";
    }
    return "?\n";
  }

  void accept() {
    auto c = std::make_shared<Conn>(this);
    acceptor.async_accept(c->socket, [this, c](const boost::system::error_code& e) {
      if (e) return;
      c->socket.set_option(tcp::no_delay(true));
      c->start();
      accept();
    });
  }
};

RobotiqUrcapEmulator::RobotiqUrcapEmulator(GripperModelOptions o, std::uint64_t seed) : impl_(std::make_unique<Impl>(o, seed)) {
  const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), 0);
  impl_->acceptor.open(ep.protocol());
  impl_->acceptor.bind(ep);
  impl_->acceptor.listen();
  impl_->accept();
  impl_->thread = std::thread([this] { impl_->io.run(); });
}
RobotiqUrcapEmulator::~RobotiqUrcapEmulator() {
  impl_->io.stop();
  impl_->thread.join();
}
int RobotiqUrcapEmulator::port() const { return impl_->acceptor.local_endpoint().port(); }
void RobotiqUrcapEmulator::with_model(const std::function<void(GripperModel&)>& f) {
  std::lock_guard<std::mutex> lock(impl_->m);
  f(impl_->model);
}
void RobotiqUrcapEmulator::set_emergency_stop(bool on) { std::lock_guard<std::mutex> l(impl_->m); impl_->estop = on; }
int RobotiqUrcapEmulator::acks_with_newline() const { std::lock_guard<std::mutex> l(impl_->m); return impl_->acks_nl; }
int RobotiqUrcapEmulator::acks_without_newline() const { std::lock_guard<std::mutex> l(impl_->m); return impl_->acks_bare; }

}  // namespace pilegrasp::test
