#include <pilegrasp/sim/sim_cell.hpp>

#include "world.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <thread>

namespace pilegrasp::sim {
namespace {

using Vec3 = Eigen::Vector3d;
constexpr double kPi = 3.141592653589793;
constexpr double kPadKp = 3000.0;  // N/m; with 0.04 kg pads, omega*dt = 0.55 at dt 2 ms: stable
constexpr double kPadKd = 20.0;    // N s/m (joint damping adds 50)

Eigen::Quaterniond quat_of(const Pose& p) { return Eigen::Quaterniond(p.isometry().linear()).normalized(); }

Pose top_down(const Vec3& position, double yaw) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix() *
                            Eigen::AngleAxisd(kPi, Vec3::UnitX()).toRotationMatrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = position;
  return Pose::from_isometry(t);
}

/// PILEGRASP_SIM_TRACE_GUARD=1 prints, at every force-guarded stop, what the hand touched
/// (stderr; a diagnostic for failed grasps, off by default).
bool guard_trace_enabled() {
  static const bool on = [] {
    const char* e = std::getenv("PILEGRASP_SIM_TRACE_GUARD");
    return e != nullptr && *e != '\0' && *e != '0';
  }();
  return on;
}

void trace_guard_stop(const SimWorld& w, const Pose& target, const Pose& reached) {
  const mjData* d = w.d;
  const Eigen::Isometry3d hand = [&] {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = Vec3(d->xpos[3 * w.hand_body], d->xpos[3 * w.hand_body + 1], d->xpos[3 * w.hand_body + 2]);
    t.linear() = Eigen::Quaterniond(d->xquat[4 * w.hand_body], d->xquat[4 * w.hand_body + 1], d->xquat[4 * w.hand_body + 2],
                                    d->xquat[4 * w.hand_body + 3]).toRotationMatrix();
    return t;
  }();
  std::ostringstream s;
  s.precision(4);
  s << "guard_stop target_z " << target.position.z() << " stop_z " << reached.position.z() << " xy " << reached.position.x() << ","
    << reached.position.y();
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    const int g1 = con.geom1, g2 = con.geom2;
    const bool h1 = w.look[static_cast<std::size_t>(g1)].object_id == -2;
    const bool h2 = w.look[static_cast<std::size_t>(g2)].object_id == -2;
    if (h1 == h2) continue;
    const int hand_geom = h1 ? g1 : g2, other = h1 ? g2 : g1;
    const char* hn = mj_id2name(w.m, mjOBJ_GEOM, hand_geom);
    const char* on = mj_id2name(w.m, mjOBJ_GEOM, other);
    const Vec3 local = hand.inverse() * Vec3(con.pos[0], con.pos[1], con.pos[2]);
    s << " | " << (hn ? hn : "?") << " ~ " << (on ? on : "?") << " (obj " << w.look[static_cast<std::size_t>(other)].object_id
      << ") at hand " << local.x() << "," << local.y() << "," << local.z() << " world " << con.pos[0] << "," << con.pos[1] << ","
      << con.pos[2] << " dist " << con.dist;
  }
  std::fprintf(stderr, "%s\n", s.str().c_str());
}

/// Distance travelled at time t along a trapezoidal profile of length L.
struct Trapezoid {
  double length, v, a, t_acc, t_total;
  Trapezoid(double L, double vmax, double amax) : length(L), v(std::min(vmax, std::sqrt(std::max(L, 0.0) * amax))), a(amax) {
    t_acc = v > 0 ? v / a : 0.0;
    const double d_acc = 0.5 * a * t_acc * t_acc;
    t_total = v > 0 ? 2 * t_acc + (L - 2 * d_acc) / v : 0.0;
  }
  [[nodiscard]] double at(double t) const {
    if (t <= 0) return 0;
    if (t >= t_total) return length;
    if (t < t_acc) return 0.5 * a * t * t;
    const double d_acc = 0.5 * a * t_acc * t_acc;
    if (t < t_total - t_acc) return d_acc + v * (t - t_acc);
    const double r = t_total - t;
    return length - 0.5 * a * r * r;
  }
};

}  // namespace

SimCell::SimCell() = default;
SimCell::~SimCell() = default;

