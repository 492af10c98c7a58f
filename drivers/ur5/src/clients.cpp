#include <pilegrasp/ur5/clients.hpp>

#include <utility>  // before Asio: Boost 1.74 needs std::exchange under C++20
#include <boost/asio.hpp>

#include <bit>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <future>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

namespace pilegrasp::ur5 {

namespace asio = boost::asio;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

std::chrono::nanoseconds to_ns(Seconds s) { return std::chrono::duration_cast<std::chrono::nanoseconds>(s); }

std::string endpoint_text(const std::string& host, int port) { return host + ":" + std::to_string(port); }

/// Runs async operations of one socket on a private io_context in the caller's thread, with a
/// deadline: the socket is closed when it passes, which completes the operation with an error.
class DeadlineRunner {
 public:
  explicit DeadlineRunner(asio::io_context& io) : io_(io) {}
  /// Returns false on timeout.
  bool run(Seconds timeout, tcp::socket& socket) {
    io_.restart();
    io_.run_for(to_ns(timeout));
    if (!io_.stopped()) {
      boost::system::error_code ignored;
      socket.close(ignored);
      io_.run();  // let the cancelled handlers finish
      return false;
    }
    return true;
  }
 private:
  asio::io_context& io_;
};

/// An io_context running on its own thread, for connections that must be read continuously.
struct IoThread {
  asio::io_context io;
  asio::executor_work_guard<asio::io_context::executor_type> guard{io.get_executor()};
  std::thread thread{[this] { io.run(); }};
  ~IoThread() { stop(); }
  void stop() {
    guard.reset();
    io.stop();
    if (thread.joinable()) thread.join();
  }
};

/// Connects `socket` (bound to the io thread's context) within `timeout`.
Status connect_on_thread(IoThread& t, tcp::socket& socket, const std::string& host, int port, Seconds timeout) {
  auto done = std::make_shared<std::promise<boost::system::error_code>>();
  auto fut = done->get_future();
  asio::post(t.io, [&socket, host, port, done] {
    boost::system::error_code ec;
    const auto address = asio::ip::make_address(host, ec);
    if (ec) {
      done->set_value(ec);
      return;
    }
    socket.async_connect(tcp::endpoint(address, static_cast<unsigned short>(port)),
                         [done](const boost::system::error_code& e) { done->set_value(e); });
  });
  if (fut.wait_for(to_ns(timeout)) != std::future_status::ready) {
    asio::post(t.io, [&socket] {
      boost::system::error_code ignored;
      socket.close(ignored);
    });
    fut.wait();
    return Status::error(ErrorCode::Timeout, "connect to " + endpoint_text(host, port) + " timed out after " +
                                                 std::to_string(timeout.count()) + " s");
  }
  const auto ec = fut.get();
  if (ec) return Status::error(ErrorCode::Disconnected, "connect to " + endpoint_text(host, port) + ": " + ec.message());
  socket.set_option(tcp::no_delay(true));
  return Status::success();
}

/// Writes all of `data` on the io thread within `timeout`; closes the socket on timeout.
Status write_on_thread(IoThread& t, tcp::socket& socket, std::shared_ptr<const std::vector<std::uint8_t>> data,
                       Seconds timeout, const std::string& what) {
  auto done = std::make_shared<std::promise<boost::system::error_code>>();
  auto fut = done->get_future();
  asio::post(t.io, [&socket, data, done] {
    asio::async_write(socket, asio::buffer(*data),
                      [done, data](const boost::system::error_code& e, std::size_t) { done->set_value(e); });
  });
  if (fut.wait_for(to_ns(timeout)) != std::future_status::ready) {
    asio::post(t.io, [&socket] {
      boost::system::error_code ignored;
      socket.close(ignored);
    });
    fut.wait();
    return Status::error(ErrorCode::Timeout, what + ": write timed out");
  }
  const auto ec = fut.get();
  if (ec) return Status::error(ErrorCode::Disconnected, what + ": write failed: " + ec.message());
  return Status::success();
}

void put_u16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v >> 8));
  b.push_back(static_cast<std::uint8_t>(v));
}
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
}
void put_f64(std::vector<std::uint8_t>& b, double v) {
  const auto u = std::bit_cast<std::uint64_t>(v);
  for (int s = 56; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(u >> s));
}
std::uint64_t get_be(const std::uint8_t* p, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

std::string join_commas(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? "," : "") + names[i];
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Dashboard
struct DashboardClient::Impl {
  asio::io_context io;
  tcp::socket socket{io};
  asio::streambuf buffer;
  bool is_connected = false;

  Result<std::string> read_line(Seconds timeout, const std::string& what) {
    boost::system::error_code result = asio::error::would_block;
    asio::async_read_until(socket, buffer, '\n', [&](const boost::system::error_code& e, std::size_t) { result = e; });
    DeadlineRunner runner(io);
    if (!runner.run(timeout, socket)) {
      is_connected = false;
      return Status::error(ErrorCode::Timeout, "dashboard: no reply to '" + what + "' within " + std::to_string(timeout.count()) + " s");
    }
    if (result) {
      is_connected = false;
      return Status::error(ErrorCode::Disconnected, "dashboard: connection lost waiting for '" + what + "': " + result.message());
    }
    std::istream in(&buffer);
    std::string line;
    std::getline(in, line);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  }
};

DashboardClient::DashboardClient() : impl_(std::make_unique<Impl>()) {}
DashboardClient::~DashboardClient() { close(); }

Status DashboardClient::connect(const std::string& host, int port, Seconds timeout) {
  close();
  impl_ = std::make_unique<Impl>();
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(host, ec);
  if (ec) return Status::error(ErrorCode::InvalidInput, "dashboard: bad host address '" + host + "'");
  boost::system::error_code result = asio::error::would_block;
  impl_->socket.async_connect(tcp::endpoint(address, static_cast<unsigned short>(port)),
                              [&](const boost::system::error_code& e) { result = e; });
  DeadlineRunner runner(impl_->io);
  if (!runner.run(timeout, impl_->socket))
    return Status::error(ErrorCode::Timeout, "dashboard: connect to " + endpoint_text(host, port) + " timed out");
  if (result) return Status::error(ErrorCode::Disconnected, "dashboard: connect to " + endpoint_text(host, port) + ": " + result.message());
  impl_->is_connected = true;
  auto greeting = impl_->read_line(timeout, "greeting");
  if (!greeting.ok()) return greeting.status();
  if (greeting.value() != kGreeting) {
    close();
    return Status::error(ErrorCode::DeviceFault, "dashboard: unexpected greeting '" + greeting.value() + "'");
  }
  return Status::success();
}

Result<std::string> DashboardClient::command(const std::string& line, Seconds timeout) {
  if (!impl_->is_connected) return Status::error(ErrorCode::Disconnected, "dashboard: not connected");
  const std::string text = line + "\n";
  boost::system::error_code result = asio::error::would_block;
  asio::async_write(impl_->socket, asio::buffer(text), [&](const boost::system::error_code& e, std::size_t) { result = e; });
  DeadlineRunner runner(impl_->io);
  if (!runner.run(timeout, impl_->socket)) {
    impl_->is_connected = false;
    return Status::error(ErrorCode::Timeout, "dashboard: sending '" + line + "' timed out");
  }
  if (result) {
    impl_->is_connected = false;
    return Status::error(ErrorCode::Disconnected, "dashboard: sending '" + line + "': " + result.message());
  }
  return impl_->read_line(timeout, line);
}

void DashboardClient::close() {
  if (!impl_) return;
  boost::system::error_code ignored;
  impl_->socket.close(ignored);
  impl_->is_connected = false;
}
bool DashboardClient::connected() const { return impl_ && impl_->is_connected; }

// ---------------------------------------------------------------------------------------
// RTDE codec
namespace rtde {
std::optional<FieldType> parse_field_type(const std::string& n) {
  static const std::map<std::string, FieldType> m = {
      {"BOOL", FieldType::Bool},         {"UINT8", FieldType::Uint8},          {"INT32", FieldType::Int32},
      {"UINT32", FieldType::Uint32},     {"UINT64", FieldType::Uint64},        {"DOUBLE", FieldType::Double},
      {"VECTOR3D", FieldType::Vector3d}, {"VECTOR6D", FieldType::Vector6d},    {"VECTOR6INT32", FieldType::Vector6Int32},
      {"VECTOR6UINT32", FieldType::Vector6Uint32}};
  const auto it = m.find(n);
  if (it == m.end()) return std::nullopt;
  return it->second;
}
std::size_t field_count(FieldType t) {
  switch (t) {
    case FieldType::Vector3d: return 3;
    case FieldType::Vector6d: case FieldType::Vector6Int32: case FieldType::Vector6Uint32: return 6;
    default: return 1;
  }
}
static std::size_t element_size(FieldType t) {
  switch (t) {
    case FieldType::Bool: case FieldType::Uint8: return 1;
    case FieldType::Int32: case FieldType::Uint32: case FieldType::Vector6Int32: case FieldType::Vector6Uint32: return 4;
    default: return 8;
  }
}
std::size_t field_size(FieldType t) { return field_count(t) * element_size(t); }

std::vector<std::uint8_t> make_package(std::uint8_t type, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> b;
  b.reserve(payload.size() + 3);
  put_u16(b, static_cast<std::uint16_t>(payload.size() + 3));
  b.push_back(type);
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

static double decode_element(FieldType t, const std::uint8_t* p) {
  switch (t) {
    case FieldType::Bool: case FieldType::Uint8: return p[0];
    case FieldType::Int32: case FieldType::Vector6Int32: return static_cast<std::int32_t>(static_cast<std::uint32_t>(get_be(p, 4)));
    case FieldType::Uint32: case FieldType::Vector6Uint32: return static_cast<double>(get_be(p, 4));
    case FieldType::Uint64: return static_cast<double>(get_be(p, 8));
    default: return std::bit_cast<double>(get_be(p, 8));
  }
}
static void encode_element(FieldType t, double v, std::vector<std::uint8_t>& b) {
  switch (t) {
    case FieldType::Bool: case FieldType::Uint8: b.push_back(static_cast<std::uint8_t>(std::lround(v))); break;
    case FieldType::Int32: case FieldType::Vector6Int32:
      put_u32(b, static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(v)))); break;
    case FieldType::Uint32: case FieldType::Vector6Uint32: put_u32(b, static_cast<std::uint32_t>(std::llround(v))); break;
    case FieldType::Uint64: {
      const auto u = static_cast<std::uint64_t>(std::llround(v));
      put_u32(b, static_cast<std::uint32_t>(u >> 32));
      put_u32(b, static_cast<std::uint32_t>(u));
      break;
    }
    default: put_f64(b, v);
  }
}
}  // namespace rtde

