#include "world.hpp"

#include "menagerie.hpp"

#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <memory>
#include <sstream>

namespace pilegrasp::sim {
namespace {

using Vec3 = Eigen::Vector3d;

struct Num {
  double v;
};
std::ostream& operator<<(std::ostream& o, Num n) { return o << std::setprecision(10) << n.v; }
std::string v3(const Vec3& v) {
  std::ostringstream s;
  s << Num{v.x()} << ' ' << Num{v.y()} << ' ' << Num{v.z()};
  return s.str();
}
std::string quat(const Eigen::Quaterniond& q) {
  std::ostringstream s;
  s << Num{q.w()} << ' ' << Num{q.x()} << ' ' << Num{q.y()} << ' ' << Num{q.z()};
  return s.str();
}
Eigen::Quaterniond quat_of(const Pose& p) { return Eigen::Quaterniond(p.isometry().linear()).normalized(); }
std::string rgba(const Vec3& c, double a = 1.0) {
  std::ostringstream s;
  s << Num{c.x()} << ' ' << Num{c.y()} << ' ' << Num{c.z()} << ' ' << Num{a};
  return s.str();
}

const char* type_name(ObjectPart::Shape s) {
  switch (s) {
    case ObjectPart::Shape::Box: return "box";
    case ObjectPart::Shape::Sphere: return "sphere";
    case ObjectPart::Shape::Capsule: return "capsule";
    case ObjectPart::Shape::Cylinder: return "cylinder";
    case ObjectPart::Shape::Ellipsoid: return "ellipsoid";
    case ObjectPart::Shape::ConvexMesh: return "mesh";
  }
  return "box";
}

void wall_box(std::ostream& x, const std::string& name, const Vec3& pos, const Vec3& half, const Vec3& colour) {
  x << "    <geom name=\"" << name << "\" type=\"box\" pos=\"" << v3(pos) << "\" size=\"" << v3(half) << "\" rgba=\""
    << rgba(colour) << "\" group=\"0\"/>\n";
}

void square_walls(std::ostream& x, const std::string& prefix, const Eigen::Vector2d& centre, double inner, double height,
                  const Vec3& colour) {
  const double t = 0.01, h = height / 2, o = inner / 2 + t;
  wall_box(x, prefix + "0", {centre.x() + o, centre.y(), h}, {t, o + t, h}, colour);
  wall_box(x, prefix + "1", {centre.x() - o, centre.y(), h}, {t, o + t, h}, colour);
  wall_box(x, prefix + "2", {centre.x(), centre.y() + o, h}, {o - t, t, h}, colour);
  wall_box(x, prefix + "3", {centre.x(), centre.y() - o, h}, {o - t, t, h}, colour);
}

}  // namespace

SimWorld::~SimWorld() {
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
}

std::string build_world_xml(const CellSettings& s, const GripperDescription& g, const WorldLayout& layout) {
  const bool menagerie = layout.hand.kind == HandModelSettings::Kind::Menagerie;
  MenagerieSections hand;
  if (menagerie) hand = read_menagerie_2f85(layout.hand.menagerie_xml);
  std::ostringstream x;
  // The menagerie meshes are found through an absolute meshdir (an absolute mesh path is safe in
  // 2.2.2, an absolute <include> is not: notes G3); our own meshes are inline vertices.
  x << "<mujoco model=\"pilegrasp_cell\">\n"
    << "  <compiler autolimits=\"true\" angle=\"radian\"" << (menagerie ? " meshdir=\"" + hand.mesh_dir + "\"" : "") << "/>\n"
    // Elliptic cones: slip at 2 mu F = m g within ~2 % (notes); pyramidal is far off.
    << "  <option timestep=\"" << Num{s.timestep} << "\" cone=\"elliptic\" impratio=\"10\" noslip_iterations=\"0\" iterations=\"30\" tolerance=\"1e-6\"/>\n"
    << "  <size nstack=\"1000000\" njmax=\"3000\" nconmax=\"800\"/>\n"
    << "  <default>\n"
    << "    <default class=\"obj\"><geom condim=\"4\" solref=\"0.005 1\" group=\"1\"/></default>\n"
    << "    <default class=\"pad\"><geom type=\"box\" condim=\"4\" priority=\"1\" friction=\"" << Num{g.friction_coefficient}
    << ' ' << Num{g.moment_friction_coefficient} << " 0.0001\" solref=\"0.004 1\" solimp=\"0.95 0.99 0.001\" group=\"2\"/></default>\n"
    << "    <default class=\"hand\"><geom condim=\"3\" friction=\"0.3 0.005 0.0001\" group=\"2\"/></default>\n";
  if (menagerie) x << hand.defaults << "\n";
  x << "  </default>\n";
  // Meshes: vertices only, so MuJoCo builds (and collides) each part's convex hull.
  x << "  <asset>\n";
  for (std::size_t i = 0; i < layout.objects.size(); ++i) {
    const auto& parts = layout.objects[i].parts;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      if (parts[k].shape != ObjectPart::Shape::ConvexMesh) continue;
      x << "    <mesh name=\"m_" << i << '_' << k << "\" vertex=\"";
      for (const auto& v : parts[k].vertices) x << v3(v) << ' ';
      x << "\"/>\n";
    }
  }
  if (menagerie) x << hand.assets << "\n";
  x << "  </asset>\n  <worldbody>\n";
  // The table is a plane (a thin box lets objects sink through under load: notes §2).
  x << "    <geom name=\"table\" type=\"plane\" size=\"2 2 0.01\" rgba=\"" << rgba(s.table_colour)
    << "\" condim=\"6\" friction=\"1 0.005 0.001\" group=\"0\"/>\n";
  square_walls(x, "bin_wall_", s.bin_centre, s.bin_size, s.bin_wall_height, {0.85, 0.85, 0.85});
  if (layout.drop_box) square_walls(x, "drop_wall_", layout.drop_centre, s.drop_box_size, layout.drop_wall_height, {1, 1, 1});