ParamSchema SimCell::schema() {
  const CellSettings d;
  return {
      ParamBuilder("objects").word(d.objects).doc("paper11 | random:N | meshes:DIR (OBJ/STL, YCB or URDF folder) | DIR"),
      ParamBuilder("only_object").word(d.only_object).doc("non-empty: the pile holds only this object of the set, by name (precondition tests)"),
      ParamBuilder("fixed_seed").integer(d.fixed_seed).range(-1, 9.0e15).doc("-1: each reset uses its seed; >= 0: always this pile"),
      ParamBuilder("shape_seed").integer(d.shape_seed).range(-1, 9.0e15).doc("-1: random:N shapes / mesh choice follow the pile seed; >= 0: fixed"),
      ParamBuilder("max_mesh_objects").integer(d.max_mesh_objects).range(1, 60).doc("objects drawn from a mesh folder"),
      ParamBuilder("mesh_density").number(d.mesh_density).range(10, 20000).unit("kg/m^3").doc("for meshes without a mass"),
      ParamBuilder("mesh_friction").number(d.mesh_friction).range(0.05, 2).unit("1").doc("sliding friction of mesh objects"),
      ParamBuilder("mesh_scale").number(d.mesh_scale).range(1e-4, 100).unit("1").doc("scale applied to mesh files"),
      ParamBuilder("timestep").number(d.timestep).range(0.0005, 0.004).unit("s").doc("physics step"),
      ParamBuilder("workspace_size").number(d.workspace_size).range(0.1, 1.5).unit("m").doc("square workspace side, centred on the table origin"),
      ParamBuilder("table_colour").numbers({d.table_colour.x(), d.table_colour.y(), d.table_colour.z()}, 3).range(0, 1).doc("RGB in [0,1]; chosen apart from object colours"),
      ParamBuilder("base_position").numbers({d.base_in_table.x(), d.base_in_table.y(), d.base_in_table.z()}, 3).unit("m").doc("UR5 base origin in the table frame"),
      ParamBuilder("base_yaw").number(d.base_yaw).range(-kPi, kPi).unit("rad").doc("UR5 base x axis direction in the table frame"),
      ParamBuilder("bin_centre").numbers({d.bin_centre.x(), d.bin_centre.y()}, 2).unit("m").doc("bin centre on the table (outside the workspace)"),
      ParamBuilder("bin_size").number(d.bin_size).range(0.08, 0.6).unit("m").doc("bin inner side"),
      ParamBuilder("bin_wall_height").number(d.bin_wall_height).range(0.02, 0.3).unit("m").doc("bin wall height"),
      ParamBuilder("drop_box_size").number(d.drop_box_size).range(0.1, 0.5).unit("m").doc("inner side of the box the pile is dropped from"),
      ParamBuilder("drop_box_jitter").number(d.drop_box_jitter).range(0, 0.2).unit("m").doc("random offset of the drop box"),
      ParamBuilder("wall_release_time").number(d.wall_release_time).range(0.05, 5).unit("s").doc("when the drop box walls vanish"),
      ParamBuilder("settle_time").number(d.settle_time).range(0.1, 20).unit("s").doc("maximum settling time after the release"),
      ParamBuilder("max_pile_redraws").integer(d.max_pile_redraws).range(0, 1000).unit("1")
          .doc("a pile with an object settled outside the workspace, or whose drop MuJoCo reset as unstable, is dropped again from a derived seed, up to this many times (0 = keep the first drop)"),
      ParamBuilder("tool_length").number(d.tool_length).range(0, 0.5).unit("m").doc("UR5 flange to TCP"),
      ParamBuilder("tcp_above_tips").number(d.tcp_above_tips).range(0, 0.1).unit("m").doc("TCP height above the pad tips (tool z points down)"),
      ParamBuilder("min_tip_clearance").number(d.min_tip_clearance).range(-0.01, 0.05).unit("m").doc("moves are raised so the pad tips stay this far above the table"),
      ParamBuilder("lift_threshold").number(d.lift_threshold).range(0.005, 0.5).unit("m").doc("rise that counts an object as lifted"),
      ParamBuilder("grasp_noslip_iterations").integer(d.grasp_noslip_iterations).range(0, 50).doc("noslip iterations while the gripper is closed"),
      ParamBuilder("protective_stop_force").number(d.protective_stop_force).range(0, 1e4).unit("N").doc("contact force along the approach that stops the arm; 0 = off"),
      ParamBuilder("contact_stop_force").number(d.contact_stop_force).range(0, 1e4).unit("N").doc("a descent along the approach axis stops, successfully, at this contact force (force-guarded move); 0 = off"),
      ParamBuilder("max_tool_speed").number(d.max_tool_speed).range(0.01, 3).unit("m/s").doc("tool speed cap"),
      ParamBuilder("max_tool_acceleration").number(d.max_tool_acceleration).range(0.05, 20).unit("m/s^2").doc("tool acceleration cap"),
      ParamBuilder("fast_transit").boolean(d.fast_transit).doc("skip physics while the open hand travels clear of a resting pile"),
      ParamBuilder("real_time_factor").number(d.real_time_factor).range(0, 10).unit("1").doc("0 = as fast as possible, 1 = wall-clock pace"),
  };
}

void SimCell::do_configure(const Parameters& p) {
  CellSettings s;
  s.objects = p.get_string("objects");
  s.only_object = p.get_string("only_object");
  s.fixed_seed = p.get_int("fixed_seed");
  s.shape_seed = p.get_int("shape_seed");
  s.max_mesh_objects = static_cast<int>(p.get_int("max_mesh_objects"));
  s.mesh_density = p.get_double("mesh_density");
  s.mesh_friction = p.get_double("mesh_friction");
  s.mesh_scale = p.get_double("mesh_scale");
  s.timestep = p.get_double("timestep");
  s.workspace_size = p.get_double("workspace_size");
  const auto& tc = p.get_doubles("table_colour");
  s.table_colour = Vec3(tc[0], tc[1], tc[2]);
  const auto& bp = p.get_doubles("base_position");
  s.base_in_table = Vec3(bp[0], bp[1], bp[2]);
  s.base_yaw = p.get_double("base_yaw");
  const auto& bc = p.get_doubles("bin_centre");
  s.bin_centre = Eigen::Vector2d(bc[0], bc[1]);
  s.bin_size = p.get_double("bin_size");
  s.bin_wall_height = p.get_double("bin_wall_height");
  s.drop_box_size = p.get_double("drop_box_size");
  s.drop_box_jitter = p.get_double("drop_box_jitter");
  s.wall_release_time = p.get_double("wall_release_time");
  s.settle_time = p.get_double("settle_time");
  s.max_pile_redraws = static_cast<int>(p.get_int("max_pile_redraws"));
  s.tool_length = p.get_double("tool_length");
  s.tcp_above_tips = p.get_double("tcp_above_tips");
  s.min_tip_clearance = p.get_double("min_tip_clearance");
  s.lift_threshold = p.get_double("lift_threshold");
  s.grasp_noslip_iterations = static_cast<int>(p.get_int("grasp_noslip_iterations"));
  s.protective_stop_force = p.get_double("protective_stop_force");
  s.contact_stop_force = p.get_double("contact_stop_force");
  s.max_tool_speed = p.get_double("max_tool_speed");
  s.max_tool_acceleration = p.get_double("max_tool_acceleration");
  s.real_time_factor = p.get_double("real_time_factor");
  s.fast_transit = p.get_bool("fast_transit");
  const double half = s.workspace_size / 2;
  if (std::abs(s.bin_centre.x()) < half + s.bin_size / 2 && std::abs(s.bin_centre.y()) < half + s.bin_size / 2)
    throw ConfigError("", "sim_mujoco: bin_centre puts the bin inside the workspace");
  settings_ = s;
  if (context().gripper) gripper_ = *context().gripper;
  // Validate the object spec now (a bad word is a configuration error, not a runtime one).
  try {
    const auto objects = objects_from_spec(s.objects, 0, s.max_mesh_objects, s.mesh_density, s.mesh_friction, s.mesh_scale);
    if (!s.only_object.empty() && s.objects.rfind("random:", 0) != 0 &&
        std::none_of(objects.begin(), objects.end(), [&](const ObjectSpec& o) { return o.name == s.only_object; }))
      throw InputError("sim_mujoco: only_object '" + s.only_object + "' is not in the object set '" + s.objects + "'");
  } catch (const InputError& e) {
    throw ConfigError("", e.what());
  }
  build_pile(s.fixed_seed >= 0 ? static_cast<std::uint64_t>(s.fixed_seed) : context().seed);
}

