#include "ur_emulator.hpp"

#include <algorithm>
#include <future>
#include <utility>  // before Asio: Boost 1.74 needs std::exchange under C++20

#include <Eigen/Geometry>
#include <boost/asio.hpp>

#include <bit>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <thread>

namespace pilegrasp::test {

namespace asio = boost::asio;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

// ---- big-endian helpers (independent of the driver's codec)
void be16(std::vector<std::uint8_t>& b, unsigned v) { b.push_back(std::uint8_t(v >> 8)); b.push_back(std::uint8_t(v)); }
void be32(std::vector<std::uint8_t>& b, std::uint32_t v) { for (int s = 24; s >= 0; s -= 8) b.push_back(std::uint8_t(v >> s)); }
void bef64(std::vector<std::uint8_t>& b, double d) {
  const auto u = std::bit_cast<std::uint64_t>(d);
  for (int s = 56; s >= 0; s -= 8) b.push_back(std::uint8_t(u >> s));
}
std::uint64_t rd(const std::uint8_t* p, int n) { std::uint64_t v = 0; for (int i = 0; i < n; ++i) v = (v << 8) | p[i]; return v; }

std::vector<std::uint8_t> rtde_package(char type, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> b;
  be16(b, unsigned(payload.size() + 3));
  b.push_back(std::uint8_t(type));
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

const char* mode_name(int m) {
  static const char* n[] = {"NO_CONTROLLER", "DISCONNECTED", "CONFIRM_SAFETY", "BOOTING", "POWER_OFF", "POWER_ON", "IDLE", "BACKDRIVE", "RUNNING"};
  return m >= -1 && m <= 7 ? n[m + 1] : "UNKNOWN";
}
const char* safety_name(int m) {
  static const char* n[] = {"NORMAL", "REDUCED", "PROTECTIVE_STOP", "RECOVERY", "SAFEGUARD_STOP", "SYSTEM_EMERGENCY_STOP", "ROBOT_EMERGENCY_STOP"};
  return m >= 1 && m <= 7 ? n[m - 1] : "UNKNOWN";
}

/// RTDE variable types the emulator knows (URCL data_package.cpp subset).
std::optional<std::string> output_type(const std::string& n) {
  static const std::map<std::string, std::string> fixed = {
      {"timestamp", "DOUBLE"}, {"actual_q", "VECTOR6D"}, {"target_q", "VECTOR6D"}, {"actual_qd", "VECTOR6D"},
      {"actual_TCP_pose", "VECTOR6D"}, {"target_TCP_pose", "VECTOR6D"}, {"actual_TCP_speed", "VECTOR6D"},
      {"robot_mode", "INT32"}, {"safety_mode", "INT32"}, {"runtime_state", "UINT32"}, {"robot_status_bits", "UINT32"},
      {"safety_status_bits", "UINT32"}, {"speed_scaling", "DOUBLE"}};
  if (auto it = fixed.find(n); it != fixed.end()) return it->second;
  for (const char* prefix : {"output_int_register_", "output_double_register_", "input_int_register_", "input_double_register_"}) {
    const std::string p(prefix);
    if (n.rfind(p, 0) == 0) {
      const std::string num = n.substr(p.size());
      if (num.empty() || num.size() > 2 || num.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
      if (std::stoi(num) > 47) return std::nullopt;
      return p.find("int") != std::string::npos ? "INT32" : "DOUBLE";
    }
  }
  return std::nullopt;
}

std::vector<std::string> split(const std::string& s, char c) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) { if (ch == c) { out.push_back(cur); cur.clear(); } else cur += ch; }
  if (!s.empty()) out.push_back(cur);
  return out;
}

/// UR5 forward kinematics (standard DH, UR5 datasheet), tool flange pose as p[x..rz].
std::array<double, 6> ur5_fk(const std::array<double, 6>& q) {
  const double d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  const double alpha[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) {
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.rotate(Eigen::AngleAxisd(q[static_cast<std::size_t>(i)], Eigen::Vector3d::UnitZ()));
    step.translate(Eigen::Vector3d(a[i], 0, d[i]));
    step.rotate(Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX()));
    t = t * step;
  }
  Eigen::AngleAxisd aa(t.linear());
  const Eigen::Vector3d r = aa.axis() * aa.angle();
  return {t.translation().x(), t.translation().y(), t.translation().z(), r.x(), r.y(), r.z()};
}

