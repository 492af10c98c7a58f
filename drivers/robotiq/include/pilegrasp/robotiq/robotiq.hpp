#pragma once
// Robotiq 2F-85 client: register encoding (manual §4.4), the activation and move sequences,
// position <-> millimetre calibration, and two transports: Modbus RTU (libmodbus, 115200 8N1,
// slave 9) and the URCap ASCII socket (63352). libmodbus and Asio stay in the .cpp files.
#include <pilegrasp/status.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <vector>
#include <memory>
#include <string>

namespace pilegrasp::robotiq {

/// Robot -> gripper, written at 0x03E8 (bytes 0..5).
struct Command {
  bool activate = false;   ///< rACT
  bool go_to = false;      ///< rGTO
  bool auto_release = false;  ///< rATR
  bool auto_release_direction = false;  ///< rARD
  std::uint8_t position = 0;  ///< rPR: 0 open, 255 closed
  std::uint8_t speed = 0;     ///< rSP
  std::uint8_t force = 0;     ///< rFR
};

/// Gripper -> robot, read at 0x07D0 (bytes 0..5).
struct Status {
  int gACT = 0, gGTO = 0, gSTA = 0, gOBJ = 0;
  int gFLT = 0, kFLT = 0;
  int gPR = 0, gPO = 0, gCU = 0;
  [[nodiscard]] bool active() const { return gSTA == 3; }
  [[nodiscard]] bool object_detected() const { return gOBJ == 1 || gOBJ == 2; }
};

std::array<std::uint8_t, 6> encode_command(const Command& c);
Status decode_status(const std::array<std::uint8_t, 6>& bytes);
/// Register k = byte(2k) << 8 | byte(2k+1).
std::array<std::uint16_t, 3> to_registers(const std::array<std::uint8_t, 6>& bytes);
std::array<std::uint8_t, 6> from_registers(const std::array<std::uint16_t, 3>& regs);
/// Modbus CRC-16 (poly 0xA001, init 0xFFFF); transmitted low byte first.
std::uint16_t crc16(const std::uint8_t* data, std::size_t n);
/// Human text of a gFLT code ("0x0E overcurrent" ...).
std::string fault_text(int gFLT);

/// Stroke calibration: measured positions at the real open and closed endpoints.
struct Calibration {
  int open_position = 0;      ///< gPO when fully open
  int closed_position = 255;  ///< gPO when fully closed (no object)
  double stroke_mm = 85.0;    ///< opening at open_position
  [[nodiscard]] double to_mm(int position) const;
  [[nodiscard]] std::uint8_t to_position(double mm) const;  ///< clamped to the calibrated range
};
/// 20..150 mm/s and 20..235 N onto 0..255 (2F-85 specification), clamped.
std::uint8_t speed_byte(double mm_per_s);
std::uint8_t force_byte(double newton);

class Transport {
 public:
  virtual ~Transport() = default;
  virtual pilegrasp::Status write(const Command& c) = 0;
  virtual Result<Status> read() = 0;
  /// Closes and reopens the link.
  virtual pilegrasp::Status reconnect() = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

struct RtuSettings {
  std::string device = "/dev/ttyUSB0";
  int baud = 115200;
  int slave = 9;
  bool read_holding = false;      ///< FC03 instead of FC04 (older firmware / manuals)
  double response_timeout_s = 0.5;///< libmodbus default
  int retries = 1;                ///< extra attempts after a timeout
};
/// Opens the port (throws nothing; errors come back from the first call).
std::unique_ptr<Transport> make_rtu_transport(const RtuSettings& s);

struct UrcapSettings {
  std::string host = "127.0.0.1";
  int port = 63352;
  double timeout_s = 1.0;
};
std::unique_ptr<Transport> make_urcap_transport(const UrcapSettings& s);

/// The exact bytes on the wire, shared by the real transports and the dry run.
/// FC16 write of the 3 command registers at 0x03E8, CRC low byte first.
std::vector<std::uint8_t> rtu_write_request(int slave, const Command& c);
/// FC04 (or FC03 with `holding`) read of the 3 status registers at 0x07D0.
std::vector<std::uint8_t> rtu_read_request(int slave, bool holding);
/// Upper-case hex bytes separated by spaces ("09 10 03 E8 ...").
std::string hex_bytes(const std::vector<std::uint8_t>& bytes);
/// URCap `SET ACT a GTO g ATR r ARD d POS p SPE s FOR f\n`.
std::string urcap_set_line(const Command& c);
/// The pipelined status request, one `GET VAR\n` per variable.
std::string urcap_get_request();
extern const char* const kUrcapStatusVariables[7];

/// Dry run: a transport that sends nothing. Each request is handed to `sink` as
/// `port<TAB>payload` (RTU: the frame in hex; URCap: the text with newlines as \n) and a
/// simulated gripper answers at once: activation completes, a move reaches its target; a close
/// (target beyond the current position) reports an object caught when `assume_object`.
enum class DryRunWire { Rtu, Urcap };
struct DryRunSettings {
  DryRunWire wire = DryRunWire::Rtu;
  std::string port;        ///< printed before the tab: the serial device or host:port
  int slave = 9;
  bool read_holding = false;
  bool assume_object = true;
};
std::unique_ptr<Transport> make_dry_run_transport(const DryRunSettings& s, std::function<void(const std::string&)> sink);

struct Timing {
  double activation_timeout_s = 5.0;  ///< activation sweeps the full stroke: seconds
  double move_timeout_s = 5.0;
  double poll_interval_s = 0.01;
};

/// Activation and motion sequences on top of a transport, with bounded time.
class Gripper2F85 {
 public:
  Gripper2F85(std::unique_ptr<Transport> transport, Calibration calibration, Timing timing);
  /// Reset (rACT 0), then rACT 1, until gSTA = 3. Clears major faults (rising edge of rACT).
  pilegrasp::Status activate();
  /// Moves to `width_mm`, waits for the gPR echo and then gOBJ != 0. Ok with or without an
  /// object; `last_status()` tells which.
  pilegrasp::Status move_mm(double width_mm, double speed_mm_s, double force_n);
  Result<Status> status();
  [[nodiscard]] const Status& last_status() const { return last_; }
  [[nodiscard]] const Calibration& calibration() const { return calibration_; }
  [[nodiscard]] Transport& transport() { return *transport_; }

 private:
  Result<Status> read_checked();
  std::unique_ptr<Transport> transport_;
  Calibration calibration_;
  Timing timing_;
  Status last_;
  bool reconnect_needed_ = false;
};

}  // namespace pilegrasp::robotiq
