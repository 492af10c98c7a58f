#pragma once
// Errors: configuration problems are exceptions (ConfigError, PluginLoadError) that the host
// maps to exit status 2; runtime device and algorithm failures are values (Status, Result).
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace pilegrasp {

enum class ErrorCode {
  Ok = 0,
  InvalidInput,   ///< bad data handed to a method (NaN, empty, degenerate)
  Timeout,        ///< a deadline passed
  DeviceFault,    ///< the device reported a fault (protective stop, gripper fault...)
  Disconnected,   ///< link lost
  NotReady,       ///< not activated / not powered
  SafetyViolation,///< refused by the safety envelope, nothing sent
  EndOfStream,    ///< recorded source exhausted
  Internal,
};

const char* to_string(ErrorCode code);

struct Status {
  ErrorCode code = ErrorCode::Ok;
  std::string message;
  [[nodiscard]] bool ok() const { return code == ErrorCode::Ok; }
  explicit operator bool() const { return ok(); }
  static Status success() { return {}; }
  static Status error(ErrorCode c, std::string m) { return {c, std::move(m)}; }
};

/// Value or error (std::expected is C++23).
template <class T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}            // NOLINT(implicit)
  Result(Status error) : v_(std::move(error)) {}       // NOLINT(implicit)
  [[nodiscard]] bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & { return std::get<0>(v_); }
  const T& value() const& { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  [[nodiscard]] const Status& status() const { return std::get<1>(v_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
 private:
  std::variant<T, Status> v_;
};

/// Bad configuration: `where` is "FILE:LINE:COL" or "--set ARG" (may be empty).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string where, const std::string& message)
      : std::runtime_error(where.empty() ? message : where + ": " + message), where_(std::move(where)) {}
  [[nodiscard]] const std::string& where() const { return where_; }
 private:
  std::string where_;
};

/// A plugin could not be found, opened or accepted.
class PluginLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Invalid input to an algorithm (caught by the NVI wrapper's checks).
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace pilegrasp