/// Trapezoidal profile: distance covered at time t for length d, speed v, acceleration a.
struct Trapezoid {
  double d = 0, v = 1, a = 1, t_acc = 0, t_total = 0, v_peak = 0;
  void plan(double dist, double vmax, double amax) {
    d = dist; v = vmax; a = amax;
    if (d <= 0) { t_total = 0; return; }
    if (d >= v * v / a) { t_acc = v / a; v_peak = v; t_total = d / v + v / a; }
    else { t_acc = std::sqrt(d / a); v_peak = a * t_acc; t_total = 2 * t_acc; }
  }
  [[nodiscard]] double at(double t) const {
    if (t >= t_total) return d;
    if (t <= t_acc) return 0.5 * a * t * t;
    const double cruise_end = t_total - t_acc;
    if (t <= cruise_end) return 0.5 * a * t_acc * t_acc + v_peak * (t - t_acc);
    const double td = t_total - t;
    return d - 0.5 * a * td * td;
  }
};

}  // namespace

struct UrEmulator::Impl {
  UrEmulatorOptions opt;
  asio::io_context io;
  std::thread thread;
  mutable std::mutex m;
  std::mt19937_64 rng;

  tcp::acceptor dash_acc{io}, rtde_acc{io}, sec_acc{io}, rt_acc{io};
  asio::steady_timer tick_timer{io};

  // ---- robot state
  int robot_mode = 7, safety_mode = 1, runtime_state = 1;
  std::uint32_t safety_bits = 1, robot_status_bits = 1;
  std::array<double, 6> tcp_pose{}, q{};
  Clock::time_point t0 = Clock::now();
  std::optional<Clock::time_point> mode_change_at;
  int mode_after_change = 0;
  std::optional<Clock::time_point> protective_stop_at;
  std::array<int, 48> in_int{}, out_int{};
  std::array<double, 48> in_double{}, out_double{};

  // program / handshake
  bool program_loaded = false, handshake = false, never_ready = false;
  std::string program_name, program_text;
  int programs = 0;
  enum class Hs { Idle, Busy, Done } hs = Hs::Idle;
  int hs_seq = 0;
  int commands = 0, inputs = 0, last_cmd = 0;
  std::array<double, 8> last_args{};

  // motion
  bool moving = false, joint_move = false;
  std::array<double, 6> move_start{}, move_target{};
  Trapezoid profile;
  Clock::time_point move_t0;
  Eigen::Quaterniond rot_start, rot_target;
  MoveFault pending_fault = MoveFault::None;
  double pending_fault_after = 0;

  bool rtde_silent = false, segmentation = false, local_mode = false;
  std::vector<std::string> dash_log;