// ---------------------------------------------------------------------------------------
// RTDE client
struct RtdeClient::Impl {
  IoThread t;
  tcp::socket socket{t.io};
  mutable std::mutex m;
  mutable std::condition_variable cv;
  std::mutex write_mutex;
  std::deque<std::pair<std::uint8_t, std::vector<std::uint8_t>>> replies;
  std::vector<std::string> out_names;
  std::vector<rtde::FieldType> out_types;
  int out_recipe_id = -1;
  std::map<int, std::vector<rtde::FieldType>> in_recipes;
  std::optional<RtdeSample> sample;
  std::uint64_t counter = 0;
  bool is_connected = false;
  std::string reason;
  std::string text_message;
  std::array<std::uint8_t, 3> header{};
  std::vector<std::uint8_t> body;

  void lost(const std::string& why) {
    std::lock_guard<std::mutex> lock(m);
    if (is_connected) reason = why;
    is_connected = false;
    cv.notify_all();
  }
  void read_header() {
    asio::async_read(socket, asio::buffer(header), [this](const boost::system::error_code& e, std::size_t) {
      if (e) return lost("RTDE connection lost: " + e.message());
      const std::size_t size = (std::size_t(header[0]) << 8) | header[1];
      if (size < 3) return lost("RTDE framing error: package size " + std::to_string(size));
      body.resize(size - 3);
      asio::async_read(socket, asio::buffer(body), [this](const boost::system::error_code& e2, std::size_t) {
        if (e2) return lost("RTDE connection lost: " + e2.message());
        handle(header[2], body);
        read_header();
      });
    });
  }
  void handle(std::uint8_t type, const std::vector<std::uint8_t>& payload) {
    std::lock_guard<std::mutex> lock(m);
    if (type == rtde::kDataPackage) {
      ++counter;
      if (payload.empty() || static_cast<int>(payload[0]) != out_recipe_id) return;
      RtdeSample s;
      s.received = Clock::now();
      s.counter = counter;
      std::size_t at = 1;
      for (const auto t : out_types) {
        const std::size_t n = rtde::field_count(t), es = rtde::field_size(t) / n;
        if (at + n * es > payload.size()) {
          text_message = "short RTDE data package ignored";
          return;
        }
        std::vector<double> v(n);
        for (std::size_t i = 0; i < n; ++i, at += es) v[i] = rtde::decode_element(t, payload.data() + at);
        s.fields.push_back(std::move(v));
      }
      sample = std::move(s);  // drain to the newest: older packages are simply replaced
    } else if (type == rtde::kTextMessage) {
      // v2: uint8 len, msg, uint8 srclen, src, uint8 level
      if (!payload.empty()) {
        const std::size_t n = std::min<std::size_t>(payload[0], payload.size() - 1);
        text_message.assign(payload.begin() + 1, payload.begin() + 1 + static_cast<long>(n));
      }
    } else {
      replies.emplace_back(type, payload);
    }
    cv.notify_all();
  }