Status SimCell::do_reset(std::uint64_t seed) {
  try {
    build_pile(settings_.fixed_seed >= 0 ? static_cast<std::uint64_t>(settings_.fixed_seed) : seed);
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::Internal, std::string("sim_mujoco reset: ") + e.what());
  }
  return Status::success();
}

std::string default_menagerie_2f85_path() {
  return std::string(PILEGRASP_SIM_SHARED_DATA_DIR) + "/meshes/robotiq_2f85/robotiq_2f85/2f85.xml";
}

void SimCell::set_gripper_description(const GripperDescription& g) { set_hand(g, hand_model_); }

void SimCell::set_hand(const GripperDescription& g, const HandModelSettings& model) {
  const bool same = model == hand_model_ && g.max_stroke == gripper_.max_stroke && g.min_stroke == gripper_.min_stroke &&
                    g.finger_width == gripper_.finger_width && g.finger_thickness == gripper_.finger_thickness &&
                    g.finger_depth == gripper_.finger_depth && g.friction_coefficient == gripper_.friction_coefficient &&
                    g.moment_friction_coefficient == gripper_.moment_friction_coefficient &&
                    g.max_grip_force == gripper_.max_grip_force;
  const GripperDescription old_gripper = gripper_;
  const HandModelSettings old_model = hand_model_;
  gripper_ = g;
  hand_model_ = model;
  if (same || !world_) return;
  try {
    if (!scene_.empty()) {
      load_scene(scene_, 0.3);
    } else if (pile_seed_) {
      build_pile(*pile_seed_);
    }
  } catch (...) {
    gripper_ = old_gripper;  // keep the cell consistent with the world it still has
    hand_model_ = old_model;
    throw;
  }
}

void SimCell::build_pile(std::uint64_t seed) {
  // Redraw r > 0 uses a seed derived from (seed, r), so a pile that is valid at its first drop
  // stays bit-identical, and every pile still depends on its seed only.
  last_pile_redraws_ = 0;
  for (int redraw = 0;; ++redraw) {
    std::uint64_t drop_seed = seed;
    if (redraw > 0) {
      std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(redraw);  // splitmix64 step
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      drop_seed = z ^ (z >> 31);
    }
    drop_pile(drop_seed, seed);
    pile_seed_ = seed;  // a later rebuild (set_hand) replays the whole sequence from here
    const auto truth = ground_truth();
    // A drop MuJoCo reset midway (an unstable step) is another pile than the one drawn: the
    // objects fell again from their spawn poses, without the box's walls when they were gone.
    const bool stable = world_->unstable_resets == 0;
    last_pile_unstable_ = world_->unstable_resets > 0 ? world_->last_unstable : std::string();
    if (!truth || (truth->objects_out_of_workspace.empty() && stable) || redraw >= settings_.max_pile_redraws) {
      // Still outside (or unstable) after the last redraw: kept; the ground truth counts objects
      // outside as left, and last_pile_unstable() says what MuJoCo reset.
      last_pile_redraws_ = redraw;
      return;
    }
  }
}

