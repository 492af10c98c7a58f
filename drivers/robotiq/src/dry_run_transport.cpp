// Dry-run transport: prints each request the real transport would put on the wire and answers
// from a simulated gripper that completes every action at once, so a dry run is deterministic.
#include <pilegrasp/robotiq/robotiq.hpp>

namespace pilegrasp::robotiq {

namespace {

std::string escape_newlines(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '\n' ? std::string("\\n") : std::string(1, c);
  return out;
}

class DryRunTransport final : public Transport {
 public:
  DryRunTransport(DryRunSettings s, std::function<void(const std::string&)> sink) : s_(std::move(s)), sink_(std::move(sink)) {}

  pilegrasp::Status write(const Command& c) override {
    emit(s_.wire == DryRunWire::Rtu ? hex_bytes(rtu_write_request(s_.slave, c)) : escape_newlines(urcap_set_line(c)));
    if (!c.activate) {
      state_ = Status{};  // rACT 0 resets the gripper
      return pilegrasp::Status::success();
    }
    if (state_.gACT == 0) {
      // A rising edge of rACT: the activation sweep ends open; faults are cleared.
      state_.gACT = 1;
      state_.gSTA = 3;
      state_.gFLT = 0;
      state_.gPO = 0;
    }
    state_.gGTO = c.go_to ? 1 : 0;
    if (c.go_to) {
      const bool closing = c.position > state_.gPO;
      state_.gPR = c.position;
      state_.gPO = c.position;
      state_.gOBJ = closing && s_.assume_object ? 2 : 3;  // 2: stopped on an object while closing
    }
    return pilegrasp::Status::success();
  }

  Result<Status> read() override {
    emit(s_.wire == DryRunWire::Rtu ? hex_bytes(rtu_read_request(s_.slave, s_.read_holding)) : escape_newlines(urcap_get_request()));
    return state_;
  }

  pilegrasp::Status reconnect() override { return pilegrasp::Status::success(); }
  [[nodiscard]] std::string describe() const override { return "dry run on " + s_.port; }

 private:
  void emit(const std::string& payload) {
    const std::string line = s_.port + "\t" + payload;
    if (sink_) sink_(line);
  }
  DryRunSettings s_;
  std::function<void(const std::string&)> sink_;
  Status state_;
};

}  // namespace

std::unique_ptr<Transport> make_dry_run_transport(const DryRunSettings& s, std::function<void(const std::string&)> sink) {
  return std::make_unique<DryRunTransport>(s, std::move(sink));
}

}  // namespace pilegrasp::robotiq