  // Hand: TCP frame (z = approach, x = closing), free-jointed and welded to the mocap target.
  // A hand that is a child of a mocap body cannot lift anything in 2.2.2 (notes G8).
  const Vec3 hp = layout.hand_pose.position;
  const std::string hq = quat(quat_of(layout.hand_pose));
  const double c = s.tcp_above_tips, depth = g.finger_depth, thick = g.finger_thickness, width = g.finger_width;
  const double open = g.max_stroke;
  const double pad_range = std::max(0.0, (g.max_stroke - g.min_stroke) / 2);
  const double finger_z = c - depth - 0.015, palm_z = c - depth - 0.03 - 0.015, coupling_z = palm_z - 0.015 - 0.03;
  x << "    <body name=\"tcp_target\" mocap=\"true\" pos=\"" << v3(hp) << "\" quat=\"" << hq << "\"/>\n"
    << "    <body name=\"hand\" pos=\"" << v3(hp) << "\" quat=\"" << hq << "\">\n"
    << "      <freejoint name=\"hand_free\"/>\n";
  if (menagerie) {
    // The 2F-85 base_mount frame already has z along the fingers (the approach) and its pads
    // closing along x. The mount is shifted along z after compiling so that the open pad tips
    // sit tcp_above_tips below the TCP (compile_world).
    // The free body itself needs some inertia (2.2.2 rejects a massless moving body).
    x << "      <inertial pos=\"0 0 0\" mass=\"0.01\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n";
    x << "      <body name=\"menagerie_mount\" pos=\"0 0 0\">\n" << hand.worldbody << "\n      </body>\n";
  } else {
    x << "      <geom name=\"hand_palm\" class=\"hand\" type=\"box\" pos=\"0 0 " << Num{palm_z} << "\" size=\""
      << Num{open / 2 + thick + 0.005} << " 0.03 0.015\" mass=\"0.6\" rgba=\"0.15 0.15 0.15 1\"/>\n"
      << "      <geom name=\"hand_coupling\" class=\"hand\" type=\"cylinder\" pos=\"0 0 " << Num{coupling_z}
      << "\" size=\"0.04 0.03\" mass=\"0.3\" rgba=\"0.3 0.3 0.32 1\"/>\n";
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? -1.0 : 1.0;
      const char* name = side == 0 ? "pad_left" : "pad_right";
      x << "      <body name=\"" << name << "\" pos=\"" << Num{sign * (open / 2 + thick / 2)} << " 0 0\">\n"
        << "        <joint name=\"" << name << "_slide\" type=\"slide\" axis=\"" << Num{-sign} << " 0 0\" range=\"0 "
        << Num{pad_range} << "\" damping=\"50\"/>\n"
        << "        <geom name=\"" << name << "_pad\" class=\"pad\" pos=\"0 0 " << Num{c - depth / 2} << "\" size=\""
        << Num{thick / 2} << ' ' << Num{width / 2} << ' ' << Num{depth / 2} << "\" mass=\"0.04\" rgba=\"0.2 0.2 0.2 1\"/>\n"
        << "        <geom name=\"" << name << "_finger\" class=\"hand\" type=\"box\" pos=\"0 0 " << Num{finger_z} << "\" size=\""
        << Num{thick / 2} << ' ' << Num{width / 2} << " 0.015\" mass=\"0.03\" rgba=\"0.4 0.4 0.42 1\"/>\n"
        << "      </body>\n";
    }
  }
  x << "    </body>\n";

  for (std::size_t i = 0; i < layout.objects.size(); ++i) {
    const ObjectSpec& o = layout.objects[i];
    x << "    <body name=\"obj_" << i << "\" pos=\"" << v3(layout.poses[i].position) << "\" quat=\""
      << quat(quat_of(layout.poses[i])) << "\">\n      <freejoint/>\n";
    for (std::size_t k = 0; k < o.parts.size(); ++k) {
      const ObjectPart& p = o.parts[k];
      x << "      <geom name=\"obj_" << i << "_g_" << k << "\" class=\"obj\" type=\"" << type_name(p.shape) << "\"";
      if (p.shape == ObjectPart::Shape::ConvexMesh) {
        x << " mesh=\"m_" << i << '_' << k << "\"";
      } else {
        Vec3 size = p.size;
        const int n = p.shape == ObjectPart::Shape::Sphere ? 1 : (p.shape == ObjectPart::Shape::Capsule || p.shape == ObjectPart::Shape::Cylinder) ? 2 : 3;
        x << " size=\"" << Num{size.x()};
        if (n >= 2) x << ' ' << Num{size.y()};
        if (n >= 3) x << ' ' << Num{size.z()};
        x << "\"";
      }
      x << " pos=\"" << v3(p.position) << "\" quat=\"" << quat(p.orientation) << "\" rgba=\"" << rgba(p.colour)
        << "\" friction=\"" << Num{o.friction} << ' ' << Num{o.torsional_friction} << " 0.0001\"/>\n";
    }
    x << "    </body>\n";
  }
  x << "  </worldbody>\n";
  if (menagerie) x << "  <contact>" << hand.contact << "</contact>\n  <tendon>" << hand.tendon << "</tendon>\n";
  // Weld solref 0.005: 0.5 mm sag with a 0.3 kg load (notes §1).
  x << "  <equality><weld body1=\"tcp_target\" body2=\"hand\" solref=\"0.005 1\"/>" << (menagerie ? hand.equality : "")
    << "</equality>\n"
    << "  <actuator>\n";
  if (menagerie) {
    x << hand.actuator << "\n";
  } else {
    const double max_force = g.max_grip_force * 1.5 + 50;
    for (const char* name : {"pad_left", "pad_right"})
      x << "    <motor name=\"" << name << "_drive\" joint=\"" << name << "_slide\" ctrlrange=\"" << Num{-max_force} << ' '
        << Num{max_force} << "\"/>\n";
  }
  x << "  </actuator>\n</mujoco>\n";
  return x.str();
}

