#include <pilegrasp/robotiq/robotiq.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

namespace pilegrasp::robotiq {

using Clock = std::chrono::steady_clock;
using PStatus = pilegrasp::Status;

std::array<std::uint8_t, 6> encode_command(const Command& c) {
  const std::uint8_t action = static_cast<std::uint8_t>((c.activate ? 1 : 0) | (c.go_to ? 1 << 3 : 0) |
                                                        (c.auto_release ? 1 << 4 : 0) | (c.auto_release_direction ? 1 << 5 : 0));
  return {action, 0, 0, c.position, c.speed, c.force};
}

Status decode_status(const std::array<std::uint8_t, 6>& b) {
  Status s;
  s.gACT = b[0] & 1;
  s.gGTO = (b[0] >> 3) & 1;
  s.gSTA = (b[0] >> 4) & 3;
  s.gOBJ = (b[0] >> 6) & 3;
  s.gFLT = b[2] & 0x0F;
  s.kFLT = (b[2] >> 4) & 0x0F;
  s.gPR = b[3];
  s.gPO = b[4];
  s.gCU = b[5];
  return s;
}

std::array<std::uint16_t, 3> to_registers(const std::array<std::uint8_t, 6>& b) {
  return {static_cast<std::uint16_t>(b[0] << 8 | b[1]), static_cast<std::uint16_t>(b[2] << 8 | b[3]),
          static_cast<std::uint16_t>(b[4] << 8 | b[5])};
}
std::array<std::uint8_t, 6> from_registers(const std::array<std::uint16_t, 3>& r) {
  return {static_cast<std::uint8_t>(r[0] >> 8), static_cast<std::uint8_t>(r[0]), static_cast<std::uint8_t>(r[1] >> 8),
          static_cast<std::uint8_t>(r[1]), static_cast<std::uint8_t>(r[2] >> 8), static_cast<std::uint8_t>(r[2])};
}

std::uint16_t crc16(const std::uint8_t* data, std::size_t n) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001) : static_cast<std::uint16_t>(crc >> 1);
  }
  return crc;
}

std::string fault_text(int f) {
  const char* t = "unknown fault";
  switch (f) {
    case 0x00: t = "no fault"; break;
    case 0x05: t = "action delayed, activation must complete first"; break;
    case 0x07: t = "activation bit must be set before any action"; break;
    case 0x08: t = "maximum operating temperature exceeded"; break;
    case 0x09: t = "no communication for at least 1 s"; break;
    case 0x0A: t = "under minimum operating voltage"; break;
    case 0x0B: t = "automatic release in progress"; break;
    case 0x0C: t = "internal fault"; break;
    case 0x0D: t = "activation fault"; break;
    case 0x0E: t = "overcurrent triggered"; break;
    case 0x0F: t = "automatic release completed"; break;
    default: break;
  }
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%02X ", f);
  return buf + std::string(t);
}

std::vector<std::uint8_t> rtu_write_request(int slave, const Command& c) {
  const auto b = encode_command(c);
  std::vector<std::uint8_t> f;
  f.reserve(15);
  for (std::uint8_t x : {static_cast<std::uint8_t>(slave), std::uint8_t{0x10}, std::uint8_t{0x03}, std::uint8_t{0xE8}, std::uint8_t{0x00},
                         std::uint8_t{0x03}, std::uint8_t{0x06}})
    f.push_back(x);
  for (std::uint8_t x : b) f.push_back(x);  // (vector::insert trips GCC 12's false -Warray-bounds)
  const std::uint16_t crc = crc16(f.data(), f.size());
  f.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  f.push_back(static_cast<std::uint8_t>(crc >> 8));
  return f;
}

std::vector<std::uint8_t> rtu_read_request(int slave, bool holding) {
  std::vector<std::uint8_t> f = {static_cast<std::uint8_t>(slave), static_cast<std::uint8_t>(holding ? 0x03 : 0x04), 0x07, 0xD0, 0x00, 0x03};
  const std::uint16_t crc = crc16(f.data(), f.size());
  f.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  f.push_back(static_cast<std::uint8_t>(crc >> 8));
  return f;
}

std::string hex_bytes(const std::vector<std::uint8_t>& bytes) {
  std::string out;
  char b[4];
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::snprintf(b, sizeof(b), "%02X", bytes[i]);
    if (i) out += ' ';
    out += b;
  }
  return out;
}

const char* const kUrcapStatusVariables[7] = {"ACT", "GTO", "STA", "OBJ", "FLT", "PRE", "POS"};

std::string urcap_set_line(const Command& c) {
  return "SET ACT " + std::to_string(c.activate) + " GTO " + std::to_string(c.go_to) + " ATR " + std::to_string(c.auto_release) +
         " ARD " + std::to_string(c.auto_release_direction) + " POS " + std::to_string(c.position) + " SPE " +
         std::to_string(c.speed) + " FOR " + std::to_string(c.force) + "\n";
}

std::string urcap_get_request() {
  std::string request;
  for (const char* v : kUrcapStatusVariables) request += std::string("GET ") + v + "\n";  // pipelined: one reply per line
  return request;
}

