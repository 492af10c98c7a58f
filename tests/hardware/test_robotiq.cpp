// Robotiq 2F-85 driver against the pty RTU emulator and the URCap socket emulator; the
// emulator itself against the manual's byte fixtures.
#include <catch2/catch.hpp>

#include "emulators/robotiq_emulator.hpp"

#include <pilegrasp/robotiq/gripper_plugin.hpp>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <thread>

using namespace pilegrasp;
using namespace pilegrasp::robotiq;
using pilegrasp::test::GripperModel;
using pilegrasp::test::GripperModelOptions;
using pilegrasp::test::RobotiqRtuEmulator;
using pilegrasp::test::RobotiqUrcapEmulator;
using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

GripperModelOptions fast_model() {
  GripperModelOptions o;
  o.activation_time_s = 0.3;  // the real gripper takes seconds; the sequence is the same
  return o;
}

Timing test_timing() {
  Timing t;
  t.activation_timeout_s = 2.0;
  t.move_timeout_s = 3.0;
  t.poll_interval_s = 0.005;
  return t;
}

std::unique_ptr<Gripper2F85> rtu_client(const RobotiqRtuEmulator& emu, double timeout = 0.2, int retries = 1) {
  RtuSettings s;
  s.device = emu.device();
  s.response_timeout_s = timeout;
  s.retries = retries;
  return std::make_unique<Gripper2F85>(make_rtu_transport(s), Calibration{}, test_timing());
}

/// A raw client on the pty slave, to replay the manual's frames byte for byte.
struct RawPort {
  int fd;
  explicit RawPort(const std::string& dev) : fd(::open(dev.c_str(), O_RDWR | O_NOCTTY)) {
    termios t{};
    ::tcgetattr(fd, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(fd, TCSANOW, &t);
  }
  ~RawPort() { ::close(fd); }
  Bytes transact(const Bytes& request, double wait_s = 0.15) {
    (void)!::write(fd, request.data(), request.size());
    Bytes reply;
    const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait_s));
    while (Clock::now() < end) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 10) > 0) {
        std::uint8_t b[64];
        const ssize_t n = ::read(fd, b, sizeof(b));
        if (n > 0) reply.insert(reply.end(), b, b + n);
      }
    }
    return reply;
  }
};
}  // namespace

TEST_CASE("register encoding and CRC match the manual's frames", "[robotiq]") {
  Command close;
  close.activate = close.go_to = true;
  close.position = 0xFF;
  close.speed = 0xFF;
  close.force = 0xFF;
  CHECK(to_registers(encode_command(close)) == std::array<std::uint16_t, 3>{0x0900, 0x00FF, 0xFFFF});
  const Bytes frames[] = {
      {0x09, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x06, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x73, 0x30},
      {0x09, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x06, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x72, 0xE1},
      {0x09, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x01, 0x30},
      {0x09, 0x04, 0x07, 0xD0, 0x00, 0x01, 0x30, 0x0F},
      {0x09, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x06, 0x09, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0x42, 0x29},
      {0x09, 0x04, 0x06, 0xB9, 0x00, 0x00, 0xFF, 0xBD, 0x00, 0x5C, 0x9A},
      {0x09, 0x03, 0x07, 0xD0, 0x00, 0x03, 0x04, 0x0E},
  };
  for (const auto& f : frames) {
    const auto c = crc16(f.data(), f.size() - 2);
    CHECK(f[f.size() - 2] == (c & 0xFF));
    CHECK(f[f.size() - 1] == (c >> 8));
  }
  const auto grasp = decode_status({0xB9, 0x00, 0x00, 0xFF, 0xBD, 0x00});
  CHECK(grasp.gACT == 1);
  CHECK(grasp.gGTO == 1);
  CHECK(grasp.gSTA == 3);
  CHECK(grasp.gOBJ == 2);
  CHECK(grasp.gPO == 189);
  CHECK(fault_text(0x0E) == "0x0E overcurrent triggered");
  Calibration cal;
  CHECK(cal.to_mm(0) == Approx(85.0));
  CHECK(cal.to_mm(255) == Approx(0.0));
  CHECK(cal.to_position(85.0 / 2) == 128);  // 127.5 rounds up
  Calibration measured{13, 227, 85.0};
  CHECK(measured.to_mm(13) == Approx(85.0));
  CHECK(measured.to_position(0.0) == 227);
}

