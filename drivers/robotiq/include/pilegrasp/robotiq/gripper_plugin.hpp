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

/// `robotiq_2f85_dry_run` / `robotiq_2f85_urcap_dry_run`: the same parameters as the real
/// plugin plus `assume_object`; nothing is opened. Every request the real driver would send is
/// printed on stdout as `PORT<TAB>payload` (see make_dry_run_transport).
class Robotiq2F85RtuDryRun final : public RobotiqGripperBase {
 public:
  static ParamSchema schema();
 protected:
  void do_configure(const Parameters& p) override;
};

class Robotiq2F85UrcapDryRun final : public RobotiqGripperBase {
 public:
  static ParamSchema schema();
 protected:
  void do_configure(const Parameters& p) override;
};

/// Where dry-run lines go: stdout, one per line, flushed (the dry-run arm prints the same way,
/// so the two streams interleave in the order the loop sends them).
void print_dry_run_line(const std::string& line);

GripperStatus to_gripper_status(const Status& s, const Calibration& c);

}  // namespace pilegrasp::robotiq