  Result<std::vector<std::uint8_t>> request(std::uint8_t type, const std::vector<std::uint8_t>& payload, Seconds timeout) {
    {
      std::lock_guard<std::mutex> lock(m);
      if (!is_connected) return Status::error(ErrorCode::Disconnected, "RTDE: not connected (" + reason + ")");
      replies.clear();
    }
    const std::string what = std::string("RTDE '") + static_cast<char>(type) + "'";
    {
      std::lock_guard<std::mutex> wl(write_mutex);
      Status s = write_on_thread(t, socket, std::make_shared<std::vector<std::uint8_t>>(rtde::make_package(type, payload)), timeout, what);
      if (!s.ok()) return s;
    }
    std::unique_lock<std::mutex> lock(m);
    const auto deadline = Clock::now() + to_ns(timeout);
    while (true) {
      for (auto it = replies.begin(); it != replies.end(); ++it)
        if (it->first == type) {
          auto reply = std::move(it->second);
          replies.erase(it);
          return reply;
        }
      if (!is_connected) return Status::error(ErrorCode::Disconnected, what + ": " + reason);
      if (cv.wait_until(lock, deadline) == std::cv_status::timeout)
        return Status::error(ErrorCode::Timeout, what + ": no reply within " + std::to_string(timeout.count()) + " s");
    }
  }
};