  // ---- connections
  struct Conn : std::enable_shared_from_this<Conn> {
    Impl* owner;
    tcp::socket socket;
    std::deque<std::uint8_t> out;
    bool writing = false, closed = false;
    std::vector<std::uint8_t> chunk;
    std::array<std::uint8_t, 4096> rbuf{};
    std::vector<std::uint8_t> in;
    asio::steady_timer timer;
    explicit Conn(Impl* o) : owner(o), socket(o->io), timer(o->io) {}
    virtual ~Conn() = default;
    virtual void on_data() = 0;
    void start_read() {
      auto self = shared_from_this();
      socket.async_read_some(asio::buffer(rbuf), [self](const boost::system::error_code& e, std::size_t n) {
        if (e) { self->close(); return; }
        {
          std::lock_guard<std::mutex> lock(self->owner->m);
          self->in.insert(self->in.end(), self->rbuf.begin(), self->rbuf.begin() + static_cast<long>(n));
          self->on_data();
        }
        if (!self->closed) self->start_read();
      });
    }
    void send(const std::vector<std::uint8_t>& b) {  // called with owner->m held, on the io thread
      if (closed) return;
      out.insert(out.end(), b.begin(), b.end());
      if (!writing) pump();
    }
    void send(const std::string& s) { send(std::vector<std::uint8_t>(s.begin(), s.end())); }
    void pump() {
      if (out.empty() || closed) { writing = false; return; }
      writing = true;
      std::size_t n = out.size();
      // Segmentation: split into chunks of 1..40 bytes with a short pause between them (so
      // package boundaries fall anywhere); whatever is queued meanwhile is coalesced into
      // the following chunks. Chunks stay large enough to keep up with 125 Hz.
      if (owner->segmentation) n = std::min<std::size_t>(n, std::uniform_int_distribution<std::size_t>(1, 40)(owner->rng));
      chunk.assign(out.begin(), out.begin() + static_cast<long>(n));
      out.erase(out.begin(), out.begin() + static_cast<long>(n));
      auto self = shared_from_this();
      asio::async_write(socket, asio::buffer(chunk), [self](const boost::system::error_code& e, std::size_t) {
        if (e) { self->close(); return; }
        std::lock_guard<std::mutex> lock(self->owner->m);
        if (self->owner->segmentation) {
          self->timer.expires_after(std::chrono::microseconds(100));
          self->timer.async_wait([self](const boost::system::error_code& e2) {
            if (e2) return;
            std::lock_guard<std::mutex> l2(self->owner->m);
            self->pump();
          });
        } else {
          self->pump();
        }
      });
    }
    void close(bool reset = false) {
      if (closed) return;
      closed = true;
      boost::system::error_code ig;
      if (reset) socket.set_option(asio::socket_base::linger(true, 0), ig);
      socket.close(ig);
      timer.cancel();
    }
  };
  std::vector<std::weak_ptr<Conn>> conns;

  struct DashConn : Conn {
    using Conn::Conn;
    void on_data() override {
      while (true) {
        auto it = std::find(in.begin(), in.end(), std::uint8_t('\n'));
        if (it == in.end()) return;
        std::string line(in.begin(), it);
        in.erase(in.begin(), it + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        send(owner->dashboard(line) + "\n");
      }
    }
  };