void SimCell::drop_pile(std::uint64_t seed, std::uint64_t pile_seed) {
  const CellSettings& s = settings_;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const std::uint64_t shape_seed = s.shape_seed >= 0 ? static_cast<std::uint64_t>(s.shape_seed) : pile_seed;
  std::vector<ObjectSpec> objects =
      objects_from_spec(s.objects, shape_seed, s.max_mesh_objects, s.mesh_density, s.mesh_friction, s.mesh_scale);
  if (!s.only_object.empty()) {
    std::erase_if(objects, [&](const ObjectSpec& o) { return o.name != s.only_object; });
    if (objects.empty()) throw InputError("sim_mujoco: only_object '" + s.only_object + "' is not in the object set '" + s.objects + "'");
  }
  // §5.1: objects placed at random in a small box, dropped onto the table, the box removed.
  std::vector<std::size_t> order(objects.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  const Eigen::Vector2d centre((2 * unit(rng) - 1) * s.drop_box_jitter, (2 * unit(rng) - 1) * s.drop_box_jitter);
  struct Sphere {
    Vec3 c;
    double r;
  };
  std::vector<Sphere> placed;
  std::vector<Pose> poses(objects.size());
  double top = 0;
  for (std::size_t i : order) {
    const double r = bounding_radius(objects[i]);
    const double free = std::max(0.0, s.drop_box_size / 2 - r - 0.002);
    double z = r + 0.005;
    Vec3 c;
    for (int attempt = 0;; ++attempt) {
      c = Vec3(centre.x() + (2 * unit(rng) - 1) * free, centre.y() + (2 * unit(rng) - 1) * free, z);
      bool clear = true;
      for (const auto& sp : placed) clear = clear && (sp.c - c).norm() > sp.r + r + 0.003;
      if (clear) break;
      if (attempt % 20 == 19) z += 0.01;  // this layer is full: go up
    }
    placed.push_back({c, r});
    top = std::max(top, c.z() + r);
    Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    q.normalize();
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = q.toRotationMatrix();
    t.translation() = c;
    poses[i] = Pose::from_isometry(t);
  }
  scene_.clear();
  rebuild(objects, poses, true, centre, top + 0.02);
  pile_seed_ = seed;
  scene_seed_ = seed;
  SimWorld& w = *world_;
  step(s.wall_release_time);
  for (int g : w.drop_wall_geoms) w.m->geom_contype[g] = w.m->geom_conaffinity[g] = 0;
  settle(s.settle_time, 0.3);
}

void SimCell::load_scene(const std::vector<ObjectPlacement>& placements, double settle_s) {
  std::vector<ObjectSpec> objects;
  std::vector<Pose> poses;
  for (const auto& p : placements) {
    objects.push_back(p.object);
    poses.push_back(p.pose_in_table);
  }
  rebuild(objects, poses, false, Eigen::Vector2d::Zero(), 0.0);
  scene_ = placements;
  scene_seed_ = 0;  // a caller-given scene; place_single_object sets its own seed after this
  pile_seed_.reset();
  step(settle_s);
}

void SimCell::rebuild(const std::vector<ObjectSpec>& objects, const std::vector<Pose>& poses, bool with_drop_box,
                      const Eigen::Vector2d& drop_centre, double drop_wall_height) {
  ++scene_generation_;
  WorldLayout layout;
  layout.objects = objects;
  layout.poses = poses;
  layout.hand_pose = top_down(*bin_position(), 0.0);
  layout.drop_box = with_drop_box;
  layout.drop_centre = drop_centre;
  layout.drop_wall_height = drop_wall_height;
  layout.hand = hand_model_;
  const std::string xml = build_world_xml(settings_, gripper_, layout);
  world_ = compile_world(xml, settings_, gripper_, layout);
  const JointVector nominal{0.0, -kPi / 2, kPi / 2, -kPi / 2, -kPi / 2, 0.0};
  world_->joints = ur5_nearest_solution(flange_in_base(layout.hand_pose), nominal, settings_.ur5_limits).value_or(nominal);
}

void SimCell::physics_step() {
  SimWorld& w = *world_;
  mjModel* m = w.m;
  mjData* d = w.d;
  const double dt = m->opt.timestep;
  if (w.menagerie) {
    // The 2F-85's own position servo on the tendon; the squeeze is its force limit (the Robotiq
    // regulates force the same way: the fingers stall on the object at the set force).
    w.ctrl_ref += std::clamp(w.ctrl_target - w.ctrl_ref, -w.ctrl_rate * dt, w.ctrl_rate * dt);
    d->ctrl[w.menagerie_act] = w.ctrl_ref;
    m->actuator_forcerange[2 * w.menagerie_act] = -std::max(w.grip_force, 20.0) / kMenagerieNewtonsPerForcerange;
    m->actuator_forcerange[2 * w.menagerie_act + 1] = w.grip_force / kMenagerieNewtonsPerForcerange;
  }
  for (int k = 0; k < 2 && !w.menagerie; ++k) {
    const double q = d->qpos[w.pad_qpos[k]], qd = d->qvel[w.pad_dof[k]];
    const double stepsize = w.pad_speed * dt;
    w.pad_ref[k] += std::clamp(w.pad_target[k] - w.pad_ref[k], -stepsize, stepsize);
    double f = kPadKp * (w.pad_ref[k] - q) - kPadKd * qd;
    // Robotiq-like force regulation: once the fingers stall on an object short of their target,
    // they squeeze with exactly the set force (the notes' measured Fn = forcerange).
    const bool blocked = w.pad_ref[k] == w.pad_target[k] && w.pad_target[k] - q > 0.0015 && std::abs(qd) < 0.05;
    if (blocked) f = w.grip_force;
    d->ctrl[w.pad_act[k]] = std::clamp(f, -std::max(w.grip_force, 10.0), w.grip_force);
  }
  const double time_before = d->time;
  mj_step(m, d);
  ++w.steps;
  if (d->warning[mjWARN_BADQACC].number > 0) {
    // MuJoCo's auto-reset (mj_checkAcc): the state is back at the model's initial one. Counted
    // here and cleared, so that the next one is seen too.
    const int dof = d->warning[mjWARN_BADQACC].lastinfo;
    const int body = dof >= 0 && dof < m->nv ? m->dof_bodyid[dof] : -1;
    const char* name = body >= 0 ? mj_id2name(m, mjOBJ_BODY, body) : nullptr;
    ++w.unstable_resets;
    w.last_unstable = "t = " + std::to_string(time_before) + " s, body " + (name ? std::string(name) : std::to_string(body));
    d->warning[mjWARN_BADQACC].number = 0;
  }
  if (w.steps % 10 != 0) return;
  // Objects that fall into the bin leave the scene: parked far away, without contacts.
  const double half = settings_.bin_size / 2;
  const bool open = !w.grasp_active;  // released (any opening), not carried
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    if (w.in_bin[i] || !open) continue;
    const mjtNum* p = d->xpos + 3 * w.object_body[i];
    if (std::abs(p[0] - settings_.bin_centre.x()) < half && std::abs(p[1] - settings_.bin_centre.y()) < half &&
        p[2] < settings_.bin_wall_height + 0.03) {
      w.in_bin[i] = 1;
      const int b = w.object_body[i];
      for (int g = 0; g < m->ngeom; ++g)
        if (m->geom_bodyid[g] == b) m->geom_contype[g] = m->geom_conaffinity[g] = 0;
      mjtNum* qpos = d->qpos + w.object_qpos[i];
      qpos[0] = 20.0 + 0.5 * static_cast<double>(i);
      qpos[1] = 0;
      qpos[2] = 1.0;
      for (int k = 0; k < 6; ++k) d->qvel[w.object_dof[i] + k] = 0;
      d->xfrc_applied[6 * b + 2] = m->body_mass[b] * -m->opt.gravity[2];  // float there
    }
  }
}

