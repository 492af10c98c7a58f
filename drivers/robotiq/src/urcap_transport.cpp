// URCap ASCII socket (63352): `SET VAR v ...` -> `ack` (with or without a newline), `GET VAR`
// -> `VAR n`, `?` during an e-stop. Replies may arrive in fragments: everything is buffered.
#include <pilegrasp/robotiq/robotiq.hpp>

#include <utility>  // before Asio: Boost 1.74 needs std::exchange under C++20
#include <boost/asio.hpp>

#include <chrono>
#include <map>

namespace pilegrasp::robotiq {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {
class UrcapTransport final : public Transport {
 public:
  explicit UrcapTransport(UrcapSettings s) : s_(std::move(s)) {}

  pilegrasp::Status write(const Command& c) override {
    pilegrasp::Status st = ensure_connected();
    if (!st.ok()) return st;
    const std::string line = urcap_set_line(c);
    if (!(st = send(line)).ok()) return st;
    return read_ack();
  }

  Result<Status> read() override {
    pilegrasp::Status st = ensure_connected();
    if (!st.ok()) return st;
    const std::string request = urcap_get_request();
    if (!(st = send(request)).ok()) return st;
    std::map<std::string, int> values;
    for (const char* v : kUrcapStatusVariables) {
      auto line = read_line();
      if (!line.ok()) return line.status();
      const std::string& l = line.value();
      if (l == "?") return pilegrasp::Status::error(ErrorCode::DeviceFault, "robotiq URCap: gripper answers '?' (robot emergency stop)");
      const auto sp = l.find(' ');
      if (sp == std::string::npos || l.substr(0, sp) != v)
        return pilegrasp::Status::error(ErrorCode::DeviceFault, std::string("robotiq URCap: expected '") + v + " n', got '" + l + "'");
      try {
        values[v] = std::stoi(l.substr(sp + 1));
      } catch (const std::exception&) {
        return pilegrasp::Status::error(ErrorCode::DeviceFault, "robotiq URCap: bad number in '" + l + "'");
      }
    }
    Status s;
    s.gACT = values["ACT"];
    s.gGTO = values["GTO"];
    s.gSTA = values["STA"];
    s.gOBJ = values["OBJ"];
    s.gFLT = values["FLT"];
    s.gPR = values["PRE"];
    s.gPO = values["POS"];
    return s;
  }

  pilegrasp::Status reconnect() override {
    close();
    return ensure_connected();
  }
  [[nodiscard]] std::string describe() const override { return s_.host + ":" + std::to_string(s_.port); }

 private:
  void close() {
    boost::system::error_code ig;
    socket_.close(ig);
    connected_ = false;
    buffer_.clear();
  }
  bool run(tcp::socket& sock) {
    io_.restart();
    io_.run_for(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s_.timeout_s)));
    if (!io_.stopped()) {
      boost::system::error_code ig;
      sock.close(ig);
      io_.run();
      connected_ = false;
      return false;
    }
    return true;
  }
  pilegrasp::Status ensure_connected() {
    if (connected_) return pilegrasp::Status::success();
    boost::system::error_code ec;
    const auto addr = asio::ip::make_address(s_.host, ec);
    if (ec) return pilegrasp::Status::error(ErrorCode::InvalidInput, "robotiq URCap: bad host address '" + s_.host + "'");
    boost::system::error_code result = asio::error::would_block;
    socket_.async_connect(tcp::endpoint(addr, static_cast<unsigned short>(s_.port)), [&](const boost::system::error_code& e) { result = e; });
    if (!run(socket_)) return pilegrasp::Status::error(ErrorCode::Timeout, "robotiq URCap: connect to " + describe() + " timed out");
    if (result) return pilegrasp::Status::error(ErrorCode::Disconnected, "robotiq URCap: connect to " + describe() + ": " + result.message());
    socket_.set_option(tcp::no_delay(true));
    connected_ = true;
    buffer_.clear();
    return pilegrasp::Status::success();
  }
  pilegrasp::Status send(const std::string& text) {
    boost::system::error_code result = asio::error::would_block;
    asio::async_write(socket_, asio::buffer(text), [&](const boost::system::error_code& e, std::size_t) { result = e; });
    if (!run(socket_)) return pilegrasp::Status::error(ErrorCode::Timeout, "robotiq URCap: write timed out");
    if (result) {
      connected_ = false;
      return pilegrasp::Status::error(ErrorCode::Disconnected, "robotiq URCap: write failed: " + result.message());
    }
    return pilegrasp::Status::success();
  }
  /// Appends whatever arrives next to the buffer.
  pilegrasp::Status receive_more(const char* waiting_for) {
    std::array<char, 512> chunk{};
    boost::system::error_code result = asio::error::would_block;
    std::size_t got = 0;
    socket_.async_read_some(asio::buffer(chunk), [&](const boost::system::error_code& e, std::size_t n) { result = e; got = n; });
    if (!run(socket_))
      return pilegrasp::Status::error(ErrorCode::Timeout, std::string("robotiq URCap: no ") + waiting_for + " within " + std::to_string(s_.timeout_s) + " s");
    if (result) {
      connected_ = false;
      return pilegrasp::Status::error(ErrorCode::Disconnected, std::string("robotiq URCap: connection lost waiting for ") + waiting_for);
    }
    buffer_.append(chunk.data(), got);
    return pilegrasp::Status::success();
  }
  void strip_leading_newlines() {
    const auto p = buffer_.find_first_not_of("\r\n");
    buffer_.erase(0, p == std::string::npos ? buffer_.size() : p);
  }
  pilegrasp::Status read_ack() {
    while (true) {
      strip_leading_newlines();  // a previous `ack\n` leaves its newline here
      if (buffer_.size() >= 3 || (!buffer_.empty() && buffer_[0] == '?')) break;
      pilegrasp::Status s = receive_more("ack");
      if (!s.ok()) return s;
    }
    if (buffer_[0] == '?') {
      buffer_.erase(0, 1);
      return pilegrasp::Status::error(ErrorCode::DeviceFault, "robotiq URCap: gripper answers '?' (robot emergency stop)");
    }
    if (buffer_.compare(0, 3, "ack") != 0)
      return pilegrasp::Status::error(ErrorCode::DeviceFault, "robotiq URCap: expected 'ack', got '" + buffer_.substr(0, 16) + "'");
    buffer_.erase(0, 3);
    return pilegrasp::Status::success();
  }
  Result<std::string> read_line() {
    while (true) {
      strip_leading_newlines();
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        return line;
      }
      pilegrasp::Status s = receive_more("reply line");
      if (!s.ok()) return s;
    }
  }

  UrcapSettings s_;
  asio::io_context io_;
  tcp::socket socket_{io_};
  bool connected_ = false;
  std::string buffer_;
};
}  // namespace

std::unique_ptr<Transport> make_urcap_transport(const UrcapSettings& s) { return std::make_unique<UrcapTransport>(s); }

}  // namespace pilegrasp::robotiq