TEST_CASE("RTU emulator answers the manual's fixtures byte for byte", "[robotiq][emulator]") {
  RobotiqRtuEmulator emu(fast_model());
  RawPort port(emu.device());
  const Bytes fc16_reply = {0x09, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x01, 0x30};
  CHECK(port.transact({0x09, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x06, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x73, 0x30}) == fc16_reply);
  CHECK(port.transact({0x09, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x06, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x72, 0xE1}) == fc16_reply);
  const Bytes poll = {0x09, 0x04, 0x07, 0xD0, 0x00, 0x01, 0x30, 0x0F};
  CHECK(port.transact(poll) == Bytes{0x09, 0x04, 0x02, 0x11, 0x00, 0x54, 0xA1});  // activating
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  CHECK(port.transact(poll) == Bytes{0x09, 0x04, 0x02, 0x31, 0x00, 0x4D, 0x61});  // active
  const Bytes read3 = {0x09, 0x04, 0x07, 0xD0, 0x00, 0x03, 0xB1, 0xCE};
  emu.with_model([](GripperModel& m) { m.force_state(1, 1, 3, 2, 0xFF, 0xBD, 0x00); });
  CHECK(port.transact(read3) == Bytes{0x09, 0x04, 0x06, 0xB9, 0x00, 0x00, 0xFF, 0xBD, 0x00, 0x5C, 0x9A});
  emu.with_model([](GripperModel& m) { m.force_state(1, 1, 3, 3, 0x00, 0x0D, 0x00); });
  CHECK(port.transact(read3) == Bytes{0x09, 0x04, 0x06, 0xF9, 0x00, 0x00, 0x00, 0x0D, 0x00, 0x17, 0xAA});
  emu.with_model([](GripperModel& m) { m.force_state(1, 1, 3, 0, 0x00, 0xBB, 0x10); });
  CHECK(port.transact(read3) == Bytes{0x09, 0x04, 0x06, 0x39, 0x00, 0x00, 0x00, 0xBB, 0x10, 0x71, 0x06});
  // FC03 returns the same data under function code 3.
  const Bytes fc03 = port.transact({0x09, 0x03, 0x07, 0xD0, 0x00, 0x03, 0x04, 0x0E});
  REQUIRE(fc03.size() == 11);
  CHECK(fc03[1] == 0x03);
  CHECK(Bytes(fc03.begin() + 3, fc03.end() - 2) == Bytes{0x39, 0x00, 0x00, 0x00, 0xBB, 0x10});
  const int frames = emu.frames_received();
  Bytes other = {0x0A, 0x04, 0x07, 0xD0, 0x00, 0x01};
  const auto other_crc = crc16(other.data(), other.size());
  other.push_back(std::uint8_t(other_crc & 0xFF));
  other.push_back(std::uint8_t(other_crc >> 8));
  CHECK(port.transact(other).empty());  // another slave id (valid CRC): silence
  CHECK(port.transact({0x09, 0x04, 0x07, 0xD0, 0x00, 0x01, 0x30, 0x0E}).empty());  // bad CRC: dropped
  CHECK(emu.bad_crc_frames() == 1);
  CHECK(emu.frames_received() == frames);
}

TEST_CASE("gripper model: move before activation faults, gPR echoes one cycle late", "[robotiq][emulator]") {
  GripperModel m(fast_model());
  m.write({0x08, 0, 0, 0xFF, 0xFF, 0xFF});  // rGTO without rACT
  CHECK((m.read()[2] & 0x0F) == 7);
  m.write({0x01, 0, 0, 0, 0, 0});
  m.advance(0.5);
  m.write({0x09, 0, 0, 0x80, 0xFF, 0xFF});
  CHECK(m.read()[3] == 0x00);  // still the old gPR
  CHECK(m.read()[3] == 0x80);
}

TEST_CASE("robotiq_2f85 activates, grips an object and opens to an inexact endpoint", "[robotiq]") {
  RobotiqRtuEmulator emu(fast_model());
  emu.with_model([](GripperModel& m) { m.set_object_at(150); });
  Robotiq2F85Rtu plugin;
  plugin.attach(rtu_client(emu), false);
  pilegrasp::Gripper& g = plugin;
  CHECK(g.move(0.0, 0.1, 50).code == ErrorCode::NotReady);  // not activated, auto_activate off
  const auto t0 = Clock::now();
  REQUIRE(g.activate().ok());
  CHECK(since(t0) >= 0.3 * 0.9);
  CHECK(since(t0) < 2 * 0.3 + 0.2);
  REQUIRE(g.move(0.0, 0.15, 100).ok());  // close onto the object at count 150
  auto st = g.status();
  REQUIRE(st.ok());
  CHECK(st->object_detected);
  CHECK(st->width_m == Approx(Calibration{}.to_mm(150) / 1000).margin(1e-9));
  int pos = 0;
  emu.with_model([&](GripperModel& m) { pos = m.position(); m.set_object_at(std::nullopt); });
  CHECK(pos == 150);
  REQUIRE(g.move(0.085, 0.15, 100).ok());  // open: stops at 3, not 0 (gOBJ 3)
  st = g.status();
  REQUIRE(st.ok());
  CHECK_FALSE(st->object_detected);
  CHECK(st->width_m == Approx(Calibration{}.to_mm(3) / 1000).margin(1e-9));
  REQUIRE(g.move(0.0, 0.15, 100).ok());  // close with no object: stops at 227
  emu.with_model([&](GripperModel& m) { pos = m.position(); });
  CHECK(pos == 227);
  CHECK_FALSE(g.status()->object_detected);
}