bool SimCell::can_skip_physics() const {
  // The pile is at rest, nothing is held, and the hand is clear of every object: stepping would
  // only move the hand along its path, so the hand is placed kinematically instead.
  const SimWorld& w = *world_;
  if (!settings_.fast_transit || w.grasp_active) return false;
  const mjModel* m = w.m;
  const mjData* d = w.d;
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    if (w.in_bin[i]) continue;
    const mjtNum* v = d->qvel + w.object_dof[i];
    if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 1e-4 || v[3] * v[3] + v[4] * v[4] + v[5] * v[5] > 0.04) return false;
  }
  for (int h : w.hand_geoms) {
    const Eigen::Vector3d ph(d->geom_xpos[3 * h], d->geom_xpos[3 * h + 1], d->geom_xpos[3 * h + 2]);
    for (int g = 0; g < m->ngeom; ++g) {
      const int id = w.look[static_cast<std::size_t>(g)].object_id;
      if (id < 0 || w.in_bin[static_cast<std::size_t>(id)]) continue;
      const Eigen::Vector3d pg(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
      if ((ph - pg).norm() < m->geom_rbound[h] + m->geom_rbound[g] + 0.03) return false;
    }
  }
  return true;
}

void SimCell::step(double seconds) {
  const int n = static_cast<int>(std::lround(seconds / world_->m->opt.timestep));
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) {
    physics_step();
    if (settings_.real_time_factor > 0 && i % 25 == 24) {
      const auto due = start + std::chrono::duration<double>((i + 1) * world_->m->opt.timestep / settings_.real_time_factor);
      std::this_thread::sleep_until(std::chrono::time_point_cast<std::chrono::steady_clock::duration>(due));
    }
  }
}

void SimCell::settle(double max_seconds, double min_seconds) {
  // Settled: over a 0.25 s window every object moved < 1 mm and < 1 deg (an instantaneous
  // velocity threshold never fires: round objects jitter, notes §2).
  SimWorld& w = *world_;
  const double window = 0.25, check = 0.05;
  std::vector<std::vector<Pose>> history;
  double t = 0;
  auto snapshot = [&] {
    std::vector<Pose> poses;
    for (std::size_t i = 0; i < w.objects.size(); ++i) poses.push_back(object_pose(static_cast<int>(i)));
    return poses;
  };
  history.push_back(snapshot());
  const std::size_t lag = static_cast<std::size_t>(std::lround(window / check));
  while (t < max_seconds) {
    step(check);
    t += check;
    history.push_back(snapshot());
    if (t < min_seconds || history.size() <= lag) continue;
    const auto& now = history.back();
    const auto& before = history[history.size() - 1 - lag];
    bool still = true;
    for (std::size_t i = 0; i < now.size() && still; ++i) {
      if (w.in_bin[i]) continue;
      const double moved = (now[i].position - before[i].position).norm();
      const double turned = quat_of(now[i]).angularDistance(quat_of(before[i]));
      still = moved < 1e-3 && turned < kPi / 180;
    }
    if (still) break;
  }
  last_settle_time_ = t;
}

int SimCell::object_count() const { return world_ ? static_cast<int>(world_->objects.size()) : 0; }
int SimCell::unstable_resets() const { return world_ ? world_->unstable_resets : 0; }

const std::string& SimCell::object_name(int id) const {
  if (id < 0 || id >= object_count()) throw InputError("sim_mujoco: object id " + std::to_string(id) + " out of range");
  return world_->objects[static_cast<std::size_t>(id)].name;
}

Pose SimCell::object_pose(int id) const {
  if (id < 0 || id >= object_count()) throw InputError("sim_mujoco: object id " + std::to_string(id) + " out of range");
  const mjtNum* q = world_->d->qpos + world_->object_qpos[static_cast<std::size_t>(id)];
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
  t.translation() = Vec3(q[0], q[1], q[2]);
  return Pose::from_isometry(t);
}

bool SimCell::object_in_bin(int id) const { return world_->in_bin.at(static_cast<std::size_t>(id)) != 0; }
double SimCell::sim_time() const { return world_->d->time; }
std::uint64_t SimCell::step_count() const { return world_->steps; }
std::uint64_t SimCell::skipped_step_count() const { return world_->skipped_steps; }

Eigen::Isometry3d SimCell::table_to_base() const {
  Eigen::Isometry3d base_in_table = Eigen::Isometry3d::Identity();
  base_in_table.linear() = Eigen::AngleAxisd(settings_.base_yaw, Vec3::UnitZ()).toRotationMatrix();
  base_in_table.translation() = settings_.base_in_table;
  return base_in_table.inverse();
}

std::optional<Eigen::Vector3d> SimCell::bin_position() const {
  return Vec3(settings_.bin_centre.x(), settings_.bin_centre.y(), settings_.bin_wall_height + 0.15);
}

Eigen::Isometry3d SimCell::flange_in_base(const Pose& tool_in_table) const {
  Eigen::Isometry3d tcp_to_flange = Eigen::Isometry3d::Identity();
  tcp_to_flange.translation() = Vec3(0, 0, -settings_.tool_length);
  return table_to_base() * tool_in_table.isometry() * tcp_to_flange;
}

