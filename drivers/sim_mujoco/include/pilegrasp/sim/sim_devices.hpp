#pragma once
// The simulated devices acting on a SimCell: camera `sim_kinect`, arm `sim_ur5`, gripper
// `sim_2f85`. Each finds the cell through PluginContext::cell.
#include <pilegrasp/sim/kinect_noise.hpp>
#include <pilegrasp/sim/sim_cell.hpp>

#include <memory>
#include <random>

namespace pilegrasp::sim {

/// The SimCell behind a device's context, or ConfigError naming the device.
SimCell& sim_cell_of(const PluginContext& context, const char* device);

class SimKinect final : public Camera {
 public:
  static ParamSchema schema();
  [[nodiscard]] const RenderSettings& render_settings() const { return render_; }
  [[nodiscard]] const KinectNoiseSettings& noise_settings() const { return noise_; }
  /// The last frame's 11-bit raw depth (2047 invalid).
  [[nodiscard]] const std::vector<std::uint16_t>& last_raw_depth() const { return last_raw_; }
  /// The last clean render (true depth, object ids), for tests and benchmarks.
  [[nodiscard]] const RenderBuffers& last_clean_render() const { return clean_; }

 protected:
  void do_configure(const Parameters& params) override;
  Result<RgbdFrame> do_grab(std::chrono::milliseconds deadline) override;

 private:
  SimCell* cell_ = nullptr;
  RenderSettings render_;
  KinectNoiseSettings noise_;
  std::mt19937_64 rng_;
  std::uint64_t noise_generation_ = ~std::uint64_t{0};  ///< scene generation rng_ was seeded for
  std::unique_ptr<FakenectWriter> fakenect_;
  RenderBuffers clean_;
  std::vector<std::uint16_t> last_raw_;
  std::uint64_t sequence_ = 0;
};

class SimUr5 final : public Arm {
 public:
  static ParamSchema schema();

 protected:
  void do_configure(const Parameters& params) override;
  Status do_move_to(const Pose& target, double speed, double acceleration) override;
  Status do_stop() override;
  Result<ArmState> do_state() override;

 private:
  SimCell* cell_ = nullptr;
};

class Sim2f85 final : public Gripper {
 public:
  static ParamSchema schema();

 protected:
  void do_configure(const Parameters& params) override;
  Status do_activate() override;
  Status do_move(double width, double speed, double force) override;
  Result<GripperStatus> do_status() override;

 private:
  SimCell* cell_ = nullptr;
  bool activated_ = false;
  bool require_activation_ = true;
  double force_limit_ = 0.0;  ///< N, 0 = none (see the force_limit parameter)
};

}  // namespace pilegrasp::sim