namespace {

void geom_local_bounds(const mjModel* m, int g, Vec3& lo, Vec3& hi) {
  const mjtNum* sz = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE: lo = -Vec3::Constant(sz[0]); break;
    case mjGEOM_CAPSULE: lo = -Vec3(sz[0], sz[0], sz[0] + sz[1]); break;
    case mjGEOM_CYLINDER: lo = -Vec3(sz[0], sz[0], sz[1]); break;
    case mjGEOM_ELLIPSOID:
    case mjGEOM_BOX: lo = -Vec3(sz[0], sz[1], sz[2]); break;
    case mjGEOM_MESH: {
      const int mesh = m->geom_dataid[g];
      const int adr = m->mesh_vertadr[mesh], n = m->mesh_vertnum[mesh];
      lo = Vec3::Constant(1e9);
      hi = Vec3::Constant(-1e9);
      for (int i = 0; i < n; ++i) {
        const float* v = m->mesh_vert + 3 * (adr + i);
        const Vec3 p(v[0], v[1], v[2]);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      return;
    }
    default: lo = -Vec3::Constant(m->geom_rbound[g]); break;
  }
  hi = -lo;
}

}  // namespace

double pad_gap(const SimWorld& w) {
  const mjModel* m = w.m;
  const mjData* d = w.d;
  const mjtNum* hm = d->xmat + 9 * w.hand_body;
  const Vec3 axis(hm[0], hm[3], hm[6]);  // hand x (closing axis) in the world
  // Inner faces: the largest x reached by the left (-x) pad, the smallest by the right one.
  double inner[2] = {-1e9, 1e9};
  for (int side = 0; side < 2; ++side)
    for (int gi : w.pad_geoms[side]) {
      const mjtNum* gm = d->geom_xmat + 9 * gi;
      const mjtNum* sz = m->geom_size + 3 * gi;
      const Vec3 centre(d->geom_xpos[3 * gi], d->geom_xpos[3 * gi + 1], d->geom_xpos[3 * gi + 2]);
      double extent = 0;
      for (int k = 0; k < 3; ++k) extent += std::abs(gm[k] * axis.x() + gm[3 + k] * axis.y() + gm[6 + k] * axis.z()) * sz[k];
      const double c = centre.dot(axis) - Vec3(d->xpos[3 * w.hand_body], d->xpos[3 * w.hand_body + 1], d->xpos[3 * w.hand_body + 2]).dot(axis);
      inner[side] = side == 0 ? std::max(inner[side], c + extent) : std::min(inner[side], c - extent);
    }
  return inner[1] - inner[0];
}