std::string SimCell::reach_problem(const Pose& tool_in_table) const {
  if (!tool_in_table.position.allFinite() || !tool_in_table.rotation.allFinite()) return "target is not finite";
  if (!ur5_has_solution(flange_in_base(tool_in_table), settings_.ur5_limits)) {
    std::ostringstream s;
    const Vec3 p = tool_in_table.position;
    s << "no UR5 inverse-kinematics solution within the joint limits for the tool at (" << p.x() << ", " << p.y() << ", "
      << p.z() << ") m in the table frame (" << (flange_in_base(tool_in_table).translation().head<2>().norm())
      << " m from the base axis)";
    return s.str();
  }
  return "";
}

// The planner asks this of every hypothesis: no message is built (reach_problem's test, without it).
bool SimCell::reachable(const Pose& tool_in_table) const {
  return tool_in_table.position.allFinite() && tool_in_table.rotation.allFinite() &&
         ur5_has_solution(flange_in_base(tool_in_table), settings_.ur5_limits);
}

Status SimCell::move_tool(const Pose& requested, double speed, double acceleration) {
  SimWorld& w = *world_;
  mjData* d = w.d;
  w.arm_mode = "running";
  w.arm_fault = false;
  // Raise the target when it would drive the pad tips into the table.
  Pose target = requested;
  {
    const Eigen::Isometry3d t = requested.isometry();
    const double tips_z = (t * Vec3(0, 0, settings_.tcp_above_tips)).z();
    if (tips_z < settings_.min_tip_clearance) target.position.z() += settings_.min_tip_clearance - tips_z;
  }
  const Vec3 p0(d->mocap_pos[3 * w.mocap_id], d->mocap_pos[3 * w.mocap_id + 1], d->mocap_pos[3 * w.mocap_id + 2]);
  const mjtNum* mq = d->mocap_quat + 4 * w.mocap_id;
  const Eigen::Quaterniond q0(mq[0], mq[1], mq[2], mq[3]);
  Eigen::Quaterniond q1 = quat_of(target);
  if (q0.dot(q1) < 0) q1.coeffs() *= -1;
  const Vec3 delta = target.position - p0;
  const double angle = q0.angularDistance(q1);
  const double length = std::max(delta.norm(), angle * 0.1);  // 0.1 m lever for pure rotations
  // Every point of the straight line must be reachable (the real driver's moveL would fail).
  const int checks = std::max(1, static_cast<int>(std::ceil(length / 0.02)));
  for (int i = 1; i <= checks; ++i) {
    const double s = static_cast<double>(i) / checks;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = q0.slerp(s, q1).toRotationMatrix();
    t.translation() = p0 + s * delta;
    const std::string problem = reach_problem(Pose::from_isometry(t));
    if (!problem.empty())
      return Status::error(ErrorCode::InvalidInput, "sim_ur5: refused move" + std::string(i == checks ? "" : " (path)") + ": " + problem);
  }
  const double v = std::clamp(speed, 1e-3, settings_.max_tool_speed);
  const double a = std::clamp(acceleration, 1e-2, settings_.max_tool_acceleration);
  const Trapezoid profile(length, v, a);
  const double dt = w.m->opt.timestep;
  const int n = std::max(1, static_cast<int>(std::ceil(profile.t_total / dt)));
  const auto start = std::chrono::steady_clock::now();
  bool skipping = false;
  // A force-guarded move: it goes (mostly) down the tool's approach axis, e.g. the descent onto
  // a grasp; a real UR5 program runs it as a moveL that stops on a small tool force.
  const Vec3 approach_axis = q0.toRotationMatrix().col(2);
  Pose reached = target;
  const bool guarded = settings_.contact_stop_force > 0 && delta.norm() > 1e-4 && delta.dot(approach_axis) > 0.8 * delta.norm();
  for (int i = 1; i <= n + static_cast<int>(0.08 / dt); ++i) {
    const double s = length > 0 ? std::min(1.0, profile.at(i * dt) / length) : 1.0;
    const Eigen::Quaterniond q = q0.slerp(s, q1);
    const Vec3 p = p0 + s * delta;
    for (int k = 0; k < 3; ++k) d->mocap_pos[3 * w.mocap_id + k] = p[k];
    d->mocap_quat[4 * w.mocap_id] = q.w();
    d->mocap_quat[4 * w.mocap_id + 1] = q.x();
    d->mocap_quat[4 * w.mocap_id + 2] = q.y();
    d->mocap_quat[4 * w.mocap_id + 3] = q.z();
    if (i % 10 == 1) skipping = can_skip_physics();
    if (skipping) {
      // Kinematic transit: the welded hand sits on its target (weld relpose is identity).
      mjtNum* hq = d->qpos + w.m->jnt_qposadr[w.m->body_jntadr[w.hand_body]];
      for (int k = 0; k < 3; ++k) hq[k] = p[k];
      hq[3] = q.w();
      hq[4] = q.x();
      hq[5] = q.y();
      hq[6] = q.z();
      mjtNum* hv = d->qvel + w.m->jnt_dofadr[w.m->body_jntadr[w.hand_body]];
      for (int k = 0; k < 6; ++k) hv[k] = 0;
      d->time += dt;
      ++w.skipped_steps;
      if (i % 10 == 0) mj_kinematics(w.m, d);
    } else {
      physics_step();
    }
    if (settings_.real_time_factor > 0 && i % 25 == 0) {
      const auto due = start + std::chrono::duration<double>(i * dt / settings_.real_time_factor);
      std::this_thread::sleep_until(std::chrono::time_point_cast<std::chrono::steady_clock::duration>(due));
    }
    const bool check_guard = guarded && !skipping;
    if (check_guard || (settings_.protective_stop_force > 0 && i % 5 == 0 && !skipping)) {
      // Contact force on the hand along its approach axis (pushing into the pile or the table);
      // the squeeze itself is across that axis and does not count.
      const Vec3 approach(d->xmat[9 * w.hand_body + 2], d->xmat[9 * w.hand_body + 5], d->xmat[9 * w.hand_body + 8]);
      double along = 0;
      for (int c = 0; c < d->ncon; ++c) {
        const mjContact& con = d->contact[c];
        const bool h1 = w.look[static_cast<std::size_t>(con.geom1)].object_id == -2;
        const bool h2 = w.look[static_cast<std::size_t>(con.geom2)].object_id == -2;
        if (h1 == h2) continue;
        mjtNum f[6];
        mj_contactForce(w.m, d, c, f);
        const Vec3 world_force = f[0] * Vec3(con.frame[0], con.frame[1], con.frame[2]) +
                                 f[1] * Vec3(con.frame[3], con.frame[4], con.frame[5]) +
                                 f[2] * Vec3(con.frame[6], con.frame[7], con.frame[8]);
        along += std::abs(world_force.dot(approach));
      }
      if (check_guard && along > settings_.contact_stop_force) {
        // Force-guarded descent: stop on first contact, where the hand is, and report success
        // (the grasp then closes at the height where the fingers touched).
        for (int k = 0; k < 3; ++k) d->mocap_pos[3 * w.mocap_id + k] = d->xpos[3 * w.hand_body + k];
        for (int k = 0; k < 4; ++k) d->mocap_quat[4 * w.mocap_id + k] = d->xquat[4 * w.hand_body + k];
        reached.position = Vec3(d->xpos[3 * w.hand_body], d->xpos[3 * w.hand_body + 1], d->xpos[3 * w.hand_body + 2]);
        if (guard_trace_enabled()) trace_guard_stop(w, target, reached);
        break;
      }
      if (settings_.protective_stop_force > 0 && along > settings_.protective_stop_force) {
        // Halt where the hand is, as a protective stop would.
        for (int k = 0; k < 3; ++k) d->mocap_pos[3 * w.mocap_id + k] = d->xpos[3 * w.hand_body + k];
        for (int k = 0; k < 4; ++k) d->mocap_quat[4 * w.mocap_id + k] = d->xquat[4 * w.hand_body + k];
        w.arm_mode = "protective_stop";
        w.arm_fault = true;
        std::ostringstream s;
        s << "sim_ur5: protective stop: " << static_cast<int>(along) << " N contact force along the approach axis";
        return Status::error(ErrorCode::DeviceFault, s.str());
      }
    }
  }
  if (auto q = ur5_nearest_solution(flange_in_base(reached), w.joints, settings_.ur5_limits)) w.joints = *q;
  return Status::success();
}