RtdeClient::RtdeClient() = default;
RtdeClient::~RtdeClient() { close(); }

Status RtdeClient::connect(const std::string& host, int port, Seconds timeout) {
  close();
  impl_ = std::make_shared<Impl>();
  Status s = connect_on_thread(impl_->t, impl_->socket, host, port, timeout);
  if (!s.ok()) return Status::error(s.code, "RTDE: " + s.message);
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    impl_->is_connected = true;
  }
  asio::post(impl_->t.io, [impl = impl_.get()] { impl->read_header(); });
  return Status::success();
}

Status RtdeClient::negotiate_protocol(std::uint16_t version, Seconds timeout) {
  if (!impl_) return Status::error(ErrorCode::Disconnected, "RTDE: not connected");
  std::vector<std::uint8_t> p;
  put_u16(p, version);
  auto r = impl_->request(rtde::kRequestProtocolVersion, p, timeout);
  if (!r.ok()) return r.status();
  if (r.value().empty() || r.value()[0] != 1)
    return Status::error(ErrorCode::DeviceFault, "RTDE: controller refused protocol version " + std::to_string(version));
  return Status::success();
}

Result<std::array<std::uint32_t, 4>> RtdeClient::controller_version(Seconds timeout) {
  if (!impl_) return Status::error(ErrorCode::Disconnected, "RTDE: not connected");
  auto r = impl_->request(rtde::kGetUrcontrolVersion, {}, timeout);
  if (!r.ok()) return r.status();
  if (r.value().size() < 16) return Status::error(ErrorCode::DeviceFault, "RTDE: short controller version reply");
  std::array<std::uint32_t, 4> v{};
  for (int i = 0; i < 4; ++i) v[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(get_be(r.value().data() + 4 * i, 4));
  return v;
}

Status RtdeClient::setup_outputs(const std::vector<std::string>& names, double frequency_hz, Seconds timeout) {
  if (!impl_) return Status::error(ErrorCode::Disconnected, "RTDE: not connected");
  std::vector<std::uint8_t> p;
  put_f64(p, frequency_hz);
  const std::string joined = join_commas(names);
  if (joined.size() > 2048) return Status::error(ErrorCode::InvalidInput, "RTDE: output name list exceeds 2048 bytes");
  p.insert(p.end(), joined.begin(), joined.end());
  auto r = impl_->request(rtde::kSetupOutputs, p, timeout);
  if (!r.ok()) return r.status();
  const auto& reply = r.value();
  if (reply.empty()) return Status::error(ErrorCode::DeviceFault, "RTDE: empty output setup reply");
  const auto types = split_commas(std::string(reply.begin() + 1, reply.end()));
  if (types.size() != names.size())
    return Status::error(ErrorCode::DeviceFault, "RTDE: output setup returned " + std::to_string(types.size()) + " types for " +
                                                     std::to_string(names.size()) + " names (frequency " + std::to_string(frequency_hz) + " Hz refused?)");
  std::vector<rtde::FieldType> parsed;
  for (std::size_t i = 0; i < types.size(); ++i) {
    const auto t = rtde::parse_field_type(types[i]);
    if (!t) return Status::error(ErrorCode::DeviceFault, "RTDE: output '" + names[i] + "' is " + types[i]);
    parsed.push_back(*t);
  }
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->out_names = names;
  impl_->out_types = std::move(parsed);
  impl_->out_recipe_id = reply[0];
  return Status::success();
}

Result<int> RtdeClient::setup_inputs(const std::vector<std::string>& names, Seconds timeout) {
  if (!impl_) return Status::error(ErrorCode::Disconnected, "RTDE: not connected");
  const std::string joined = join_commas(names);
  auto r = impl_->request(rtde::kSetupInputs, std::vector<std::uint8_t>(joined.begin(), joined.end()), timeout);
  if (!r.ok()) return r.status();
  const auto& reply = r.value();
  if (reply.empty()) return Status::error(ErrorCode::DeviceFault, "RTDE: empty input setup reply");
  const auto types = split_commas(std::string(reply.begin() + 1, reply.end()));
  if (types.size() != names.size()) return Status::error(ErrorCode::DeviceFault, "RTDE: input setup reply does not match the names");
  std::vector<rtde::FieldType> parsed;
  for (std::size_t i = 0; i < types.size(); ++i) {
    const auto t = rtde::parse_field_type(types[i]);
    if (!t) return Status::error(ErrorCode::DeviceFault, "RTDE: input '" + names[i] + "' is " + types[i]);
    parsed.push_back(*t);
  }
  const int id = reply[0];
  if (id == 0) return Status::error(ErrorCode::DeviceFault, "RTDE: input recipe refused");
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->in_recipes[id] = std::move(parsed);
  return id;
}

Status RtdeClient::start(Seconds timeout) {
  if (!impl_) return Status::error(ErrorCode::Disconnected, "RTDE: not connected");
  auto r = impl_->request(rtde::kStart, {}, timeout);
  if (!r.ok()) return r.status();
  if (r.value().empty() || r.value()[0] != 1) return Status::error(ErrorCode::DeviceFault, "RTDE: start refused");
  return Status::success();
}

Status RtdeClient::send_inputs(int recipe_id, const std::vector<double>& values, Seconds timeout) {
  if (!impl_) return Status::error(ErrorCode::Disconnected, "RTDE: not connected");
  std::vector<rtde::FieldType> types;
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    if (!impl_->is_connected) return Status::error(ErrorCode::Disconnected, "RTDE: " + impl_->reason);
    const auto it = impl_->in_recipes.find(recipe_id);
    if (it == impl_->in_recipes.end()) return Status::error(ErrorCode::InvalidInput, "RTDE: unknown input recipe " + std::to_string(recipe_id));
    types = it->second;
  }
  if (types.size() != values.size()) return Status::error(ErrorCode::InvalidInput, "RTDE: input value count does not match the recipe");
  std::vector<std::uint8_t> p{static_cast<std::uint8_t>(recipe_id)};
  for (std::size_t i = 0; i < types.size(); ++i) {
    if (!std::isfinite(values[i])) return Status::error(ErrorCode::InvalidInput, "RTDE: input value " + std::to_string(i) + " is not finite");
    rtde::encode_element(types[i], values[i], p);
  }
  std::lock_guard<std::mutex> wl(impl_->write_mutex);
  return write_on_thread(impl_->t, impl_->socket, std::make_shared<std::vector<std::uint8_t>>(rtde::make_package(rtde::kDataPackage, p)),
                         timeout, "RTDE inputs");
}