  struct RtdeConn : Conn {
    using Conn::Conn;
    int version = 1;
    std::vector<std::string> out_names;
    double freq = 0;
    bool streaming = false;
    std::map<int, std::vector<std::string>> in_recipes;
    asio::steady_timer stream_timer{owner->io};
    int periods = 0;
    void on_data() override {
      while (in.size() >= 3) {
        const std::size_t size = (std::size_t(in[0]) << 8) | in[1];
        if (size < 3) { close(); return; }
        if (in.size() < size) return;
        const char type = char(in[2]);
        std::vector<std::uint8_t> p(in.begin() + 3, in.begin() + static_cast<long>(size));
        in.erase(in.begin(), in.begin() + static_cast<long>(size));
        handle(type, p);
      }
    }
    void text_message(const std::string& msg) {
      std::vector<std::uint8_t> p{std::uint8_t(msg.size())};
      p.insert(p.end(), msg.begin(), msg.end());
      const std::string src = "emulator";
      p.push_back(std::uint8_t(src.size()));
      p.insert(p.end(), src.begin(), src.end());
      p.push_back(1);  // ERR
      send(rtde_package('M', p));
    }
    void handle(char type, const std::vector<std::uint8_t>& p) {
      switch (type) {
        case 'V': {
          const unsigned v = p.size() >= 2 ? unsigned(rd(p.data(), 2)) : 0;
          const bool ok = v == 1 || v == 2;
          if (ok) version = int(v);
          send(rtde_package('V', {std::uint8_t(ok ? 1 : 0)}));
          break;
        }
        case 'v': {
          std::vector<std::uint8_t> r;
          if (owner->opt.e_series) { be32(r, 5); be32(r, 11); be32(r, 1); be32(r, 108318); }
          else { be32(r, 3); be32(r, 15); be32(r, 7); be32(r, 106331); }
          send(rtde_package('v', r));
          break;
        }
        case 'O': {
          std::size_t at = 0;
          double f = 125;
          if (version >= 2) {
            if (p.size() < 8) { close(); return; }
            f = std::bit_cast<double>(rd(p.data(), 8));
            at = 8;
          }
          const auto names = split(std::string(p.begin() + static_cast<long>(at), p.end()), ',');
          std::vector<std::uint8_t> r;
          if (version >= 2) r.push_back(f > owner->opt.max_frequency_hz || f <= 0 ? 0 : 1);
          if (f > owner->opt.max_frequency_hz || f <= 0) {  // refused: no types
            send(rtde_package('O', r));
            break;
          }
          std::string types;
          bool all_found = true;
          for (const auto& n : names) {
            const auto t = output_type(n);
            all_found = all_found && t.has_value();
            types += (types.empty() ? "" : ",") + t.value_or("NOT_FOUND");
          }
          r.insert(r.end(), types.begin(), types.end());
          send(rtde_package('O', r));
          if (all_found) { out_names = names; freq = f; }
          break;
        }
        case 'I': {
          const auto names = split(std::string(p.begin(), p.end()), ',');
          std::string types;
          bool ok = true;
          for (const auto& n : names) {
            std::string t;
            if (n.rfind("input_", 0) != 0 || !output_type(n)) t = "NOT_FOUND";
            else if (owner->input_in_use(n, this)) t = "IN_USE";
            else t = *output_type(n);
            ok = ok && t != "NOT_FOUND" && t != "IN_USE";
            types += (types.empty() ? "" : ",") + t;
          }
          const int id = ok ? int(in_recipes.size()) + 1 : 0;
          if (ok) in_recipes[id] = names;
          std::vector<std::uint8_t> r{std::uint8_t(id)};
          r.insert(r.end(), types.begin(), types.end());
          send(rtde_package('I', r));
          break;
        }
        case 'S': {
          const bool ok = !out_names.empty();
          send(rtde_package('S', {std::uint8_t(ok ? 1 : 0)}));
          if (ok && !streaming) { streaming = true; schedule(); }
          break;
        }
        case 'P':
          streaming = false;
          send(rtde_package('P', {1}));
          break;
        case 'U': {
          if (p.empty() || !in_recipes.count(p[0])) { text_message("RTDE: unknown input recipe id"); break; }
          const auto& names = in_recipes[p[0]];
          std::size_t at = 1;
          for (const auto& n : names) {
            const bool is_int = n.find("_int_") != std::string::npos;
            const std::size_t sz = is_int ? 4 : 8;
            if (at + sz > p.size()) { text_message("RTDE: short data package"); return; }
            const int reg = std::stoi(n.substr(n.rfind('_') + 1));
            if (is_int) owner->in_int[std::size_t(reg)] = std::int32_t(std::uint32_t(rd(p.data() + at, 4)));
            else owner->in_double[std::size_t(reg)] = std::bit_cast<double>(rd(p.data() + at, 8));
            at += sz;
          }
          ++owner->inputs;
          break;
        }
        default: close();
      }
    }
    std::vector<std::uint8_t> data_package() {
      std::vector<std::uint8_t> r;
      if (version >= 2) r.push_back(1);
      for (const auto& n : out_names) {
        const auto t = *output_type(n);
        const auto v = owner->value(n);
        for (double x : v) {
          if (t == "INT32") be32(r, std::uint32_t(std::int32_t(std::lround(x))));
          else if (t == "UINT32") be32(r, std::uint32_t(std::llround(x)));
          else bef64(r, x);
        }
      }
      return rtde_package('U', r);
    }
    void schedule() {
      auto self = std::static_pointer_cast<RtdeConn>(shared_from_this());
      stream_timer.expires_after(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / freq)));
      stream_timer.async_wait([self](const boost::system::error_code& e) {
        if (e || self->closed) return;
        std::lock_guard<std::mutex> lock(self->owner->m);
        if (!self->streaming) return;
        if (!self->owner->rtde_silent) {
          // Every 40th period the controller "catches up" with a burst of 3 packages.
          const int n = (++self->periods % 40 == 0) ? 3 : 1;
          for (int i = 0; i < n; ++i) self->send(self->data_package());
        }
        self->schedule();
      });
    }
  };

  struct ScriptConn : Conn {
    using Conn::Conn;
    asio::steady_timer state_timer{owner->io};
    void on_data() override {
      if (owner->local_mode) { close(); return; }
      owner->script_text(*this);
    }
    void stream_state() {
      auto self = std::static_pointer_cast<ScriptConn>(shared_from_this());
      state_timer.expires_after(std::chrono::milliseconds(100));
      state_timer.async_wait([self](const boost::system::error_code& e) {
        if (e || self->closed) return;
        std::lock_guard<std::mutex> lock(self->owner->m);
        // A dummy ROBOT_STATE (type 16) package: int32 length incl. header, int8 type, body.
        std::vector<std::uint8_t> b;
        be32(b, 5 + 16);
        b.push_back(16);
        b.resize(b.size() + 16, 0);
        self->send(b);
        self->stream_state();
      });
    }
  };

  bool input_in_use(const std::string& name, const RtdeConn* except) {
    for (auto& w : conns) {
      auto c = w.lock();
      auto r = std::dynamic_pointer_cast<RtdeConn>(c);
      if (!r || r.get() == except || r->closed) continue;
      for (auto& [id, names] : r->in_recipes)
        if (std::find(names.begin(), names.end(), name) != names.end()) return true;
    }
    return false;
  }

  std::vector<double> value(const std::string& n) {
    if (n == "timestamp") return {std::chrono::duration<double>(Clock::now() - t0).count()};
    if (n == "actual_q" || n == "target_q") return {q.begin(), q.end()};
    if (n == "actual_TCP_pose" || n == "target_TCP_pose") return {tcp_pose.begin(), tcp_pose.end()};
    if (n == "actual_qd" || n == "actual_TCP_speed") return std::vector<double>(6, 0.0);
    if (n == "robot_mode") return {double(robot_mode)};
    if (n == "safety_mode") return {double(safety_mode)};
    if (n == "runtime_state") return {double(runtime_state)};
    if (n == "robot_status_bits") return {double(robot_status_bits)};
    if (n == "safety_status_bits") return {double(safety_bits)};
    if (n == "speed_scaling") return {1.0};
    const int reg = std::stoi(n.substr(n.rfind('_') + 1));
    if (n.rfind("output_int_register_", 0) == 0) return {double(out_int[std::size_t(reg)])};
    if (n.rfind("output_double_register_", 0) == 0) return {out_double[std::size_t(reg)]};
    if (n.rfind("input_int_register_", 0) == 0) return {double(in_int[std::size_t(reg)])};
    return {in_double[std::size_t(reg)]};
  }

  std::string program_state_word() const {
    return runtime_state == 2 ? "PLAYING" : runtime_state == 4 ? "PAUSED" : "STOPPED";
  }

  void stop_program() {
    runtime_state = 1;
    robot_status_bits &= ~2u;
    program_loaded = false;
    handshake = false;
    moving = false;
    hs = Hs::Idle;
  }

  std::string dashboard(const std::string& cmd) {
    dash_log.push_back(cmd);
    const auto now = Clock::now();
    if (cmd == "robotmode") return std::string("Robotmode: ") + mode_name(robot_mode);
    if (cmd == "safetymode") return std::string("Safetymode: ") + safety_name(safety_mode);
    if (cmd == "safetystatus") return std::string("Safetystatus: ") + safety_name(safety_mode);
    if (cmd == "PolyscopeVersion") return opt.e_series ? "URSoftware 5.11.1.108318 (Dec 06 2021)" : "URSoftware 3.15.7.106331 (Mar 24 2021)";
    if (cmd == "power on") {
      if (robot_mode == 3) { robot_mode = 4; mode_change_at = now + dur(opt.power_on_delay_s); mode_after_change = 5; }
      return "Powering on";
    }
    if (cmd == "power off") { robot_mode = 3; stop_program(); return "Powering off"; }
    if (cmd == "brake release") {
      if (robot_mode == 5) { mode_change_at = now + dur(opt.brake_release_delay_s); mode_after_change = 7; }
      return "Brake releasing";
    }
    if (cmd == "play") {
      if (program_text.empty() || robot_mode != 7 || safety_mode != 1) return "Failed to execute: play";
      start_program();
      return "Starting program";
    }
    if (cmd == "stop") { stop_program(); return "Stopped"; }
    if (cmd == "programState") return program_state_word() + " " + (program_name.empty() ? "<unnamed>" : program_name);
    if (cmd == "unlock protective stop") {
      if (safety_mode == 3 && protective_stop_at && now - *protective_stop_at < dur(opt.protective_unlock_refusal_s))
        return "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of protective stop before unlocking";
      if (safety_mode == 3) {
        safety_mode = 1;
        safety_bits = 1;
        stop_program();  // the program must be uploaded again
      }
      return "Protective stop releasing";
    }
    if (cmd == "close safety popup") return "closing safety popup";
    if (cmd == "is in remote control") return "true";
    return "Could not understand: '" + cmd + "'";
  }

  static Clock::duration dur(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }

  void start_program() {
    program_loaded = true;
    runtime_state = 2;
    robot_status_bits |= 2u;
    hs = Hs::Idle;
    out_int[std::size_t(opt.handshake_register_offset)] = 0;
    handshake = program_text.find("read_input_integer_register(" + std::to_string(opt.handshake_register_offset) + ")") != std::string::npos;
  }

  void script_text(ScriptConn& c) {
    // Only complete text (ending in '\n') counts; a program is `def NAME():` ... `end`.
    while (true) {
      std::string buf(c.in.begin(), c.in.end());
      if (buf.rfind("def ", 0) == 0 || buf.rfind("sec ", 0) == 0) {
        const auto end = buf.find("\nend\n");
        if (end == std::string::npos) return;
        const std::string prog = buf.substr(0, end + 5);
        c.in.erase(c.in.begin(), c.in.begin() + static_cast<long>(prog.size()));
        if (prog.rfind("sec ", 0) == 0) continue;  // secondary programs: no motion, ignored
        ++programs;
        program_text = prog;
        program_name = prog.substr(4, prog.find('(') - 4);
        moving = false;
        if (robot_mode == 7 && safety_mode == 1) start_program();
        else stop_program();
      } else {
        const auto nl = buf.find('\n');
        if (nl == std::string::npos) return;
        const std::string stmt = buf.substr(0, nl);
        c.in.erase(c.in.begin(), c.in.begin() + static_cast<long>(nl + 1));
        if (stmt.rfind("stopl", 0) == 0 || stmt.rfind("stopj", 0) == 0) moving = false;
      }
    }
  }

  void begin_move(bool joints, const std::array<double, 8>& args) {
    joint_move = joints;
    move_t0 = Clock::now();
    for (std::size_t i = 0; i < 6; ++i) move_target[i] = args[i];
    double dist = 0;
    if (joints) {
      move_start = q;
      for (std::size_t i = 0; i < 6; ++i) dist = std::max(dist, std::abs(args[i] - q[i]));
    } else {
      move_start = tcp_pose;
      dist = std::sqrt(std::pow(args[0] - tcp_pose[0], 2) + std::pow(args[1] - tcp_pose[1], 2) + std::pow(args[2] - tcp_pose[2], 2));
      const auto quat = [](const std::array<double, 6>& p) {
        const Eigen::Vector3d r(p[3], p[4], p[5]);
        const double ang = r.norm();
        return ang > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(ang, r / ang)) : Eigen::Quaterniond::Identity();
      };
      rot_start = quat(tcp_pose);
      rot_target = quat(move_target);
      dist = std::max(dist, 0.1 * rot_start.angularDistance(rot_target));  // rotation-only moves take time too
    }
    profile.plan(dist, std::max(args[6], 1e-3), std::max(args[7], 1e-3));
    moving = true;
  }

  void apply_fault(MoveFault f) {
    switch (f) {
      case MoveFault::ProtectiveStop: protective_stop(); break;
      case MoveFault::EmergencyStop: emergency_stop(); break;
      case MoveFault::RtdeSilent: rtde_silent = true; break;
      case MoveFault::TcpReset: reset_connections(); break;
      case MoveFault::ScriptDies: stop_program(); break;
      case MoveFault::None: break;
    }
  }
  void protective_stop() {
    safety_mode = 3;
    safety_bits = (1u << 2) | (1u << 10);
    moving = false;
    if (runtime_state == 2) runtime_state = 4;  // PAUSED; the command never reaches DONE
    protective_stop_at = Clock::now();
  }
  void emergency_stop() {
    safety_mode = 7;
    safety_bits = (1u << 6) | (1u << 7) | (1u << 10);
    stop_program();
  }
  void reset_connections() {
    for (auto& w : conns)
      if (auto c = w.lock()) c->close(true);
    conns.clear();
  }

  void tick() {
    const auto now = Clock::now();
    if (mode_change_at && now >= *mode_change_at) {
      robot_mode = mode_after_change;
      mode_change_at.reset();
    }
    if (moving) {
      const double t = std::chrono::duration<double>(now - move_t0).count();
      if (pending_fault != MoveFault::None && t >= pending_fault_after) {
        const auto f = pending_fault;
        pending_fault = MoveFault::None;
        apply_fault(f);
      }
    }
    if (moving) {
      const double t = std::chrono::duration<double>(now - move_t0).count();
      const double s = profile.d > 0 ? profile.at(t) / profile.d : 1.0;
      if (joint_move) {
        for (std::size_t i = 0; i < 6; ++i) q[i] = move_start[i] + s * (move_target[i] - move_start[i]);
        tcp_pose = ur5_fk(q);
      } else {
        for (std::size_t i = 0; i < 3; ++i) tcp_pose[i] = move_start[i] + s * (move_target[i] - move_start[i]);
        const Eigen::AngleAxisd aa(rot_start.slerp(s, rot_target));
        const Eigen::Vector3d r = aa.axis() * aa.angle();
        for (std::size_t i = 0; i < 3; ++i) tcp_pose[3 + i] = r[static_cast<long>(i)];
      }
      if (t >= profile.t_total) {
        moving = false;
        if (!joint_move) for (std::size_t i = 0; i < 6; ++i) tcp_pose[i] = move_target[i];
      }
    }
    // The register handshake of the uploaded control script.
    const std::size_t cmd_reg = std::size_t(opt.handshake_register_offset), seq_reg = cmd_reg + 1;
    if (runtime_state == 2 && handshake && !never_ready) {
      const int cmd = in_int[cmd_reg];
      switch (hs) {
        case Hs::Idle:
          if (cmd == 0) out_int[cmd_reg] = 1;
          else if (out_int[cmd_reg] == 1) {
            hs = Hs::Busy;
            hs_seq = in_int[seq_reg];
            out_int[cmd_reg] = 0;
            ++commands;
            last_cmd = cmd;
            for (std::size_t k = 0; k < 8; ++k) last_args[k] = in_double[cmd_reg + k];
            if (cmd == 3) begin_move(false, last_args);
            else if (cmd == 1) begin_move(true, last_args);
            else moving = false;  // stopl / unknown: nothing to execute
          }
          break;
        case Hs::Busy:
          if (!moving) {
            out_int[seq_reg] = hs_seq;
            out_int[cmd_reg] = 2;
            hs = Hs::Done;
          }
          break;
        case Hs::Done:
          if (cmd == 0) { hs = Hs::Idle; out_int[cmd_reg] = 1; }
          break;
      }
    }
  }

  void schedule_tick() {
    tick_timer.expires_after(std::chrono::milliseconds(2));
    tick_timer.async_wait([this](const boost::system::error_code& e) {
      if (e) return;
      {
        std::lock_guard<std::mutex> lock(m);
        tick();
      }
      schedule_tick();
    });
  }

  template <class C>
  void accept(tcp::acceptor& acc) {
    auto c = std::make_shared<C>(this);
    acc.async_accept(c->socket, [this, c, &acc](const boost::system::error_code& e) {
      if (e) return;
      c->socket.set_option(tcp::no_delay(true));
      {
        std::lock_guard<std::mutex> lock(m);
        conns.push_back(c);
        if constexpr (std::is_same_v<C, DashConn>) c->send(std::string("Connected: Universal Robots Dashboard Server\n"));
        if constexpr (std::is_same_v<C, ScriptConn>) c->stream_state();
      }
      c->start_read();
      accept<C>(acc);
    });
  }

  static void listen(tcp::acceptor& a) {
    const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), 0);
    a.open(ep.protocol());
    a.set_option(asio::socket_base::reuse_address(true));
    a.bind(ep);
    a.listen();
  }
};

