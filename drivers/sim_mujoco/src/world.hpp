#pragma once
// Internal: the MuJoCo model and data of a SimCell plus the bookkeeping its devices share.
#include <pilegrasp/sim/sim_cell.hpp>

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

namespace pilegrasp::sim {

/// Per-side sum of the pad normal force is about this many times the 2F-85 actuator's
/// forcerange (its tendon position actuator saturates there; notes §1: 48 N at 5, 94 N at 10,
/// 184 N at 20). tests/sim_mujoco checks it on a box.
constexpr double kMenagerieNewtonsPerForcerange = 9.6;
/// Driver-joint angle (rad) at ctrl 255: the actuator's gain maps ctrl 0..255 onto 0..0.8.
constexpr double kMenagerieDriverRange = 0.8;

struct GeomLook {
  Eigen::Vector3d colour{0.5, 0.5, 0.5};
  Eigen::Vector3d colour2{0.5, 0.5, 0.5};
  ColourPattern pattern = ColourPattern::Solid;
  double period = 0.02;
  int object_id = -1;   ///< >= 0 object, -1 static, -2 gripper
  bool drawn = true;    ///< false: never drawn (table plane is drawn analytically, walls of the drop box)
  Eigen::Vector3d local_min = Eigen::Vector3d::Zero();  ///< geom-frame bounding box, for culling
  Eigen::Vector3d local_max = Eigen::Vector3d::Zero();
};

struct SimWorld {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  std::vector<ObjectSpec> objects;
  std::vector<int> object_body, object_qpos, object_dof;
  std::vector<char> in_bin;
  std::vector<GeomLook> look;  ///< by geom id
  std::vector<int> drop_wall_geoms;
  std::vector<int> hand_geoms;
  int table_geom = -1, hand_body = -1, mocap_id = -1;
  int pad_qpos[2] = {-1, -1}, pad_dof[2] = {-1, -1}, pad_act[2] = {-1, -1};
  double pad_range = 0.0;  ///< m of travel per pad
  std::vector<int> pad_geoms[2];  ///< contact geoms of the left (-x) and right (+x) pad

  // Menagerie 2F-85 (hand_model Menagerie): one tendon position actuator, ctrl 0 open .. 255 shut.
  bool menagerie = false;
  int menagerie_act = -1;
  int driver_qpos[2] = {-1, -1}, driver_dof[2] = {-1, -1};
  int pinch_site = -1;
  double open_gap = 0.085;       ///< m, pad gap at ctrl 0 (measured on the compiled model)
  double tips_below_pinch = 0.0; ///< m, open pad tips below the pinch site along the approach
  double ctrl_ref = 0.0, ctrl_target = 0.0;
  double ctrl_rate = 255.0;      ///< ctrl units per second

  // Gripper control state (applied every step).
  double pad_ref[2] = {0, 0};
  double pad_target[2] = {0, 0};
  double pad_speed = 0.05;  ///< m/s per pad
  double grip_force = 20.0;  ///< N per pad
  bool grasp_active = false;  ///< closed since the last open
  std::vector<double> z_at_close;
  std::vector<int> lifted_last;

  // Arm state.
  JointVector joints{};
  std::string arm_mode = "running";
  bool arm_fault = false;
  std::uint64_t steps = 0;
  std::uint64_t skipped_steps = 0;
  /// Steps in which MuJoCo found a non-finite or huge acceleration and reset the whole state to
  /// the model's initial one (its auto-reset: objects back at their spawn poses).
  int unstable_resets = 0;
  std::string last_unstable;  ///< the latest one: time and the body whose degree of freedom failed

  SimWorld() = default;
  SimWorld(const SimWorld&) = delete;
  SimWorld& operator=(const SimWorld&) = delete;
  ~SimWorld();
};

struct WorldLayout {
  std::vector<ObjectSpec> objects;
  std::vector<Pose> poses;  ///< table frame, one per object
  Pose hand_pose;           ///< TCP, table frame
  bool drop_box = false;
  Eigen::Vector2d drop_centre = Eigen::Vector2d::Zero();
  double drop_wall_height = 0.3;
  HandModelSettings hand;
};

std::string build_world_xml(const CellSettings& s, const GripperDescription& g, const WorldLayout& layout);
/// Pad-to-pad gap (m) of the hand along its closing axis, from the pad geoms' boxes.
double pad_gap(const SimWorld& w);

/// Compiles the XML (through a virtual file), scales the object masses, fills the bookkeeping.
/// Throws InputError with MuJoCo's message.
std::unique_ptr<SimWorld> compile_world(const std::string& xml, const CellSettings& s, const GripperDescription& g,
                                        const WorldLayout& layout);

}  // namespace pilegrasp::sim