double Calibration::to_mm(int position) const {
  const double span = closed_position - open_position;
  if (span == 0) return 0.0;
  return stroke_mm * (1.0 - (position - open_position) / span);
}
std::uint8_t Calibration::to_position(double mm) const {
  const double m = std::clamp(mm, 0.0, stroke_mm);
  const double p = open_position + (1.0 - m / stroke_mm) * (closed_position - open_position);
  return static_cast<std::uint8_t>(std::clamp(std::lround(p), 0L, 255L));
}
std::uint8_t speed_byte(double mm_per_s) {
  return static_cast<std::uint8_t>(std::clamp(std::lround((mm_per_s - 20.0) / 130.0 * 255.0), 0L, 255L));
}
std::uint8_t force_byte(double newton) {
  return static_cast<std::uint8_t>(std::clamp(std::lround((newton - 20.0) / 215.0 * 255.0), 0L, 255L));
}

Gripper2F85::Gripper2F85(std::unique_ptr<Transport> transport, Calibration calibration, Timing timing)
    : transport_(std::move(transport)), calibration_(calibration), timing_(timing) {}

Result<Status> Gripper2F85::read_checked() {
  if (reconnect_needed_) {
    PStatus s = transport_->reconnect();
    if (!s.ok()) return s;
    reconnect_needed_ = false;
  }
  auto r = transport_->read();
  if (!r.ok()) {
    if (r.status().code == ErrorCode::Disconnected) reconnect_needed_ = true;
    return r;
  }
  last_ = r.value();
  return r;
}

Result<Status> Gripper2F85::status() { return read_checked(); }

namespace {
std::string secs(double s) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.3g s", s);
  return b;
}
}  // namespace

PStatus Gripper2F85::activate() {
  if (reconnect_needed_) {
    PStatus s = transport_->reconnect();
    if (!s.ok()) return s;
    reconnect_needed_ = false;
  }
  const auto poll = std::chrono::duration<double>(timing_.poll_interval_s);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timing_.activation_timeout_s));
  // Reset first: a rising edge of rACT is what activates and clears major faults.
  PStatus s = transport_->write(Command{});
  if (!s.ok()) {
    if (s.code == ErrorCode::Disconnected) reconnect_needed_ = true;
    return s;
  }
  while (true) {
    auto r = read_checked();
    if (!r.ok()) return r.status();
    if (r->gACT == 0 && r->gSTA == 0) break;
    if (Clock::now() >= deadline) return PStatus::error(ErrorCode::Timeout, "robotiq: reset not acknowledged within " + secs(timing_.activation_timeout_s));
    std::this_thread::sleep_for(poll);
  }
  Command act;
  act.activate = true;
  if (!(s = transport_->write(act)).ok()) return s;
  while (true) {
    auto r = read_checked();
    if (!r.ok()) return r.status();
    if (r->gSTA == 3) return PStatus::success();
    if (r->gFLT >= 0x0A) return PStatus::error(ErrorCode::DeviceFault, "robotiq: activation failed: gFLT " + fault_text(r->gFLT));
    if (Clock::now() >= deadline)
      return PStatus::error(ErrorCode::Timeout, "robotiq: activation (gSTA 3) not reached within " + secs(timing_.activation_timeout_s) +
                                                    " (gSTA " + std::to_string(r->gSTA) + ")");
    std::this_thread::sleep_for(poll);
  }
}

PStatus Gripper2F85::move_mm(double width_mm, double speed_mm_s, double force_n) {
  if (!std::isfinite(width_mm) || !std::isfinite(speed_mm_s) || !std::isfinite(force_n))
    return PStatus::error(ErrorCode::InvalidInput, "robotiq: move arguments must be finite");
  auto before = read_checked();
  if (!before.ok()) return before.status();
  if (before->gFLT >= 0x0A)
    return PStatus::error(ErrorCode::DeviceFault, "robotiq: gFLT " + fault_text(before->gFLT) + "; activate() to clear");
  if (!before->active()) return PStatus::error(ErrorCode::NotReady, "robotiq: not activated (gSTA " + std::to_string(before->gSTA) + ")");
  Command c;
  c.activate = true;
  c.go_to = true;
  c.position = calibration_.to_position(width_mm);
  c.speed = speed_byte(speed_mm_s);
  c.force = force_byte(force_n);
  PStatus s = transport_->write(c);
  if (!s.ok()) {
    if (s.code == ErrorCode::Disconnected) reconnect_needed_ = true;
    return s;
  }
  const auto poll = std::chrono::duration<double>(timing_.poll_interval_s);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timing_.move_timeout_s));
  bool echoed = false;  // gPR lags the write: gOBJ before the echo is from the previous move
  while (true) {
    auto r = read_checked();
    if (!r.ok()) return r.status();
    if (r->gFLT != 0 && r->gFLT != 0x0B)
      return PStatus::error(ErrorCode::DeviceFault, "robotiq: gFLT " + fault_text(r->gFLT) +
                                                        (r->gFLT >= 0x0A ? "; activate() (rACT 0->1) to clear" : ""));
    if (!echoed) echoed = r->gPR == c.position;
    if (echoed && r->gOBJ != 0) return PStatus::success();  // 1/2: object; 3: reached (inexact endpoint is fine)
    if (Clock::now() >= deadline)
      return PStatus::error(ErrorCode::Timeout, std::string("robotiq: move not finished within ") + secs(timing_.move_timeout_s) +
                                                    (echoed ? "" : " (position request never echoed)"));
    std::this_thread::sleep_for(poll);
  }
}

}  // namespace pilegrasp::robotiq
