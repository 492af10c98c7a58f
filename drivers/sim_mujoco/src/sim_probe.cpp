// Index-study probe of the simulated cell: one object at a random settled pose, its
// ground-truth footprint, and a physics measurement of a grasp's robustness (close, lift, then
// a slowly ramped disturbance wrench per direction via xfrc_applied until slip or drop).
#include <pilegrasp/planner.hpp>
#include <pilegrasp/sim/sim_cell.hpp>

#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

namespace pilegrasp::sim {
namespace {

using Vec3 = Eigen::Vector3d;
constexpr double kPi = 3.141592653589793;

Pose top_down(const Vec3& position, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(kPi, Vec3::UnitX())).toRotationMatrix();
  t.translation() = position;
  return Pose::from_isometry(t);
}

/// Douglas-Peucker on an open chain [first, last] (indices into `ring`), keeps endpoints.
void simplify_chain(const Polygon2d& ring, std::size_t first, std::size_t last, double eps, std::vector<char>& keep) {
  if (last <= first + 1) return;
  const Eigen::Vector2d a = ring[first], b = ring[last % ring.size()];
  const Eigen::Vector2d ab = b - a;
  const double len = ab.norm();
  double worst = -1;
  std::size_t at = first;
  for (std::size_t i = first + 1; i < last; ++i) {
    const Eigen::Vector2d ap = ring[i] - a;
    const double dist = len > 1e-12 ? std::abs(ab.x() * ap.y() - ab.y() * ap.x()) / len : ap.norm();
    if (dist > worst) worst = dist, at = i;
  }
  if (worst <= eps) return;
  keep[at] = 1;
  simplify_chain(ring, first, at, eps, keep);
  simplify_chain(ring, at, last, eps, keep);
}

Polygon2d simplify_ring(const Polygon2d& ring, double eps) {
  if (ring.size() < 4) return ring;
  std::size_t far = 0;
  for (std::size_t i = 1; i < ring.size(); ++i)
    if ((ring[i] - ring[0]).squaredNorm() > (ring[far] - ring[0]).squaredNorm()) far = i;
  std::vector<char> keep(ring.size(), 0);
  keep[0] = keep[far] = 1;
  simplify_chain(ring, 0, far, eps, keep);
  simplify_chain(ring, far, ring.size(), eps, keep);
  Polygon2d out;
  for (std::size_t i = 0; i < ring.size(); ++i)
    if (keep[i]) out.push_back(ring[i]);
  return out;
}

double signed_area(const Polygon2d& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return a / 2;
}

}  // namespace

struct SimCell::Snapshot {
  mjData* d = nullptr;
  double pad_ref[2] = {0, 0}, pad_target[2] = {0, 0};
  double pad_speed = 0, grip_force = 0;
  double ctrl_ref = 0, ctrl_target = 0, ctrl_rate = 0;
  bool grasp_active = false;
  std::vector<double> z_at_close;
  std::vector<int> lifted_last;
  JointVector joints{};
  std::string arm_mode;
  bool arm_fault = false;
  int noslip = 0;
  Snapshot() = default;
  Snapshot(const Snapshot&) = delete;
  Snapshot& operator=(const Snapshot&) = delete;
  ~Snapshot() {
    if (d) mj_deleteData(d);
  }
};

std::unique_ptr<SimCell::Snapshot> SimCell::take_snapshot() const {
  const SimWorld& w = *world_;
  auto s = std::make_unique<Snapshot>();
  s->d = mj_makeData(w.m);
  mj_copyData(s->d, w.m, w.d);
  for (int k = 0; k < 2; ++k) s->pad_ref[k] = w.pad_ref[k], s->pad_target[k] = w.pad_target[k];
  s->pad_speed = w.pad_speed;
  s->ctrl_ref = w.ctrl_ref, s->ctrl_target = w.ctrl_target, s->ctrl_rate = w.ctrl_rate;
  s->grip_force = w.grip_force;
  s->grasp_active = w.grasp_active;
  s->z_at_close = w.z_at_close;
  s->lifted_last = w.lifted_last;
  s->joints = w.joints;
  s->arm_mode = w.arm_mode;
  s->arm_fault = w.arm_fault;
  s->noslip = w.m->opt.noslip_iterations;
  return s;
}

