#include <pilegrasp/sim/sim_devices.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

namespace pilegrasp::sim {
namespace {
constexpr double kPi = 3.141592653589793;
}

SimCell& sim_cell_of(const PluginContext& context, const char* device) {
  auto* cell = dynamic_cast<SimCell*>(context.cell);
  if (!cell)
    throw ConfigError("", std::string(device) + " needs the sim_mujoco cell (devices.cell.plugin: sim_mujoco); got " +
                              (context.cell ? "another cell" : "no cell"));
  return *cell;
}

// ---------------------------------------------------------------- camera
ParamSchema SimKinect::schema() {
  return {
      ParamBuilder("position").numbers({0.0, 0.0, 0.7}, 3).unit("m").doc("optical centre in the table frame (looking straight down)"),
      ParamBuilder("yaw").number(0.0).range(-kPi, kPi).unit("rad").doc("rotation of the image x axis about the table z axis"),
      ParamBuilder("width").integer(640).range(16, 4096).doc("image width, px"),
      ParamBuilder("height").integer(480).range(16, 4096).doc("image height, px"),
      ParamBuilder("fx").number(525.0).range(1, 1e5).unit("px").doc("focal length x (Kinect v1, TUM calibration)"),
      ParamBuilder("fy").number(525.0).range(1, 1e5).unit("px").doc("focal length y"),
      ParamBuilder("cx").number(319.5).range(0, 1e4).unit("px").doc("principal point x"),
      ParamBuilder("cy").number(239.5).range(0, 1e4).unit("px").doc("principal point y"),
      ParamBuilder("noise").boolean(true).doc("Kinect noise model (off: quantisation and range limits only)"),
      ParamBuilder("baseline").number(0.075).range(0, 0.5).unit("m").doc("projector offset along image x (shadows)"),
      ParamBuilder("edge_dropout").number(0.3).range(0, 1).unit("1").doc("probability a depth-edge pixel is invalid"),
      ParamBuilder("max_incidence_deg").number(80.0).range(1, 90).unit("deg").doc("grazing angle beyond which depth is invalid"),
      ParamBuilder("colour_noise").number(2.0).range(0, 50).unit("1").doc("RGB noise sigma, grey levels"),
      ParamBuilder("draw_gripper").boolean(false).doc("draw the hand when it is in view (then park it outside the view before grabbing)"),
      ParamBuilder("threads").integer(1).range(1, 8).doc("render threads"),
      ParamBuilder("fakenect_dir").word("").doc("if set, every frame is also written there as a libfreenect fakenect dump"),
  };
}

void SimKinect::do_configure(const Parameters& p) {
  cell_ = &sim_cell_of(context(), "sim_kinect");
  render_.intrinsics = CameraIntrinsics{static_cast<int>(p.get_int("width")), static_cast<int>(p.get_int("height")),
                                        p.get_double("fx"), p.get_double("fy"), p.get_double("cx"), p.get_double("cy")};
  const auto& pos = p.get_doubles("position");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  // OpenCV camera axes looking down: z = -table z, x = table x turned by yaw, y = z cross x.
  t.linear() = Eigen::AngleAxisd(p.get_double("yaw"), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
               Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  if (pos[2] <= 0.05) throw ConfigError("", "sim_kinect: position z must be above the table (got " + std::to_string(pos[2]) + " m)");
  render_.camera_to_table = t;
  render_.draw_gripper = p.get_bool("draw_gripper");
  render_.threads = static_cast<int>(p.get_int("threads"));
  noise_.enabled = p.get_bool("noise");
  noise_.baseline = p.get_double("baseline");
  noise_.edge_dropout = p.get_double("edge_dropout");
  noise_.max_incidence_deg = p.get_double("max_incidence_deg");
  noise_.colour_sigma = p.get_double("colour_noise");
  const std::string dir = p.get_string("fakenect_dir");
  if (!dir.empty()) {
    try {
      fakenect_ = std::make_unique<FakenectWriter>(dir);
    } catch (const InputError& e) {
      throw ConfigError("", e.what());
    }
  }
}

Result<RgbdFrame> SimKinect::do_grab(std::chrono::milliseconds /*deadline: rendering is bounded*/) {
  if (cell_->scene_generation() != noise_generation_) {
    // A new scene restarts the noise stream from the scene's seed ("kinect": its own stream).
    rng_.seed(cell_->scene_seed() ^ 0x6b696e656374ULL);
    noise_generation_ = cell_->scene_generation();
  }
  cell_->render(render_, clean_);
  KinectImage image = apply_kinect_noise(clean_, render_.intrinsics, noise_, rng_);
  RgbdFrame frame;
  frame.intrinsics = render_.intrinsics;
  frame.color = std::move(image.rgb);
  frame.depth = std::move(image.depth);
  frame.camera_to_table = render_.camera_to_table.matrix();
  frame.has_camera_to_table = true;
  frame.timestamp_s = cell_->sim_time();
  frame.sequence = sequence_++;
  last_raw_ = std::move(image.raw);
  if (fakenect_) {
    KinectImage dump{{}, last_raw_, frame.color};
    fakenect_->write(dump, frame.width(), frame.height(), frame.timestamp_s);
  }
  return frame;
}

// ---------------------------------------------------------------- arm
ParamSchema SimUr5::schema() { return {}; }

void SimUr5::do_configure(const Parameters&) { cell_ = &sim_cell_of(context(), "sim_ur5"); }

Status SimUr5::do_move_to(const Pose& target, double speed, double acceleration) {
  const Pose in_table = Pose::from_isometry(cell_->table_to_base().inverse() * target.isometry());
  return cell_->move_tool(in_table, speed, acceleration);
}

Status SimUr5::do_stop() { return Status::success(); }  // moves block: nothing is in flight

Result<ArmState> SimUr5::do_state() {
  const ArmSnapshot a = cell_->arm_snapshot();
  ArmState s;
  s.joint_positions.assign(a.joints.begin(), a.joints.end());
  s.tool_pose = Pose::from_isometry(cell_->table_to_base() * a.tool_in_table.isometry());
  s.moving = false;
  s.fault = a.fault;
  s.mode = a.mode;
  return s;
}

// ---------------------------------------------------------------- gripper
ParamSchema Sim2f85::schema() {
  return {ParamBuilder("model").word("primitive", {"primitive", "menagerie"})
              .doc("primitive: two prismatic pads sized from the gripper description; menagerie: the MuJoCo Menagerie "
                   "Robotiq 2F-85 (four-bar linkage, ctrl 0-255) read from menagerie_path, with the description's "
                   "stroke limits, force cap and pad friction"),
          ParamBuilder("menagerie_path").word("")
              .doc("2f85.xml of the menagerie 2F-85 (BSD-2, not shipped); empty = <shared data>/meshes/robotiq_2f85/"
                   "robotiq_2f85/2f85.xml (PILEGRASP_SHARED_DATA_DIR at build time)"),
          ParamBuilder("require_activation").boolean(true).doc("moves before activate() fail with NotReady, as on the real 2F-85"),
          ParamBuilder("force_limit").number(0.0).range(0, 1e4).unit("N")
              .doc("caps the squeeze the simulated pads apply (0 = the requested force). MuJoCo's soft contacts "
                   "let stiff pads pass through light convex parts at high force (an 18 mm, 18 g marker: 1.8 mm "
                   "penetration at 60 N, squeezed through at 200 N), which a real part does not do")};
}

void Sim2f85::do_configure(const Parameters& p) {
  cell_ = &sim_cell_of(context(), "sim_2f85");
  require_activation_ = p.get_bool("require_activation");
  force_limit_ = p.get_double("force_limit");
  HandModelSettings model;
  if (p.get_string("model") == "menagerie") {
    model.kind = HandModelSettings::Kind::Menagerie;
    model.menagerie_xml = p.get_string("menagerie_path").empty() ? default_menagerie_2f85_path() : p.get_string("menagerie_path");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(model.menagerie_xml, ec))
      throw ConfigError("menagerie_path", "sim_2f85: model 'menagerie' needs the Robotiq 2F-85 MJCF of MuJoCo Menagerie, but '" +
                                              model.menagerie_xml + "' is not a file (set menagerie_path, or provide the shared data)");
  }
  try {
    cell_->set_hand(context().gripper ? *context().gripper : cell_->gripper_description(), model);
  } catch (const InputError& e) {
    throw ConfigError("model", e.what());
  }
}

Status Sim2f85::do_activate() {
  activated_ = true;
  return Status::success();
}

Status Sim2f85::do_move(double width, double speed, double force) {
  if (require_activation_ && !activated_) return Status::error(ErrorCode::NotReady, "sim_2f85: move before activate()");
  return cell_->gripper_move(width, speed, force_limit_ > 0 ? std::min(force, force_limit_) : force);
}

Result<GripperStatus> Sim2f85::do_status() {
  const GripperState g = cell_->gripper_state();
  GripperStatus s;
  s.activated = activated_ || !require_activation_;
  s.moving = g.moving;
  s.object_detected = g.object_detected;
  s.width_m = g.width_m;
  return s;
}

}  // namespace pilegrasp::sim
