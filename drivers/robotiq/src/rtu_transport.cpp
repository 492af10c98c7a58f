// Modbus RTU transport (libmodbus 3.1.6). No modbus_rtu_set_serial_mode: the RS-485 ioctl
// fails on a pty and USB adapters switch direction themselves.
#include <pilegrasp/robotiq/robotiq.hpp>

#include <modbus/modbus.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace pilegrasp::robotiq {

namespace {
constexpr int kCommandAddress = 0x03E8;
constexpr int kStatusAddress = 0x07D0;

class RtuTransport final : public Transport {
 public:
  explicit RtuTransport(RtuSettings s) : s_(std::move(s)) { open(); }
  ~RtuTransport() override { close(); }

  pilegrasp::Status write(const Command& c) override {
    const auto regs = to_registers(encode_command(c));
    return attempt("write command", [&] { return modbus_write_registers(ctx_, kCommandAddress, 3, regs.data()) == 3; });
  }

  Result<Status> read() override {
    std::array<std::uint16_t, 3> regs{};
    pilegrasp::Status st = attempt("read status", [&] {
      return (s_.read_holding ? modbus_read_registers(ctx_, kStatusAddress, 3, regs.data())
                              : modbus_read_input_registers(ctx_, kStatusAddress, 3, regs.data())) == 3;
    });
    if (!st.ok()) return st;
    return decode_status(from_registers(regs));
  }

  pilegrasp::Status reconnect() override {
    close();
    return open();
  }
  [[nodiscard]] std::string describe() const override { return s_.device + " slave " + std::to_string(s_.slave); }

 private:
  pilegrasp::Status open() {
    ctx_ = modbus_new_rtu(s_.device.c_str(), s_.baud, 'N', 8, 1);
    if (!ctx_) return open_error_ = pilegrasp::Status::error(ErrorCode::InvalidInput, "robotiq: bad serial settings for " + s_.device);
    modbus_set_slave(ctx_, s_.slave);
    const double t = s_.response_timeout_s;
    const auto sec = static_cast<std::uint32_t>(t);
    const auto usec = static_cast<std::uint32_t>(std::lround((t - sec) * 1e6));
    modbus_set_response_timeout(ctx_, sec, usec);
    if (modbus_connect(ctx_) == -1) {
      open_error_ = pilegrasp::Status::error(ErrorCode::Disconnected, "robotiq: cannot open " + s_.device + ": " + modbus_strerror(errno));
      modbus_free(ctx_);
      ctx_ = nullptr;
      return open_error_;
    }
    open_error_ = pilegrasp::Status::success();
    return open_error_;
  }
  void close() {
    if (!ctx_) return;
    modbus_close(ctx_);
    modbus_free(ctx_);
    ctx_ = nullptr;
  }
  template <class F>
  pilegrasp::Status attempt(const char* what, F op) {
    if (!ctx_) return open_error_.ok() ? pilegrasp::Status::error(ErrorCode::Disconnected, "robotiq: port closed") : open_error_;
    for (int i = 0; i <= s_.retries; ++i) {
      errno = 0;
      if (op()) return pilegrasp::Status::success();
      const int e = errno;
      if (e == ETIMEDOUT || e == EMBBADCRC || e == EMBBADDATA || e == EMBBADSLAVE) {
        modbus_flush(ctx_);
        if (i < s_.retries) continue;
        return pilegrasp::Status::error(ErrorCode::Timeout, std::string("robotiq: ") + what + ": no valid reply within " +
                                                                std::to_string(s_.response_timeout_s) + " s (x" +
                                                                std::to_string(s_.retries + 1) + "): " + modbus_strerror(e));
      }
      return pilegrasp::Status::error(ErrorCode::Disconnected, std::string("robotiq: ") + what + ": line lost: " + modbus_strerror(e));
    }
    return pilegrasp::Status::error(ErrorCode::Internal, "robotiq: unreachable");
  }
  RtuSettings s_;
  modbus_t* ctx_ = nullptr;
  pilegrasp::Status open_error_;
};
}  // namespace

std::unique_ptr<Transport> make_rtu_transport(const RtuSettings& s) { return std::make_unique<RtuTransport>(s); }

}  // namespace pilegrasp::robotiq