UrEmulator::UrEmulator(UrEmulatorOptions options) : impl_(std::make_unique<Impl>()) {
  auto& i = *impl_;
  i.opt = options;
  i.rng.seed(options.seed);
  i.robot_mode = options.initial_robot_mode;
  i.tcp_pose = options.start_tcp;
  i.q = options.start_q;
  if (i.robot_mode == 2 && options.boot_time_s >= 0) {
    i.mode_change_at = Clock::now() + Impl::dur(options.boot_time_s);
    i.mode_after_change = 3;
  }
  for (auto* a : {&i.dash_acc, &i.rtde_acc, &i.sec_acc, &i.rt_acc}) Impl::listen(*a);
  i.accept<Impl::DashConn>(i.dash_acc);
  i.accept<Impl::RtdeConn>(i.rtde_acc);
  i.accept<Impl::ScriptConn>(i.sec_acc);
  i.accept<Impl::ScriptConn>(i.rt_acc);
  i.schedule_tick();
  i.thread = std::thread([this] { impl_->io.run(); });
}

UrEmulator::~UrEmulator() {
  asio::post(impl_->io, [this] {
    std::lock_guard<std::mutex> lock(impl_->m);
    boost::system::error_code ig;
    for (auto* a : {&impl_->dash_acc, &impl_->rtde_acc, &impl_->sec_acc, &impl_->rt_acc}) a->close(ig);
    impl_->tick_timer.cancel();
    impl_->reset_connections();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  impl_->io.stop();
  impl_->thread.join();
}

int UrEmulator::dashboard_port() const { return impl_->dash_acc.local_endpoint().port(); }
int UrEmulator::rtde_port() const { return impl_->rtde_acc.local_endpoint().port(); }
int UrEmulator::secondary_port() const { return impl_->sec_acc.local_endpoint().port(); }
int UrEmulator::realtime_port() const { return impl_->rt_acc.local_endpoint().port(); }

#define LOCKED std::lock_guard<std::mutex> lock(impl_->m)
void UrEmulator::fault_during_next_move(MoveFault f, double after_s) { LOCKED; impl_->pending_fault = f; impl_->pending_fault_after = after_s; }
void UrEmulator::trigger_protective_stop() { LOCKED; impl_->protective_stop(); }
void UrEmulator::trigger_emergency_stop() { LOCKED; impl_->emergency_stop(); }
void UrEmulator::set_rtde_silent(bool s) { LOCKED; impl_->rtde_silent = s; }
void UrEmulator::reset_all_connections() {
  // Sockets belong to the io thread: close them there.
  std::promise<void> done;
  asio::post(impl_->io, [this, &done] { { LOCKED; impl_->reset_connections(); } done.set_value(); });
  done.get_future().wait();
}
void UrEmulator::kill_script() { LOCKED; impl_->stop_program(); }
void UrEmulator::set_never_ready(bool n) { LOCKED; impl_->never_ready = n; }
void UrEmulator::set_segmentation(bool on) { LOCKED; impl_->segmentation = on; }
void UrEmulator::set_local_mode(bool on) { LOCKED; impl_->local_mode = on; }
std::array<double, 6> UrEmulator::tcp() const { LOCKED; return impl_->tcp_pose; }
std::array<double, 6> UrEmulator::q() const { LOCKED; return impl_->q; }
int UrEmulator::robot_mode() const { LOCKED; return impl_->robot_mode; }
int UrEmulator::safety_mode() const { LOCKED; return impl_->safety_mode; }
int UrEmulator::runtime_state() const { LOCKED; return impl_->runtime_state; }
bool UrEmulator::moving() const { LOCKED; return impl_->moving; }
int UrEmulator::commands_accepted() const { LOCKED; return impl_->commands; }
int UrEmulator::input_packages() const { LOCKED; return impl_->inputs; }
int UrEmulator::programs_received() const { LOCKED; return impl_->programs; }
std::string UrEmulator::last_program() const { LOCKED; return impl_->program_text; }
std::vector<std::string> UrEmulator::dashboard_log() const { LOCKED; return impl_->dash_log; }
int UrEmulator::last_command() const { LOCKED; return impl_->last_cmd; }
std::array<double, 8> UrEmulator::last_command_arguments() const { LOCKED; return impl_->last_args; }
#undef LOCKED

}  // namespace pilegrasp::test