void SimCell::restore_snapshot(const Snapshot& s) {
  SimWorld& w = *world_;
  mj_copyData(w.d, w.m, s.d);
  for (int k = 0; k < 2; ++k) w.pad_ref[k] = s.pad_ref[k], w.pad_target[k] = s.pad_target[k];
  w.pad_speed = s.pad_speed;
  w.ctrl_ref = s.ctrl_ref, w.ctrl_target = s.ctrl_target, w.ctrl_rate = s.ctrl_rate;
  w.grip_force = s.grip_force;
  w.grasp_active = s.grasp_active;
  w.z_at_close = s.z_at_close;
  w.lifted_last = s.lifted_last;
  w.joints = s.joints;
  w.arm_mode = s.arm_mode;
  w.arm_fault = s.arm_fault;
  w.m->opt.noslip_iterations = s.noslip;
}

Status SimCell::place_single_object(const std::string& object_spec, std::uint64_t seed) {
  try {
    std::mt19937_64 rng(seed);
    const std::string spec = object_spec == "random" ? "random:1" : object_spec;
    std::vector<ObjectSpec> objects = objects_from_spec(spec, seed, settings_.max_mesh_objects, settings_.mesh_density,
                                                        settings_.mesh_friction, settings_.mesh_scale);
    if (objects.empty()) return Status::error(ErrorCode::InvalidInput, "sim_mujoco: objects '" + object_spec + "' gave no object");
    std::uniform_int_distribution<std::size_t> pick(0, objects.size() - 1);
    const ObjectSpec chosen = objects[pick(rng)];
    std::uniform_real_distribution<double> pos(-0.08, 0.08);
    std::normal_distribution<double> gauss(0.0, 1.0);
    Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    q.normalize();
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = q.toRotationMatrix();
    // Dropped from just above its bounding sphere: it lands and rests in a random stable pose.
    t.translation() = Vec3(pos(rng), pos(rng), bounding_radius(chosen) + 0.003);
    load_scene({{chosen, Pose::from_isometry(t)}}, 0.0);
    scene_seed_ = seed;
    settle(settings_.settle_time, 0.3);
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::InvalidInput, std::string("sim_mujoco place_single_object: ") + e.what());
  }
  return Status::success();
}

