#pragma once
// The simulated work cell (`sim_mujoco`): a MuJoCo 2.2.2 world with a table, a 0.5 x 0.5 m
// workspace, a bin, a random pile and a two-finger hand welded to a mocap target. The
// simulated camera, arm and gripper (sim_devices.hpp) act on it. MuJoCo stays out of this
// header (pimpl).
#include <pilegrasp/devices.hpp>
#include <pilegrasp/sim/objects.hpp>
#include <pilegrasp/sim/ur5_kinematics.hpp>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp::sim {

struct SimWorld;  // MuJoCo model + data + bookkeeping (src/world.hpp)

struct CellSettings {
  std::string objects = "paper11";
  std::string only_object;           ///< non-empty: the pile holds only this object of the set (by name)
  std::int64_t fixed_seed = -1;      ///< >= 0: every reset uses this seed (same pile)
  std::int64_t shape_seed = -1;      ///< >= 0: random:N / meshes choice fixed across resets
  int max_mesh_objects = 11;
  double mesh_density = 400.0;       ///< kg/m^3, for meshes without a mass
  double mesh_friction = 0.6;
  double mesh_scale = 1.0;
  double timestep = 0.002;           ///< s
  double workspace_size = 0.5;       ///< m, square, centred on the table origin
  Eigen::Vector3d table_colour{0.13, 0.55, 0.22};
  Eigen::Vector3d base_in_table{-0.45, 0.0, 0.0};
  double base_yaw = 0.0;             ///< rad, base x axis in the table frame
  Eigen::Vector2d bin_centre{0.0, 0.45};
  double bin_size = 0.22;            ///< m, inner side
  double bin_wall_height = 0.08;
  double drop_box_size = 0.20;       ///< m, inner side of the box the pile is dropped from
  double drop_box_jitter = 0.05;     ///< m, random offset of the box from the centre
  double wall_release_time = 0.5;    ///< s after the start, the box walls vanish
  double settle_time = 3.0;          ///< s, maximum settling after the release
  /// A pile with an object settled outside the workspace, or whose drop MuJoCo reset as unstable,
  /// is dropped again from a derived seed, up to this many times (§5.1: a trial's pile lies in the
  /// workspace); 0 keeps the first drop.
  int max_pile_redraws = 20;
  double tool_length = 0.16;         ///< m, flange to TCP along the flange z axis
  double tcp_above_tips = 0.01;      ///< m, TCP lies this far above the pad tips
  double min_tip_clearance = 0.002;  ///< m, moves never put the pad tips lower above the table
  double lift_threshold = 0.05;      ///< m an object must rise to count as lifted
  int grasp_noslip_iterations = 5;   ///< noslip solver iterations while the gripper is closed
  double protective_stop_force = 150.0;  ///< N along the approach axis; 0 = off
  /// N: a move that goes down the approach axis stops where the contact force along that axis
  /// first exceeds this, and succeeds (a force-guarded moveL); 0 = off (such moves press on).
  double contact_stop_force = 0.0;
  double max_tool_speed = 1.0;       ///< m/s (UR5 tool speed limit)
  double max_tool_acceleration = 3.0;
  double real_time_factor = 0.0;     ///< 0 = as fast as possible; 1 = wall-clock pace
  bool fast_transit = true;          ///< place the hand kinematically while it travels clear of a resting pile
  Ur5Limits ur5_limits;
};

/// Which hand the cell builds (sim_2f85 parameters `model`, `menagerie_path`).
struct HandModelSettings {
  enum class Kind { Primitive, Menagerie };
  /// Primitive: our own free-jointed palm with two prismatic pads sized from the gripper
  /// description. Menagerie: the MuJoCo Menagerie Robotiq 2F-85 (four-bar linkage, tendon
  /// position actuator, ctrl 0-255) read from `menagerie_xml`, free-jointed and welded the same way.
  Kind kind = Kind::Primitive;
  std::string menagerie_xml;  ///< path of 2f85.xml (Menagerie only)
  bool operator==(const HandModelSettings&) const = default;
};

/// The compile-time default location of the menagerie 2F-85 (PILEGRASP_SHARED_DATA_DIR).
std::string default_menagerie_2f85_path();

struct ObjectPlacement {
  ObjectSpec object;
  Pose pose_in_table;
};

struct GripperState {
  double width_m = 0.0;
  bool moving = false;
  bool object_detected = false;
  double force_n = 0.0;
};

struct ArmSnapshot {
  JointVector joints{};
  Pose tool_in_table;
  std::string mode = "running";
  bool fault = false;
};

/// Offscreen RGB-D output of the ray caster (before the Kinect noise model).
struct RenderSettings {
  CameraIntrinsics intrinsics{640, 480, 525.0, 525.0, 319.5, 239.5};
  Eigen::Isometry3d camera_to_table = Eigen::Isometry3d::Identity();  ///< OpenCV camera axes
  bool draw_gripper = false;
  Eigen::Vector3d light_direction{0.3, 0.2, 1.0};  ///< towards the light, table frame
  int threads = 1;
};

struct RenderBuffers {
  std::vector<float> depth;          ///< m along the optical axis, NaN = nothing hit
  std::vector<std::uint8_t> rgb;
  std::vector<float> cos_incidence;  ///< |cos| between the ray and the surface normal
  std::vector<int> object_id;        ///< true object id, -1 table/static, -2 gripper
};

class SimCell final : public Cell {
 public:
  SimCell();
  ~SimCell() override;
  static ParamSchema schema();