TEST_CASE("robotiq_2f85 overcurrent fault 0x0E is reported and cleared only by reactivation", "[robotiq][fault]") {
  RobotiqRtuEmulator emu(fast_model());
  auto client = rtu_client(emu);
  REQUIRE(client->activate().ok());
  std::thread injector([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    emu.with_model([](GripperModel& m) { m.inject_fault(0x0E); });
  });
  const auto t0 = Clock::now();
  const pilegrasp::Status s = client->move_mm(0, 20, 100);  // slow close: ~1.3 s
  injector.join();
  CHECK(s.code == ErrorCode::DeviceFault);
  CHECK_THAT(s.message, Catch::Contains("0x0E"));
  CHECK(since(t0) < 0.1 + 2 * 0.05);  // one poll (5 ms) + one transaction, with margin
  CHECK(client->move_mm(85, 150, 100).code == ErrorCode::DeviceFault);  // stays faulted
  REQUIRE(client->activate().ok());                                      // rising edge of rACT
  CHECK(client->last_status().gFLT == 0);
  CHECK(client->move_mm(85, 150, 100).ok());
}

TEST_CASE("robotiq_2f85 no reply times out within response timeout x attempts", "[robotiq][fault]") {
  RobotiqRtuEmulator emu(fast_model());
  auto client = rtu_client(emu, 0.2, 1);
  emu.set_no_reply(true);
  const auto t0 = Clock::now();
  auto r = client->status();
  const double t = since(t0);
  REQUIRE_FALSE(r.ok());
  CHECK(r.status().code == ErrorCode::Timeout);
  CHECK(t >= 2 * 0.2 * 0.9);
  CHECK(t < 2 * (2 * 0.2));  // two attempts of 0.2 s, 2x margin
  emu.set_no_reply(false);
  CHECK(client->status().ok());  // recovers without reconnecting
}

TEST_CASE("robotiq_2f85 accepts a reply close to the timeout", "[robotiq][fault]") {
  RobotiqRtuEmulator emu(fast_model());
  auto client = rtu_client(emu, 0.5, 0);
  emu.set_reply_delay(0.4);  // 100 ms inside the 0.5 s response timeout
  const auto t0 = Clock::now();
  auto r = client->status();
  REQUIRE(r.ok());
  CHECK(since(t0) >= 0.4);
  CHECK(since(t0) < 2 * 0.5);
}

TEST_CASE("robotiq_2f85 reports a closed line within a bounded time", "[robotiq][fault]") {
  RobotiqRtuEmulator emu(fast_model());
  auto client = rtu_client(emu, 0.2, 1);
  REQUIRE(client->status().ok());
  emu.close_line();
  const auto t0 = Clock::now();
  auto r = client->status();
  REQUIRE_FALSE(r.ok());
  CHECK((r.status().code == ErrorCode::Disconnected || r.status().code == ErrorCode::Timeout));
  CHECK(since(t0) < 2 * (2 * 0.2));
  INFO(r.status().message);
  auto again = client->status();  // the next call reopens the port, which is gone: still bounded
  CHECK_FALSE(again.ok());
  CHECK(since(t0) < 2 * (4 * 0.2));
}

TEST_CASE("robotiq_2f85_urcap works over fragmented replies and both ack forms", "[robotiq][urcap]") {
  RobotiqUrcapEmulator emu(fast_model(), 7);
  emu.with_model([](GripperModel& m) { m.set_object_at(120); });
  UrcapSettings u;
  u.port = emu.port();
  u.timeout_s = 0.5;
  Robotiq2F85Urcap plugin;
  plugin.attach(std::make_unique<Gripper2F85>(make_urcap_transport(u), Calibration{}, test_timing()), true);
  pilegrasp::Gripper& g = plugin;
  REQUIRE(g.move(0.0, 0.15, 60).ok());  // auto-activates first
  auto st = g.status();
  REQUIRE(st.ok());
  CHECK(st->activated);
  CHECK(st->object_detected);
  CHECK(st->width_m == Approx(Calibration{}.to_mm(120) / 1000).margin(1e-9));
  for (int i = 0; i < 6; ++i) REQUIRE(g.move(i % 2 ? 0.0 : 0.085, 0.15, 60).ok());
  CHECK(emu.acks_with_newline() > 0);
  CHECK(emu.acks_without_newline() > 0);
  emu.set_emergency_stop(true);
  auto estop = g.status();
  REQUIRE_FALSE(estop.ok());
  CHECK(estop.status().code == ErrorCode::DeviceFault);
  CHECK_THAT(estop.status().message, Catch::Contains("'?'"));
}

TEST_CASE("robotiq_2f85_urcap reports a missing server within the timeout", "[robotiq][urcap][fault]") {
  UrcapSettings u;
  u.port = 1;
  u.timeout_s = 0.3;
  Gripper2F85 g(make_urcap_transport(u), Calibration{}, test_timing());
  const auto t0 = Clock::now();
  auto r = g.status();
  REQUIRE_FALSE(r.ok());
  CHECK(since(t0) < 2 * 0.3);
}