namespace {

void setup_menagerie(SimWorld& w, const CellSettings& s, const GripperDescription& g, const std::string& file) {
  mjModel* m = w.m;
  mjData* d = w.d;
  auto need = [&](mjtObj type, const char* name) {
    const int i = mj_name2id(m, type, name);
    if (i < 0) throw InputError("sim_2f85: the menagerie model '" + file + "' has no '" + name + "'");
    return i;
  };
  w.menagerie_act = need(mjOBJ_ACTUATOR, "fingers_actuator");
  const char* drivers[2] = {"left_driver_joint", "right_driver_joint"};
  for (int k = 0; k < 2; ++k) {
    const int j = need(mjOBJ_JOINT, drivers[k]);
    w.driver_qpos[k] = m->jnt_qposadr[j];
    w.driver_dof[k] = m->jnt_dofadr[j];
  }
  w.pinch_site = need(mjOBJ_SITE, "pinch");
  const int mount = need(mjOBJ_BODY, "menagerie_mount");
  // Pads: the box geoms (the silicone pad meshes are visual only). The description's friction
  // is the pads' (they have contact priority); condim 4 adds the torsional friction a pinch of
  // a single-contact (mesh) part needs (notes §3).
  std::vector<int> pads;
  for (const char* name : {"left_pad1", "left_pad2", "right_pad1", "right_pad2"}) {
    const int gi = need(mjOBJ_GEOM, name);
    m->geom_friction[3 * gi] = g.friction_coefficient;
    m->geom_friction[3 * gi + 1] = g.moment_friction_coefficient;
    m->geom_friction[3 * gi + 2] = 0.0001;
    m->geom_condim[gi] = 4;
    pads.push_back(gi);
  }
  // Open (qpos0 = ctrl 0): sort the pads by side of the hand's closing axis and find how far
  // the tips reach along the approach; then shift the mount so the tips sit tcp_above_tips
  // below the TCP, the cell's tool convention (the pinch site stays on the hand's z axis).
  mj_kinematics(m, d);
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> hand_r(d->xmat + 9 * w.hand_body);
  const Vec3 hand_p(d->xpos[3 * w.hand_body], d->xpos[3 * w.hand_body + 1], d->xpos[3 * w.hand_body + 2]);
  double tip = -1e9;
  for (int gi : pads) {
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> gr(d->geom_xmat + 9 * gi);
    const Vec3 gp(d->geom_xpos[3 * gi], d->geom_xpos[3 * gi + 1], d->geom_xpos[3 * gi + 2]);
    const Vec3 local = hand_r.transpose() * (gp - hand_p);
    w.pad_geoms[local.x() < 0 ? 0 : 1].push_back(gi);
    const Eigen::Matrix3d in_hand = hand_r.transpose() * gr;
    double reach = 0;
    for (int k = 0; k < 3; ++k) reach += std::abs(in_hand(2, k)) * m->geom_size[3 * gi + k];
    tip = std::max(tip, local.z() + reach);
  }
  if (w.pad_geoms[0].empty() || w.pad_geoms[1].empty())
    throw InputError("sim_2f85: the menagerie model '" + file + "' has its pads on one side of the closing axis");
  const Vec3 pinch = hand_r.transpose() * (Vec3(d->site_xpos[3 * w.pinch_site], d->site_xpos[3 * w.pinch_site + 1],
                                                d->site_xpos[3 * w.pinch_site + 2]) - hand_p);
  w.tips_below_pinch = tip - pinch.z();
  m->body_pos[3 * mount + 2] += s.tcp_above_tips - tip;
  mj_kinematics(m, d);
  w.open_gap = pad_gap(w);
  if (!(w.open_gap > 0.01)) throw InputError("sim_2f85: the menagerie 2F-85 opens to only " + std::to_string(w.open_gap) + " m");
  w.grip_force = std::min(20.0, g.max_grip_force);
  m->actuator_forcerange[2 * w.menagerie_act + 1] = w.grip_force / kMenagerieNewtonsPerForcerange;
}

/// MuJoCo's warnings go to stderr, where the host's logs go: its default handler prints them on
/// stdout (which `--json` output must own) and appends them to MUJOCO_LOG.TXT in the working
/// directory. Installed with the first world unless the process set its own; removed when this
/// library unloads, so that MuJoCo never calls into unloaded code.
void warnings_to_stderr(const char* message) { std::fprintf(stderr, "[warning] MuJoCo: %s\n", message); }
struct WarningHandler {
  WarningHandler() {
    if (!mju_user_warning) mju_user_warning = warnings_to_stderr;
  }
  ~WarningHandler() {
    if (mju_user_warning == warnings_to_stderr) mju_user_warning = nullptr;
  }
};

}  // namespace