std::optional<std::vector<TrueFootprint>> SimCell::true_footprints() const {
  if (!world_) return std::nullopt;
  const SimWorld& w = *world_;
  const mjModel* m = w.m;
  const mjData* d = w.d;
  // Top view rasterised by vertical rays on a 0.5 mm grid (exact geometry, as the camera's ray
  // caster sees it), boundary traced along pixel edges, then simplified to 0.5 mm.
  constexpr double kCell = 0.0005;
  std::vector<TrueFootprint> out;
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    if (w.in_bin[i]) continue;
    const int body = w.object_body[i];
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (int g = 0; g < m->ngeom; ++g) {
      if (m->geom_bodyid[g] != body) continue;
      const double r = m->geom_rbound[g];
      x0 = std::min(x0, d->geom_xpos[3 * g] - r), x1 = std::max(x1, d->geom_xpos[3 * g] + r);
      y0 = std::min(y0, d->geom_xpos[3 * g + 1] - r), y1 = std::max(y1, d->geom_xpos[3 * g + 1] + r);
    }
    if (x0 > x1) continue;
    x0 -= 2 * kCell, y0 -= 2 * kCell;
    const int nx = static_cast<int>(std::ceil((x1 - x0) / kCell)) + 4;
    const int ny = static_cast<int>(std::ceil((y1 - y0) / kCell)) + 4;
    std::vector<char> inside(static_cast<std::size_t>(nx) * ny, 0);
    double top = 0;
    const mjtByte groups[6] = {0, 1, 0, 0, 0, 0};  // object geoms only (planes are always hit)
    for (int v = 1; v < ny - 1; ++v) {
      for (int u = 1; u < nx - 1; ++u) {
        const mjtNum pnt[3] = {x0 + (u + 0.5) * kCell, y0 + (v + 0.5) * kCell, 2.0}, vec[3] = {0, 0, -1};
        int geom = -1;
        const double dist = mj_ray(m, d, pnt, vec, groups, 0, -1, &geom);
        if (dist < 0 || geom < 0 || m->geom_bodyid[geom] != body) continue;
        inside[static_cast<std::size_t>(v) * nx + u] = 1;
        top = std::max(top, 2.0 - dist);
      }
    }
    auto at = [&](int u, int v) { return u >= 0 && v >= 0 && u < nx && v < ny && inside[static_cast<std::size_t>(v) * nx + u]; };
    // Directed pixel edges with the inside on the left: outer rings come out counter-clockwise,
    // holes clockwise. Corner (u, v) is the point (x0 + u*h, y0 + v*h).
    std::multimap<std::pair<int, int>, std::pair<int, int>> edges;
    for (int v = 0; v < ny; ++v)
      for (int u = 0; u < nx; ++u) {
        if (!at(u, v)) continue;
        if (!at(u, v - 1)) edges.insert({{u, v}, {u + 1, v}});
        if (!at(u + 1, v)) edges.insert({{u + 1, v}, {u + 1, v + 1}});
        if (!at(u, v + 1)) edges.insert({{u + 1, v + 1}, {u, v + 1}});
        if (!at(u - 1, v)) edges.insert({{u, v + 1}, {u, v}});
      }
    TrueFootprint fp;
    fp.object_id = static_cast<int>(i);
    fp.name = w.objects[i].name;
    fp.top_height_m = top;
    fp.centre_of_mass = Vec3(d->xipos[3 * body], d->xipos[3 * body + 1], d->xipos[3 * body + 2]);
    fp.mass_kg = m->body_mass[body];
    double best_area = 0;
    std::vector<Polygon2d> rings;
    while (!edges.empty()) {
      auto it = edges.begin();
      const auto start = it->first;
      auto cur = it->second;
      edges.erase(it);
      Polygon2d ring{Eigen::Vector2d(x0 + start.first * kCell, y0 + start.second * kCell)};
      while (cur != start) {
        ring.emplace_back(x0 + cur.first * kCell, y0 + cur.second * kCell);
        auto next = edges.find(cur);
        if (next == edges.end()) break;  // cannot happen: every corner has in-degree = out-degree
        cur = next->second;
        edges.erase(next);
      }
      Polygon2d simple = simplify_ring(ring, kCell);
      if (simple.size() < 3) continue;
      rings.push_back(std::move(simple));
    }
    for (auto& r : rings) {
      const double a = signed_area(r);
      if (a > best_area) best_area = a, fp.outer = r;
    }
    for (auto& r : rings)
      if (signed_area(r) < -4 * kCell * kCell) fp.holes.push_back(r);  // ignore single-pixel pinholes
    if (fp.outer.size() >= 3) out.push_back(std::move(fp));
  }
  return out;
}

