#include <pilegrasp/status.hpp>

namespace pilegrasp {

const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::Ok: return "ok";
    case ErrorCode::InvalidInput: return "invalid input";
    case ErrorCode::Timeout: return "timeout";
    case ErrorCode::DeviceFault: return "device fault";
    case ErrorCode::Disconnected: return "disconnected";
    case ErrorCode::NotReady: return "not ready";
    case ErrorCode::SafetyViolation: return "safety violation";
    case ErrorCode::EndOfStream: return "end of stream";
    case ErrorCode::Internal: return "internal error";
  }
  return "unknown";
}

}  // namespace pilegrasp