int RtdeClient::output_index(const std::string& name) const {
  if (!impl_) return -1;
  std::lock_guard<std::mutex> lock(impl_->m);
  for (std::size_t i = 0; i < impl_->out_names.size(); ++i)
    if (impl_->out_names[i] == name) return static_cast<int>(i);
  return -1;
}

std::optional<RtdeSample> RtdeClient::latest() const {
  if (!impl_) return std::nullopt;
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->sample;
}

bool RtdeClient::wait_newer(std::uint64_t after_counter, Seconds timeout) const {
  if (!impl_) return false;
  std::unique_lock<std::mutex> lock(impl_->m);
  return impl_->cv.wait_for(lock, to_ns(timeout), [&] {
    return !impl_->is_connected || (impl_->sample && impl_->sample->counter > after_counter);
  }) && impl_->is_connected;
}

bool RtdeClient::connected() const {
  if (!impl_) return false;
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->is_connected;
}
std::string RtdeClient::disconnect_reason() const {
  if (!impl_) return "never connected";
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->reason;
}
std::string RtdeClient::last_text_message() const {
  if (!impl_) return {};
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->text_message;
}

void RtdeClient::close() {
  if (!impl_) return;
  impl_->lost("closed by the client");
  asio::post(impl_->t.io, [impl = impl_.get()] {
    boost::system::error_code ignored;
    impl->socket.close(ignored);
  });
  impl_->t.stop();
  impl_.reset();
}