Status SimCell::gripper_move(double width, double speed, double force) {
  SimWorld& w = *world_;
  if (!std::isfinite(width) || !std::isfinite(speed) || !std::isfinite(force))
    return Status::error(ErrorCode::InvalidInput, "sim_2f85: width, speed and force must be finite");
  width = std::clamp(width, gripper_.min_stroke, gripper_.max_stroke);
  const double target = std::clamp((gripper_.max_stroke - width) / 2, 0.0, w.pad_range);
  const double current = gripper_state().width_m;
  const bool closing = width < current - 5e-4;
  if (closing) {
    w.z_at_close.assign(w.objects.size(), 0.0);
    for (std::size_t i = 0; i < w.objects.size(); ++i) w.z_at_close[i] = w.d->xpos[3 * w.object_body[i] + 2];
    w.grasp_active = true;
    w.lifted_last.clear();
    w.m->opt.noslip_iterations = settings_.grasp_noslip_iterations;
  } else if (w.grasp_active) {
    w.lifted_last = held_objects();
    w.grasp_active = false;
  }
  w.grip_force = std::clamp(force, 0.0, gripper_.max_grip_force);
  const double dt = w.m->opt.timestep;
  int still = 0;
  if (w.menagerie) {
    // Robotiq position request 0 (open) .. 255 (shut), linear in the pad gap over the model's
    // own stroke (measured 85.1 / 65.5 / 43.7 / 20.5 / 0.1 mm at 0 / 64 / 128 / 192 / 255,
    // notes §1); the ramp follows the requested speed, at most the 2F-85's 150 mm/s.
    w.ctrl_target = std::clamp(255.0 * (w.open_gap - width) / w.open_gap, 0.0, 255.0);
    w.ctrl_rate = 255.0 * std::clamp(speed, 0.01, 0.15) / w.open_gap;
    for (int i = 0; i < static_cast<int>(4.0 / dt); ++i) {
      physics_step();
      const bool stalled = w.ctrl_ref == w.ctrl_target && std::abs(w.d->qvel[w.driver_dof[0]]) < 5e-3 &&
                           std::abs(w.d->qvel[w.driver_dof[1]]) < 5e-3;
      still = stalled ? still + 1 : 0;
      if (still * dt > 0.05) break;
    }
    if (!closing) w.m->opt.noslip_iterations = 0;
    return Status::success();
  }
  // Pad speed capped at 0.1 m/s: faster pads tunnel through thin convex meshes (notes §3).
  w.pad_speed = std::clamp(speed / 2, 0.005, 0.1);
  w.pad_target[0] = w.pad_target[1] = target;
  for (int i = 0; i < static_cast<int>(4.0 / dt); ++i) {
    physics_step();
    bool done = true;
    bool stalled = true;
    for (int k = 0; k < 2; ++k) {
      const double q = w.d->qpos[w.pad_qpos[k]], qd = w.d->qvel[w.pad_dof[k]];
      done = done && w.pad_ref[k] == target && std::abs(q - target) < 5e-4;
      stalled = stalled && w.pad_ref[k] == target && std::abs(qd) < 2e-3;
    }
    still = stalled ? still + 1 : 0;
    if (done || still * dt > 0.05) break;
  }
  if (!closing) w.m->opt.noslip_iterations = 0;
  return Status::success();
}

