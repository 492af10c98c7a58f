#pragma once
// Robotiq 2F-85 emulators for tests (hardware-protocols.md §4.2): one gripper model served
// either as Modbus RTU on a pty pair (FC03/04/16/23, CRC, other slave ids ignored, bad CRC
// dropped) or as the URCap ASCII socket (ack with and without newline, fragmented replies).
#include <array>
#include <functional>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp::test {

struct GripperModelOptions {
  double activation_time_s = 1.0;   ///< gSTA 1 for this long after a rising rACT
  int open_limit = 3;               ///< where opening stops with no obstacle (inexact endpoint)
  int closed_limit = 227;           ///< where closing stops with no object
};

/// The register-level behaviour. Not thread-safe by itself (the emulators lock around it).
class GripperModel {
 public:
  explicit GripperModel(GripperModelOptions o = {});
  void write(const std::array<std::uint8_t, 6>& command);  ///< robot -> gripper bytes
  /// Status bytes; also the "cycle" that lets gPR echo a write (one read later).
  std::array<std::uint8_t, 6> read();
  void advance(double dt_s);
  void set_object_at(std::optional<int> position) { object_at_ = position; }   ///< closing stops here
  void set_obstacle_at(std::optional<int> position) { obstacle_at_ = position; } ///< opening stops here
  void inject_fault(int gFLT);
  /// Force the status (for the manual's fixtures).
  void force_state(int gACT, int gGTO, int gSTA, int gOBJ, int gPR, int gPO, int gCU);
  [[nodiscard]] int position() const { return static_cast<int>(gPO_); }
  [[nodiscard]] int requested() const { return rPR_; }
  [[nodiscard]] int writes() const { return writes_; }
 private:
  GripperModelOptions o_;
  int rACT_ = 0, rGTO_ = 0, rPR_ = 0, rSP_ = 0, rFR_ = 0;
  int gACT_ = 0, gGTO_ = 0, gSTA_ = 0, gOBJ_ = 0, gFLT_ = 0, gPR_ = 0, gCU_ = 0;
  double gPO_ = 0;
  std::optional<int> pending_gPR_;
  double activation_left_ = 0;
  bool moving_ = false;
  std::optional<int> object_at_, obstacle_at_;
  int writes_ = 0;
};

class RobotiqRtuEmulator {
 public:
  explicit RobotiqRtuEmulator(GripperModelOptions o = {}, int slave = 9);
  ~RobotiqRtuEmulator();
  [[nodiscard]] std::string device() const;  ///< the pty slave path the driver opens
  void with_model(const std::function<void(GripperModel&)>& f);
  void set_no_reply(bool on);
  void set_reply_delay(double seconds);
  void close_line();                         ///< closes the pty master (cable pulled)
  [[nodiscard]] int frames_received() const; ///< valid frames for our slave id
  [[nodiscard]] int bad_crc_frames() const;
  [[nodiscard]] std::vector<std::vector<std::uint8_t>> replies() const;  ///< every reply sent
 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class RobotiqUrcapEmulator {
 public:
  explicit RobotiqUrcapEmulator(GripperModelOptions o = {}, std::uint64_t seed = 1);
  ~RobotiqUrcapEmulator();
  [[nodiscard]] int port() const;
  void with_model(const std::function<void(GripperModel&)>& f);
  void set_emergency_stop(bool on);   ///< GET replies become `?`
  [[nodiscard]] int acks_with_newline() const;
  [[nodiscard]] int acks_without_newline() const;
 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pilegrasp::test