  [[nodiscard]] Eigen::Isometry3d table_to_base() const override;
  [[nodiscard]] std::optional<GroundTruth> ground_truth() const override;
  [[nodiscard]] bool reachable(const Pose& tool_in_table) const override;
  /// Drop point above the bin, table frame.
  [[nodiscard]] std::optional<Eigen::Vector3d> bin_position() const override;
  // Index-study probe (src/sim_probe.cpp).
  Status place_single_object(const std::string& object_spec, std::uint64_t seed) override;
  /// The simulated camera seeds its noise from these, so a frame's noise depends on the scene
  /// (its seed and the frames since it was built), not on which worker thread renders it.
  [[nodiscard]] std::uint64_t scene_seed() const { return scene_seed_; }
  [[nodiscard]] std::uint64_t scene_generation() const { return scene_generation_; }
  [[nodiscard]] std::optional<std::vector<TrueFootprint>> true_footprints() const override;
  Result<ProbeResult> probe_grasp(const GraspHypothesis& grasp, const ProbeOptions& options) override;

  // Scene control (tests, benchmarks).
  [[nodiscard]] const CellSettings& settings() const { return settings_; }
  void set_settings(const CellSettings& s) { settings_ = s; }
  /// The hand is built from this (stroke, pad size, force, friction). Rebuilds the world
  /// (same seed, so the same pile) when it differs from the current one.
  void set_gripper_description(const GripperDescription& g);
  /// Hand description and model together (one rebuild at most). Throws InputError when the
  /// menagerie model cannot be read or compiled.
  void set_hand(const GripperDescription& g, const HandModelSettings& model);
  [[nodiscard]] const GripperDescription& gripper_description() const { return gripper_; }
  [[nodiscard]] const HandModelSettings& hand_model() const { return hand_model_; }
  /// Menagerie hand: the pinch site in the table frame (the 2F-85's own tool point); the
  /// primitive hand: the midpoint between its pads.
  [[nodiscard]] Eigen::Vector3d pinch_point() const;
  /// Sum of the normal contact forces (N) each pad applies to object `id`: {left, right}.
  [[nodiscard]] std::array<double, 2> pad_normal_forces(int id) const;
  /// A world holding exactly these objects at these poses (no pile), settled for `settle_s`.
  void load_scene(const std::vector<ObjectPlacement>& placements, double settle_s);
  [[nodiscard]] int object_count() const;
  [[nodiscard]] const std::string& object_name(int id) const;
  [[nodiscard]] Pose object_pose(int id) const;  ///< table frame
  [[nodiscard]] bool object_in_bin(int id) const;
  [[nodiscard]] double sim_time() const;
  [[nodiscard]] std::uint64_t step_count() const;
  /// Steps of kinematic transit (physics skipped, see CellSettings::fast_transit).
  [[nodiscard]] std::uint64_t skipped_step_count() const;
  [[nodiscard]] double last_settle_time() const { return last_settle_time_; }
  /// How many times the last pile was dropped again because an object settled outside the
  /// workspace or MuJoCo reset the drop as unstable.
  [[nodiscard]] int last_pile_redraws() const { return last_pile_redraws_; }
  /// Empty when the kept pile's drop ran without MuJoCo's auto-reset (a non-finite or huge
  /// acceleration sends the whole state back to the model's initial one); otherwise the time and
  /// body of the latest reset. Unstable drops are redrawn like piles that leave the workspace.
  [[nodiscard]] const std::string& last_pile_unstable() const { return last_pile_unstable_; }
  /// MuJoCo's auto-resets since the current world was built (its pile's drop included).
  [[nodiscard]] int unstable_resets() const;
  /// Advance the physics (gripper control runs every step).
  void step(double seconds);

  // Used by the simulated devices.
  /// Straight-line move of the TCP to `target` (table frame), trapezoidal speed profile.
  Status move_tool(const Pose& target_in_table, double speed, double acceleration);
  Status gripper_move(double width, double speed, double force);
  [[nodiscard]] GripperState gripper_state() const;
  [[nodiscard]] ArmSnapshot arm_snapshot() const;
  /// Why `reachable` is false, or empty.
  [[nodiscard]] std::string reach_problem(const Pose& tool_in_table) const;
  void render(const RenderSettings& settings, RenderBuffers& out) const;

 protected:
  void do_configure(const Parameters& params) override;
  Status do_reset(std::uint64_t seed) override;

 private:
  void build_pile(std::uint64_t seed);
  void drop_pile(std::uint64_t seed, std::uint64_t pile_seed);
  void rebuild(const std::vector<ObjectSpec>& objects, const std::vector<Pose>& poses, bool with_drop_box,
               const Eigen::Vector2d& drop_centre, double drop_wall_height);
  void physics_step();
  void settle(double max_seconds, double min_seconds);
  [[nodiscard]] std::vector<int> held_objects() const;
  [[nodiscard]] bool can_skip_physics() const;
  [[nodiscard]] Eigen::Isometry3d flange_in_base(const Pose& tool_in_table) const;
  struct Snapshot;
  [[nodiscard]] std::unique_ptr<Snapshot> take_snapshot() const;
  void restore_snapshot(const Snapshot& s);
  ProbeDirectionResult ramp_disturbance(int object, const Eigen::Matrix<double, 6, 1>& direction, const ProbeOptions& o);

  CellSettings settings_;
  GripperDescription gripper_;
  HandModelSettings hand_model_;
  std::unique_ptr<SimWorld> world_;
  std::optional<std::uint64_t> pile_seed_;
  std::uint64_t scene_seed_ = 0;        ///< seed of the current pile or single-object placement
  std::uint64_t scene_generation_ = 0;  ///< incremented whenever the scene is rebuilt
  std::vector<ObjectPlacement> scene_;  ///< when load_scene was used instead of a pile
  double last_settle_time_ = 0.0;
  int last_pile_redraws_ = 0;
  std::string last_pile_unstable_;
};

}  // namespace pilegrasp::sim