GripperState SimCell::gripper_state() const {
  const SimWorld& w = *world_;
  GripperState s;
  if (w.menagerie) {
    s.width_m = pad_gap(w);
    // Object detection as the Robotiq reports it: the fingers stopped short of the requested
    // position. The driver angle lags the servo target by < 0.005 rad in free motion; 0.02 rad
    // is about 2 mm of pad gap.
    const double driver = 0.5 * (w.d->qpos[w.driver_qpos[0]] + w.d->qpos[w.driver_qpos[1]]);
    s.object_detected = w.grasp_active && driver < kMenagerieDriverRange * w.ctrl_ref / 255.0 - 0.02;
    s.force_n = w.grip_force;
    return s;
  }
  s.width_m = gripper_.max_stroke - w.d->qpos[w.pad_qpos[0]] - w.d->qpos[w.pad_qpos[1]];
  const double commanded = gripper_.max_stroke - 2 * w.pad_target[0];
  s.object_detected = w.grasp_active && s.width_m > commanded + 0.002;
  s.force_n = w.grip_force;
  return s;
}

Eigen::Vector3d SimCell::pinch_point() const {
  const SimWorld& w = *world_;
  if (w.menagerie) return Vec3(w.d->site_xpos[3 * w.pinch_site], w.d->site_xpos[3 * w.pinch_site + 1], w.d->site_xpos[3 * w.pinch_site + 2]);
  Vec3 mid = Vec3::Zero();
  int n = 0;
  for (const auto& side : w.pad_geoms)
    for (int g : side) mid += Vec3(w.d->geom_xpos[3 * g], w.d->geom_xpos[3 * g + 1], w.d->geom_xpos[3 * g + 2]), ++n;
  return mid / std::max(1, n);
}

std::array<double, 2> SimCell::pad_normal_forces(int id) const {
  const SimWorld& w = *world_;
  if (id < 0 || id >= object_count()) throw InputError("sim_mujoco: object id " + std::to_string(id) + " out of range");
  const int body = w.object_body[static_cast<std::size_t>(id)];
  std::array<double, 2> sum{0, 0};
  for (int c = 0; c < w.d->ncon; ++c) {
    const mjContact& con = w.d->contact[c];
    for (int side = 0; side < 2; ++side)
      for (int g : w.pad_geoms[side]) {
        const bool pair = (con.geom1 == g && w.m->geom_bodyid[con.geom2] == body) || (con.geom2 == g && w.m->geom_bodyid[con.geom1] == body);
        if (!pair) continue;
        mjtNum f[6];
        mj_contactForce(w.m, w.d, c, f);
        sum[static_cast<std::size_t>(side)] += f[0];
      }
  }
  return sum;
}

ArmSnapshot SimCell::arm_snapshot() const {
  const SimWorld& w = *world_;
  ArmSnapshot a;
  a.joints = w.joints;
  const mjtNum* p = w.d->mocap_pos + 3 * w.mocap_id;
  const mjtNum* q = w.d->mocap_quat + 4 * w.mocap_id;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  t.translation() = Vec3(p[0], p[1], p[2]);
  a.tool_in_table = Pose::from_isometry(t);
  a.mode = w.arm_mode;
  a.fault = w.arm_fault;
  return a;
}

std::vector<int> SimCell::held_objects() const {
  const SimWorld& w = *world_;
  std::vector<int> held;
  if (w.z_at_close.size() != w.objects.size()) return held;
  const mjtNum* h = w.d->xpos + 3 * w.hand_body;
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    if (w.in_bin[i]) continue;
    const mjtNum* p = w.d->xpos + 3 * w.object_body[i];
    const bool risen = p[2] - w.z_at_close[i] > settings_.lift_threshold;
    const bool near_hand = std::hypot(p[0] - h[0], p[1] - h[1]) < 0.10;  // between/under the pads, not flung away
    if (risen && near_hand) held.push_back(static_cast<int>(i));
  }
  return held;
}

std::optional<GroundTruth> SimCell::ground_truth() const {
  if (!world_) return std::nullopt;
  const SimWorld& w = *world_;
  GroundTruth gt;
  const double half = settings_.workspace_size / 2;
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    if (w.in_bin[i]) continue;
    const mjtNum* p = w.d->xpos + 3 * w.object_body[i];
    const bool inside = std::abs(p[0]) <= half && std::abs(p[1]) <= half && p[2] > -0.05;
    (inside ? gt.objects_in_workspace : gt.objects_out_of_workspace).push_back(static_cast<int>(i));
  }
  gt.lifted_last_attempt = w.grasp_active ? held_objects() : w.lifted_last;
  gt.object_at = [this](double x, double y) -> std::optional<int> {
    const SimWorld& sw = *world_;
    const mjtNum pnt[3] = {x, y, 2.0}, vec[3] = {0, 0, -1};
    const mjtByte groups[6] = {0, 1, 0, 0, 0, 0};  // object geoms only
    int geom = -1;
    if (mj_ray(sw.m, sw.d, pnt, vec, groups, 0, -1, &geom) < 0 || geom < 0) return std::nullopt;
    const int id = sw.look[static_cast<std::size_t>(geom)].object_id;
    if (id < 0 || sw.in_bin[static_cast<std::size_t>(id)]) return std::nullopt;
    return id;
  };
  return gt;
}

}  // namespace pilegrasp::sim