ProbeDirectionResult SimCell::ramp_disturbance(int object, const Eigen::Matrix<double, 6, 1>& direction,
                                               const ProbeOptions& o) {
  SimWorld& w = *world_;
  mjModel* m = w.m;
  mjData* d = w.d;
  const int body = w.object_body[static_cast<std::size_t>(object)];
  // The pads' frame: hand orientation, origin at the midpoint of the two pads. Motion of the
  // object in this frame is slip.
  std::vector<int> pads = w.pad_geoms[0];
  pads.insert(pads.end(), w.pad_geoms[1].begin(), w.pad_geoms[1].end());
  auto relative = [&] {
    Vec3 mid = Vec3::Zero();
    for (int g : pads) mid += Vec3(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    mid /= static_cast<double>(std::max<std::size_t>(1, pads.size()));
    Eigen::Matrix3d hand;
    Eigen::Matrix3d obj;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) hand(r, c) = d->xmat[9 * w.hand_body + 3 * r + c], obj(r, c) = d->xmat[9 * body + 3 * r + c];
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = hand.transpose() * obj;
    t.translation() = hand.transpose() * (Vec3(d->xipos[3 * body], d->xipos[3 * body + 1], d->xipos[3 * body + 2]) - mid);
    return t;
  };
  auto pad_contacts = [&] {
    int n = 0;
    for (int c = 0; c < d->ncon; ++c) {
      const int b1 = m->geom_bodyid[d->contact[c].geom1], b2 = m->geom_bodyid[d->contact[c].geom2];
      const bool pad1 = std::find(pads.begin(), pads.end(), d->contact[c].geom1) != pads.end();
      const bool pad2 = std::find(pads.begin(), pads.end(), d->contact[c].geom2) != pads.end();
      if ((pad1 && b2 == body) || (pad2 && b1 == body)) ++n;
    }
    return n;
  };
  // Stalled fingers hold their position. The simulated pads are two independent sliders whose
  // actuators saturate at the grip force, so at the set force they have no headroom: any load
  // along the closing axis shoves the object and both pads sideways, the pad force regulation
  // chatters (measured: pad normal forces swinging 50-210 N at 200 N set force) and the object
  // rattles by > 2 mm against the pads at 7-17 N. The 2F-85's fingers are one linkage-coupled
  // mechanism, which such a load cannot move sideways. So for the ramp each pad's opening travel
  // is stopped 0.1 mm behind its stalled position (a stiff joint-limit constraint, restored
  // afterwards); closing, i.e. the force regulation, stays free.
  constexpr double kPadLockBacklash = 1e-4;  // m: below the 2 mm slip distance by 20x
  struct PadLock {
    int joint = -1;
    mjtNum range_low = 0, solref[2] = {0, 0};
  };
  std::vector<PadLock> locks;
  for (int k = 0; k < 2; ++k) {
    if (w.pad_dof[k] < 0) continue;  // the menagerie hand has its own linkage
    PadLock lock;
    lock.joint = m->dof_jntid[w.pad_dof[k]];
    lock.range_low = m->jnt_range[2 * lock.joint];
    lock.solref[0] = m->jnt_solref[mjNREF * lock.joint];
    lock.solref[1] = m->jnt_solref[mjNREF * lock.joint + 1];
    m->jnt_range[2 * lock.joint] = std::max(lock.range_low, d->qpos[w.pad_qpos[k]] - kPadLockBacklash);
    m->jnt_solref[mjNREF * lock.joint] = 0.004;  // as stiff as the pad contacts (notes §3)
    m->jnt_solref[mjNREF * lock.joint + 1] = 1.0;
    locks.push_back(lock);
  }
  const Eigen::Matrix<double, 6, 1> u = direction.normalized();
  const Eigen::Isometry3d start = relative();
  const double dt = m->opt.timestep;
  ProbeDirectionResult r;
  double magnitude = 0;
  mjtNum* xfrc = d->xfrc_applied + 6 * body;
  for (;;) {
    magnitude += o.ramp_rate_n_per_s * dt;
    for (int k = 0; k < 3; ++k) xfrc[k] = magnitude * u[k], xfrc[3 + k] = magnitude * o.torque_length_m * u[3 + k];
    physics_step();
    const Eigen::Isometry3d now = relative();
    const double moved = (now.translation() - start.translation()).norm();
    const double turned = Eigen::AngleAxisd(start.linear().transpose() * now.linear()).angle();
    r.slip_distance_m = moved;
    // Slip: relative motion beyond the thresholds (study: 2 mm, 2 deg). The elastic give of a
    // held pinch (soft contacts, pad lock) is far smaller: measured <= 0.02 mm and <= 0.005 deg
    // up to 99 % of the friction limit along the pad face and about the grasp axis, and
    // 0.3-0.6 mm at 500 N along the locked closing axis. Past the limit the object accelerates
    // with the excess load, so crossing 2 mm adds only ~1-2 % ramp overshoot.
    if (moved > o.slip_distance_m || turned > o.slip_angle_rad) {
      r.magnitude_n = magnitude;
      r.dropped = pad_contacts() == 0;
      break;
    }
    if (magnitude >= o.max_magnitude_n) {
      r.magnitude_n = o.max_magnitude_n;
      r.censored = true;
      break;
    }
  }
  for (int k = 0; k < 6; ++k) xfrc[k] = 0;
  for (const PadLock& lock : locks) {
    m->jnt_range[2 * lock.joint] = lock.range_low;
    m->jnt_solref[mjNREF * lock.joint] = lock.solref[0];
    m->jnt_solref[mjNREF * lock.joint + 1] = lock.solref[1];
  }
  return r;
}

