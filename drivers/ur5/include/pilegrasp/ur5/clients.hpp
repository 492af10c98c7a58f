#pragma once
// Network clients for the UR controller: Dashboard (29999, ASCII lines), RTDE (30004,
// binary, protocol v2) and the script port (30002/30003, URScript text in, binary state out
// that is drained). Boost.Asio stays in the .cpp (pimpl). Every call has a deadline.
#include <pilegrasp/status.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp::ur5 {

using Seconds = std::chrono::duration<double>;

class DashboardClient {
 public:
  static constexpr const char* kGreeting = "Connected: Universal Robots Dashboard Server";
  DashboardClient();
  ~DashboardClient();
  /// Connects and reads the greeting line.
  Status connect(const std::string& host, int port, Seconds timeout);
  /// Sends one line, returns the one reply line (without the newline).
  Result<std::string> command(const std::string& line, Seconds timeout);
  void close();
  [[nodiscard]] bool connected() const;
 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

namespace rtde {
enum PackageType : std::uint8_t {
  kRequestProtocolVersion = 'V', kGetUrcontrolVersion = 'v', kTextMessage = 'M', kDataPackage = 'U',
  kSetupOutputs = 'O', kSetupInputs = 'I', kStart = 'S', kPause = 'P',
};
enum class FieldType { Bool, Uint8, Int32, Uint32, Uint64, Double, Vector3d, Vector6d, Vector6Int32, Vector6Uint32 };
std::optional<FieldType> parse_field_type(const std::string& name);
std::size_t field_size(FieldType t);
std::size_t field_count(FieldType t);  ///< numbers per value (6 for VECTOR6D)
/// Header (uint16 size incl. header, uint8 type) + payload.
std::vector<std::uint8_t> make_package(std::uint8_t type, const std::vector<std::uint8_t>& payload);
}  // namespace rtde

/// One RTDE data package, decoded: every field as doubles (integers are exact up to 2^53).
struct RtdeSample {
  std::vector<std::vector<double>> fields;  ///< in output-recipe order
  std::chrono::steady_clock::time_point received;
  std::uint64_t counter = 0;                ///< packages received so far
};

class RtdeClient {
 public:
  RtdeClient();
  ~RtdeClient();
  Status connect(const std::string& host, int port, Seconds timeout);
  /// V: protocol version (2 for recipe ids).
  Status negotiate_protocol(std::uint16_t version, Seconds timeout);
  /// v: major, minor, bugfix, build.
  Result<std::array<std::uint32_t, 4>> controller_version(Seconds timeout);
  /// O: fails naming the first variable the robot reports as NOT_FOUND.
  Status setup_outputs(const std::vector<std::string>& names, double frequency_hz, Seconds timeout);
  /// I: returns the recipe id; fails on NOT_FOUND or IN_USE.
  Result<int> setup_inputs(const std::vector<std::string>& names, Seconds timeout);
  Status start(Seconds timeout);
  /// U for an input recipe; `values` in recipe order (ints are rounded). No reply expected.
  Status send_inputs(int recipe_id, const std::vector<double>& values, Seconds timeout);
  /// Index of an output field in the recipe, or -1.
  [[nodiscard]] int output_index(const std::string& name) const;
  [[nodiscard]] std::optional<RtdeSample> latest() const;
  /// Waits for a package newer than `after_counter`; false on deadline or disconnect.
  bool wait_newer(std::uint64_t after_counter, Seconds timeout) const;
  [[nodiscard]] bool connected() const;
  /// Why the connection was lost (empty while connected).
  [[nodiscard]] std::string disconnect_reason() const;
  /// Last text message (M) from the controller.
  [[nodiscard]] std::string last_text_message() const;
  void close();
 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

/// Script port: sends URScript text and drains the binary state stream the controller sends
/// back (a client that never reads would stall the controller's sender).
class ScriptClient {
 public:
  ScriptClient();
  ~ScriptClient();
  Status connect(const std::string& host, int port, Seconds timeout);
  /// `text` must end with '\n' (the controller ignores anything else).
  Status send(const std::string& text, Seconds timeout);
  [[nodiscard]] bool connected() const;
  [[nodiscard]] std::uint64_t bytes_drained() const;
  void close();
 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace pilegrasp::ur5
