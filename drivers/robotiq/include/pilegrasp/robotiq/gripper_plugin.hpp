#pragma once
// The `robotiq_2f85` (Modbus RTU) and `robotiq_2f85_urcap` (URCap socket) Gripper classes.
#include <pilegrasp/devices.hpp>
#include <pilegrasp/robotiq/robotiq.hpp>

#include <memory>

namespace pilegrasp::robotiq {

class RobotiqGripperBase : public pilegrasp::Gripper {
 public:
  /// Wraps an existing client (tests, tools) instead of configuring from parameters.
  void attach(std::unique_ptr<Gripper2F85> client, bool auto_activate);
  Gripper2F85* client() { return client_.get(); }
 protected:
  static ParamSchema common_schema();
  void configure_common(const Parameters& p, std::unique_ptr<Transport> transport);
  pilegrasp::Status do_activate() override;
  pilegrasp::Status do_move(double width, double speed, double force) override;
  Result<GripperStatus> do_status() override;
 private:
  std::unique_ptr<Gripper2F85> client_;
  bool auto_activate_ = true;
};

class Robotiq2F85Rtu final : public RobotiqGripperBase {
 public:
  static ParamSchema schema();
 protected:
  void do_configure(const Parameters& p) override;
};

class Robotiq2F85Urcap final : public RobotiqGripperBase {
 public:
  static ParamSchema schema();
 protected:
  void do_configure(const Parameters& p) override;
};

GripperStatus to_gripper_status(const Status& s, const Calibration& c);

}  // namespace pilegrasp::robotiq