Result<ProbeResult> SimCell::probe_grasp(const GraspHypothesis& grasp, const ProbeOptions& o) {
  if (!world_ || world_->objects.empty()) return Status::error(ErrorCode::InvalidInput, "sim_mujoco probe_grasp: no object in the scene");
  if (!grasp.centre.allFinite() || !std::isfinite(grasp.yaw_rad))
    return Status::error(ErrorCode::InvalidInput, "sim_mujoco probe_grasp: grasp centre/yaw not finite");
  if (!(o.ramp_rate_n_per_s > 0) || !(o.max_magnitude_n > 0) || !(o.slip_distance_m > 0) || !(o.torque_length_m > 0))
    return Status::error(ErrorCode::InvalidInput, "sim_mujoco probe_grasp: ramp_rate, max_magnitude, slip_distance and torque_length must be > 0");
  SimWorld& w = *world_;
  const auto original = take_snapshot();
  const double t_start = w.d->time;
  ProbeResult result;
  // The object to measure: the one nearest the grasp centre (single-object scenes: object 0).
  int target = 0;
  double best = 1e9;
  for (int i = 0; i < object_count(); ++i) {
    if (w.in_bin[static_cast<std::size_t>(i)]) continue;
    const double dist = (object_pose(i).position.head<2>() - grasp.centre.head<2>()).norm();
    if (dist < best) best = dist, target = i;
  }
  const double force = o.grip_force_n > 0 ? o.grip_force_n : gripper_.max_grip_force;
  const double z0 = w.d->xipos[3 * w.object_body[static_cast<std::size_t>(target)] + 2];
  const Pose at_grasp = top_down(grasp.centre, grasp.yaw_rad);
  Pose above = at_grasp;
  above.position.z() += o.lift_height_m;
  Status s = gripper_move(gripper_.max_stroke, 0.1, force);
  if (s.ok()) s = move_tool(top_down(above.position + Vec3(0, 0, 0.05), grasp.yaw_rad), 0.5, 1.5);
  if (s.ok()) s = move_tool(at_grasp, 0.2, 1.0);
  bool lifted = false;
  if (s.ok()) {
    (void)gripper_move(0.0, 0.1, force);
    // Slow lift (0.5 m/s^2 peak): the inertial load stays within 5 % of m g.
    s = move_tool(above, 0.1, 0.5);
    step(o.hold_s);
    const double rise = w.d->xipos[3 * w.object_body[static_cast<std::size_t>(target)] + 2] - z0;
    result.lift_rise_m = rise;
    const auto held = held_objects();
    lifted = s.ok() && std::find(held.begin(), held.end(), target) != held.end();
  }
  result.lifted = lifted;
  if (lifted) {
    const auto lifted_state = take_snapshot();
    const double t_lifted = w.d->time;
    result.sim_seconds = t_lifted - t_start;
    for (const auto& dir : o.directions) {
      restore_snapshot(*lifted_state);
      if (dir.norm() < 1e-12) {
        restore_snapshot(*original);
        return Status::error(ErrorCode::InvalidInput, "sim_mujoco probe_grasp: zero disturbance direction");
      }
      result.directions.push_back(ramp_disturbance(target, dir, o));
      result.sim_seconds += w.d->time - t_lifted;
    }
  } else {
    result.sim_seconds = w.d->time - t_start;
  }
  restore_snapshot(*original);
  return result;
}

}  // namespace pilegrasp::sim