// ---------------------------------------------------------------------------------------
// Script port
struct ScriptClient::Impl {
  IoThread t;
  tcp::socket socket{t.io};
  std::array<std::uint8_t, 4096> sink{};
  std::atomic<std::uint64_t> drained{0};
  std::atomic<bool> is_connected{false};
  void drain() {
    socket.async_read_some(asio::buffer(sink), [this](const boost::system::error_code& e, std::size_t n) {
      if (e) {
        is_connected = false;
        return;
      }
      drained += n;
      drain();
    });
  }
};

ScriptClient::ScriptClient() = default;
ScriptClient::~ScriptClient() { close(); }

Status ScriptClient::connect(const std::string& host, int port, Seconds timeout) {
  close();
  impl_ = std::make_shared<Impl>();
  Status s = connect_on_thread(impl_->t, impl_->socket, host, port, timeout);
  if (!s.ok()) return Status::error(s.code, "script port: " + s.message);
  impl_->is_connected = true;
  asio::post(impl_->t.io, [impl = impl_.get()] { impl->drain(); });
  return Status::success();
}

Status ScriptClient::send(const std::string& text, Seconds timeout) {
  if (!impl_ || !impl_->is_connected) return Status::error(ErrorCode::Disconnected, "script port: not connected");
  if (text.empty() || text.back() != '\n')
    return Status::error(ErrorCode::InvalidInput, "script port: URScript text must end with a newline");
  return write_on_thread(impl_->t, impl_->socket, std::make_shared<std::vector<std::uint8_t>>(text.begin(), text.end()), timeout,
                         "script port");
}

bool ScriptClient::connected() const { return impl_ && impl_->is_connected; }
std::uint64_t ScriptClient::bytes_drained() const { return impl_ ? impl_->drained.load() : 0; }

void ScriptClient::close() {
  if (!impl_) return;
  asio::post(impl_->t.io, [impl = impl_.get()] {
    boost::system::error_code ignored;
    impl->socket.close(ignored);
  });
  impl_->t.stop();
  impl_.reset();
}

}  // namespace pilegrasp::ur5