std::unique_ptr<SimWorld> compile_world(const std::string& xml, const CellSettings& s, const GripperDescription& g,
                                        const WorldLayout& layout) {
  static const WarningHandler warning_handler;  // (thread-safe static initialisation)
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "pilegrasp_cell.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
    throw InputError("sim_mujoco: cannot create the virtual model file");
  const int index = mj_findFileVFS(vfs.get(), file);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(file, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m) throw InputError(std::string("sim_mujoco: MuJoCo rejected the generated world: ") + error);
  auto w = std::make_unique<SimWorld>();
  w->m = m;
  w->d = mj_makeData(m);
  w->objects = layout.objects;

  auto id = [&](mjtObj type, const std::string& name) {
    const int i = mj_name2id(m, type, name.c_str());
    if (i < 0) throw InputError("sim_mujoco: generated world lacks '" + name + "'");
    return i;
  };
  // Object masses: the compiler used density 1000 over each object's parts; scale body mass and
  // inertia to the object's mass (or to its density for meshes without one).
  for (std::size_t i = 0; i < layout.objects.size(); ++i) {
    const int b = id(mjOBJ_BODY, "obj_" + std::to_string(i));
    const int j = m->body_jntadr[b];
    w->object_body.push_back(b);
    w->object_qpos.push_back(m->jnt_qposadr[j]);
    w->object_dof.push_back(m->jnt_dofadr[j]);
    const double target = layout.objects[i].mass > 0 ? layout.objects[i].mass : m->body_mass[b] * (-layout.objects[i].mass / 1000.0);
    const double scale = target / m->body_mass[b];
    m->body_mass[b] *= scale;
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * b + k] *= scale;
    w->objects[i].mass = target;
  }
  w->in_bin.assign(layout.objects.size(), 0);
  w->table_geom = id(mjOBJ_GEOM, "table");
  w->hand_body = id(mjOBJ_BODY, "hand");
  w->mocap_id = m->body_mocapid[id(mjOBJ_BODY, "tcp_target")];
  w->menagerie = layout.hand.kind == HandModelSettings::Kind::Menagerie;
  if (!w->menagerie) {
    const char* pads[2] = {"pad_left", "pad_right"};
    for (int k = 0; k < 2; ++k) {
      const int j = id(mjOBJ_JOINT, std::string(pads[k]) + "_slide");
      w->pad_qpos[k] = m->jnt_qposadr[j];
      w->pad_dof[k] = m->jnt_dofadr[j];
      w->pad_act[k] = id(mjOBJ_ACTUATOR, std::string(pads[k]) + "_drive");
      w->pad_geoms[k] = {id(mjOBJ_GEOM, std::string(pads[k]) + "_pad")};
    }
    w->pad_range = std::max(0.0, (g.max_stroke - g.min_stroke) / 2);
  } else {
    setup_menagerie(*w, s, g, layout.hand.menagerie_xml);
  }
  // mj_setConst leaves qpos at qpos_spring: reset afterwards (notes G5; in the 2F-85 the
  // spring links would start at springref 2.62 rad and the linkage snap shut).
  mj_setConst(m, w->d);
  mj_resetData(m, w->d);

  w->look.resize(static_cast<std::size_t>(m->ngeom));
  for (int gi = 0; gi < m->ngeom; ++gi) {
    GeomLook& look = w->look[static_cast<std::size_t>(gi)];
    const char* raw = mj_id2name(m, mjOBJ_GEOM, gi);
    const std::string name = raw ? raw : "";
    const float* c = m->geom_rgba + 4 * gi;
    look.colour = look.colour2 = Vec3(c[0], c[1], c[2]);
    geom_local_bounds(m, gi, look.local_min, look.local_max);
    if (name.rfind("obj_", 0) == 0) {
      const auto sep = name.find("_g_");
      const int i = std::stoi(name.substr(4, sep - 4));
      const int k = std::stoi(name.substr(sep + 3));
      const ObjectPart& p = layout.objects[static_cast<std::size_t>(i)].parts[static_cast<std::size_t>(k)];
      look.colour = p.colour;
      look.colour2 = p.colour2;
      look.pattern = p.pattern;
      look.period = p.pattern_period;
      look.object_id = i;
    } else if (m->geom_bodyid[gi] != 0) {
      look.object_id = -2;  // the hand (and its pads)
      w->hand_geoms.push_back(gi);
      // The 2F-85 has a visual twin (group 2) of each collision mesh (group 3): draw one.
      if (w->menagerie) look.drawn = m->geom_group[gi] == 2;
    } else if (name.rfind("drop_wall_", 0) == 0) {
      look.drawn = false;  // the pile is dropped from this box; a camera never sees it
      w->drop_wall_geoms.push_back(gi);
    } else if (name == "table") {
      look.drawn = false;  // drawn analytically
    }
  }

  // Gripper open, holding its opening.
  for (int k = 0; k < 2; ++k) w->pad_ref[k] = w->pad_target[k] = 0.0;
  w->ctrl_ref = w->ctrl_target = 0.0;
  w->grip_force = std::min(20.0, g.max_grip_force);
  mj_forward(m, w->d);
  return w;
}

}  // namespace pilegrasp::sim
