#include <catch2/catch.hpp>
#include <pilegrasp/sim/sim_devices.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include <optional>

using namespace pilegrasp;
using namespace pilegrasp::sim;

namespace {

constexpr double kPi = 3.141592653589793;

std::unique_ptr<SimCell> make_cell(std::uint64_t seed, const std::string& objects = "paper11") {
  auto cell = std::make_unique<SimCell>();
  Parameters p = Parameters::defaults(SimCell::schema());
  p.set("objects", objects);
  PluginContext ctx;
  ctx.instance_name = "test.cell";
  ctx.seed = seed;
  cell->configure(p, ctx);
  return cell;
}

Pose top_down(const Eigen::Vector3d& p, double yaw = 0.0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX())).toRotationMatrix();
  t.translation() = p;
  return Pose::from_isometry(t);
}

Pose at(double x, double y, double z) {
  Pose p;
  p.position = Eigen::Vector3d(x, y, z);
  return p;
}

/// Open, approach from above, descend to `grasp` (TCP), close with `force`, lift 15 cm.
std::vector<int> pinch_and_lift(SimCell& cell, const Eigen::Vector3d& grasp, double yaw, double force) {
  REQUIRE(cell.gripper_move(0.085, 0.1, force).ok());
  REQUIRE(cell.move_tool(top_down({grasp.x(), grasp.y(), 0.15}, yaw), 0.5, 1.5).ok());
  REQUIRE(cell.move_tool(top_down(grasp, yaw), 0.2, 1.0).ok());
  REQUIRE(cell.gripper_move(0.0, 0.1, force).ok());
  // Slow lift (0.1 m/s^2): the inertial load stays within 1 % of m g.
  REQUIRE(cell.move_tool(top_down({grasp.x(), grasp.y(), grasp.z() + 0.15}, yaw), 0.1, 0.1).ok());
  cell.step(0.3);
  return cell.ground_truth()->lifted_last_attempt;
}

}  // namespace

TEST_CASE("UR5 analytic IK inverts the DH forward kinematics", "[sim][ur5]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    JointVector q;
    for (auto& v : q) v = angle(rng);
    const auto solutions = ur5_inverse(ur5_forward(q));
    for (const auto& s : solutions) REQUIRE((ur5_forward(s).matrix() - ur5_forward(q).matrix()).norm() < 1e-6);
    const Eigen::Isometry3d flange = ur5_forward(q);
    const Eigen::Vector3d wrist = flange.translation() - Ur5Dh{}.d6 * flange.linear().col(2);
    // Configurations inside the singularity margins are refused by design.
    if (std::abs(std::sin(q[4])) < 0.06 || std::abs(std::sin(q[2])) < 0.06 || wrist.head<2>().norm() < Ur5Dh{}.d4 + 0.011) continue;
    bool found = false;
    for (const auto& s : solutions) {
      double d = 0;
      for (int k = 0; k < 6; ++k) d += std::pow(std::remainder(s[k] - q[k], 2 * kPi), 2);
      found = found || d < 1e-10;
    }
    CHECK(found);
    ++checked;
  }
  CHECK(checked > 200);
}

TEST_CASE("ur5_has_solution answers as ur5_inverse does, near limits and singularities too", "[sim][ur5]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Ur5Limits narrow;  // +-2 rad: the joint-limit test then drops some branches
  narrow.joint_min = -2.0;
  narrow.joint_max = 2.0;
  int reachable = 0, unreachable = 0, some_branches_dropped = 0, edge_reachable = 0, edge_unreachable = 0;
  int clear_of_margins = 0;
  for (int i = 0; i < 4000; ++i) {
    Eigen::Isometry3d flange = Eigen::Isometry3d::Identity();
    if (i % 2 == 0) {
      JointVector q;
      for (auto& v : q) v = 3.0 * unit(rng);
      // Every third configuration sits at the edge of a singularity margin (0.05).
      if (i % 6 == 0) q[4] = (i % 12 == 0 ? kPi : 0.0) + 0.05 + 0.01 * unit(rng);  // wrist
      if (i % 6 == 2) q[2] = 0.05 + 0.02 * unit(rng);                                // elbow stretched
      flange = ur5_forward(q);
      const Eigen::Vector3d wrist = flange.translation() - Ur5Dh{}.d6 * flange.linear().col(2);
      // Clear of every margin: reachable by construction (this also holds the IK's skip of
      // far poses to the true edge of reach, which the stretched elbows reach out to).
      if (std::abs(std::sin(q[4])) > 0.051 && std::abs(std::sin(q[2])) > 0.051 && wrist.head<2>().norm() > Ur5Dh{}.d4 + 0.011) {
        REQUIRE(ur5_has_solution(flange));
        ++clear_of_margins;
      }
      if (i % 6 == 4) {  // wrist centre at the shoulder-offset margin from the base z axis
        const Eigen::Vector2d radial = wrist.head<2>().normalized();
        const double target = Ur5Dh{}.d4 + 0.01 + 0.002 * unit(rng);
        flange.translation().head<2>() += (target - wrist.head<2>().norm()) * radial;
      }
    } else if (i % 4 == 1) {  // any orientation anywhere within 1.2 m: far poses are out of reach
      flange.linear() = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized().toRotationMatrix();
      flange.translation() = Eigen::Vector3d(1.2 * unit(rng), 1.2 * unit(rng), 0.1 + 0.8 * unit(rng));
    } else {  // wrist centre 0.86 .. 0.96 m from the shoulder: the edge of reach (0.92 m) and the
              // distance (0.937 m) beyond which the IK skips its branches
      flange.linear() = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized().toRotationMatrix();
      const Eigen::Vector3d wrist = Eigen::Vector3d(0, 0, Ur5Dh{}.d1) + (0.91 + 0.05 * unit(rng)) *
                                    Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
      flange.translation() = wrist + Ur5Dh{}.d6 * flange.linear().col(2);
    }
    for (const Ur5Limits& limits : {Ur5Limits{}, narrow}) {
      const auto solutions = ur5_inverse(flange, limits);
      const bool has = ur5_has_solution(flange, limits);
      REQUIRE(has == !solutions.empty());
      (has ? reachable : unreachable)++;
      if (has && solutions.size() < 8) ++some_branches_dropped;
      if (i % 4 == 3) (has ? edge_reachable : edge_unreachable)++;
    }
  }
  CHECK(reachable > 1000);
  CHECK(unreachable > 1000);
  CHECK(some_branches_dropped > 500);
  CHECK(edge_reachable > 20);
  CHECK(edge_unreachable > 500);
  CHECK(clear_of_margins > 1000);
}

TEST_CASE("SimCell::reachable agrees with reach_problem", "[sim][ur5]") {
  auto cell = make_cell(1, "random:1");
  int reachable = 0, unreachable = 0;
  for (double x = -0.4; x <= 0.8; x += 0.05)
    for (double y = -0.6; y <= 0.6; y += 0.1)
      for (double z : {0.005, 0.3, 0.7})
        for (double yaw = 0; yaw < kPi; yaw += kPi / 9) {
          const Pose tool = top_down({x, y, z}, yaw);
          const bool ok = cell->reachable(tool);
          REQUIRE(ok == cell->reach_problem(tool).empty());
          (ok ? reachable : unreachable)++;
        }
  CHECK(reachable > 500);
  CHECK(unreachable > 500);
  Pose not_finite = top_down({0.0, 0.0, 0.02});
  not_finite.position.x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(cell->reachable(not_finite));
  CHECK(cell->reach_problem(not_finite) == "target is not finite");
}

TEST_CASE("workspace and bin are reachable, a far grasp is refused", "[sim][ur5]") {
  auto cell = make_cell(1, "random:1");
  for (double x : {-0.25, 0.25})
    for (double y : {-0.25, 0.25}) CHECK(cell->reachable(top_down({x, y, 0.02})));
  CHECK(cell->reachable(top_down(*cell->bin_position())));
  const Pose far = top_down({0.75, 0.0, 0.02});  // 1.2 m from the base: beyond the UR5's 0.85 m
  CHECK_FALSE(cell->reachable(far));
  const Status s = cell->move_tool(far, 0.25, 1.0);
  CHECK(s.code == ErrorCode::InvalidInput);
  CHECK(s.message.find("inverse-kinematics") != std::string::npos);
}

TEST_CASE("a centred pinch lifts a box; below the friction limit it slips", "[sim][physics]") {
  const double mass = 0.3, mu = GripperDescription{}.friction_coefficient, g = 9.81;
  const double limit = mass * g / (2 * mu);  // Coulomb: 2 mu F = m g
  auto cell = make_cell(1, "random:1");
  const ObjectSpec box = box_object("box", {0.025, 0.025, 0.025}, mass, 0.5, {0.8, 0.1, 0.1});
  SECTION("enough force lifts it") {
    cell->load_scene({{box, at(0, 0, 0.025)}}, 0.3);
    // 1.3x the Coulomb limit: the notes measured the elliptic-cone threshold within ~2 %.
    const auto lifted = pinch_and_lift(*cell, {0, 0, 0.025}, 0.0, 1.3 * limit);
    REQUIRE(lifted == std::vector<int>{0});
    CHECK(cell->object_pose(0).position.z() > 0.16);
    CHECK(cell->gripper_state().object_detected);
  }
  SECTION("mu 2F < m g slips") {
    cell->load_scene({{box, at(0, 0, 0.025)}}, 0.3);
    const auto lifted = pinch_and_lift(*cell, {0, 0, 0.025}, 0.0, 0.75 * limit);
    CHECK(lifted.empty());
    CHECK(cell->object_pose(0).position.z() < 0.05);
  }
}

TEST_CASE("two boxes side by side pinched together give a double grasp", "[sim][physics]") {
  auto cell = make_cell(1, "random:1");
  const ObjectSpec a = box_object("a", {0.015, 0.025, 0.025}, 0.1, 0.6, {0.8, 0.1, 0.1});
  const ObjectSpec b = box_object("b", {0.015, 0.025, 0.025}, 0.1, 0.6, {0.1, 0.1, 0.8});
  cell->load_scene({{a, at(-0.0155, 0, 0.025)}, {b, at(0.0155, 0, 0.025)}}, 0.3);
  auto lifted = pinch_and_lift(*cell, {0, 0, 0.025}, 0.0, 40.0);
  std::sort(lifted.begin(), lifted.end());
  CHECK(lifted == std::vector<int>{0, 1});
  // Into the bin: both leave the scene.
  REQUIRE(cell->move_tool(top_down(*cell->bin_position()), 0.5, 1.5).ok());
  REQUIRE(cell->gripper_move(0.085, 0.1, 40).ok());
  cell->step(0.5);
  CHECK(cell->object_in_bin(0));
  CHECK(cell->object_in_bin(1));
  CHECK(cell->ground_truth()->objects_in_workspace.empty());
  CHECK(cell->ground_truth()->lifted_last_attempt.size() == 2);
}

TEST_CASE("pressing down on an object triggers a protective stop", "[sim][ur5]") {
  auto cell = make_cell(1, "random:1");
  const ObjectSpec box = box_object("box", {0.05, 0.05, 0.04}, 0.5, 0.6, {0.8, 0.1, 0.1});
  cell->load_scene({{box, at(0, 0, 0.04)}}, 0.3);
  REQUIRE(cell->move_tool(top_down({0, 0.0, 0.2}), 0.5, 1.5).ok());
  const Status s = cell->move_tool(top_down({0, 0.0, 0.03}), 0.1, 1.0);  // pads land on the 8 cm top
  CHECK(s.code == ErrorCode::DeviceFault);
  CHECK(cell->arm_snapshot().mode == "protective_stop");
  CHECK(cell->move_tool(top_down({0, 0.0, 0.2}), 0.5, 1.5).ok());
}

TEST_CASE("the same seed gives the same pile, bit for bit", "[sim][pile]") {
  auto a = make_cell(42);
  auto b = make_cell(42);
  REQUIRE(a->object_count() == 11);
  REQUIRE(a->object_count() == b->object_count());
  for (int i = 0; i < a->object_count(); ++i) {
    const Pose pa = a->object_pose(i), pb = b->object_pose(i);
    CHECK(std::memcmp(pa.position.data(), pb.position.data(), sizeof(double) * 3) == 0);
    CHECK(std::memcmp(pa.rotation.data(), pb.rotation.data(), sizeof(double) * 3) == 0);
  }
  REQUIRE(b->reset(43).ok());
  double moved = 0;
  for (int i = 0; i < a->object_count(); ++i) moved += (a->object_pose(i).position - b->object_pose(i).position).norm();
  CHECK(moved > 0.05);
  // The settled pile lies on the table: nothing below it, nothing still in the air above 20 cm.
  for (int i = 0; i < b->object_count(); ++i) {
    CHECK(b->object_pose(i).position.z() > -0.005);
    CHECK(b->object_pose(i).position.z() < 0.2);
  }
  const auto gt = b->ground_truth();
  CHECK(gt->objects_in_workspace.size() + gt->objects_out_of_workspace.size() == 11);
  // object_at finds an object at its own centre when it is on top there.
  int hits = 0;
  for (int id : gt->objects_in_workspace) {
    const auto p = b->object_pose(id).position;
    if (gt->object_at(p.x(), p.y())) ++hits;
  }
  CHECK(hits > 0);
  CHECK_FALSE(gt->object_at(0.24, 0.24 + 0.5).has_value());
}

TEST_CASE("a pile whose drop MuJoCo reset as unstable is dropped again", "[sim][pile]") {
  // A non-finite or huge acceleration makes MuJoCo reset the whole state to the model's initial
  // one (its auto-reset): the objects fall again from their spawn poses, without the drop box's
  // walls once they are gone, which is not the pile drawn. Find a seed whose first drop does it.
  Parameters first_drop = Parameters::defaults(SimCell::schema());
  first_drop.set("max_pile_redraws", std::int64_t{0});
  std::optional<std::uint64_t> unstable_seed;
  int stable_with_resets = 0, unstable_resets = 0;
  std::string unstable_where;
  // MuJoCo's warning about it must not reach stdout (which --json output owns): stdout goes to
  // a file meanwhile, and is read back.
  std::FILE* captured = std::tmpfile();
  REQUIRE(captured);
  std::fflush(stdout);
  const int saved_stdout = ::dup(1);
  ::dup2(::fileno(captured), 1);
  for (std::uint64_t seed = 1; seed <= 40 && !unstable_seed; ++seed) {
    SimCell cell;
    PluginContext ctx;
    ctx.instance_name = "test.cell";
    ctx.seed = seed;
    cell.configure(first_drop, ctx);
    if (cell.last_pile_unstable().empty()) {
      stable_with_resets += cell.unstable_resets() != 0;
      continue;
    }
    unstable_resets = cell.unstable_resets();
    unstable_where = cell.last_pile_unstable();
    unstable_seed = seed;
  }
  std::fflush(stdout);
  ::dup2(saved_stdout, 1);
  ::close(saved_stdout);
  std::string out;
  std::rewind(captured);
  for (int c; (c = std::fgetc(captured)) != EOF;) out.push_back(static_cast<char>(c));
  std::fclose(captured);
  REQUIRE(unstable_seed);
  CHECK(stable_with_resets == 0);
  CHECK(unstable_resets > 0);
  CHECK(unstable_where.find("body obj_") != std::string::npos);  // names the body
  CHECK(out.find("QACC") == std::string::npos);
  // With redraws (the default), the kept pile's drop ran without a reset, reproducibly.
  auto a = make_cell(*unstable_seed), b = make_cell(*unstable_seed);
  CHECK(a->last_pile_redraws() > 0);
  CHECK(a->last_pile_unstable().empty());
  CHECK(a->unstable_resets() == 0);
  REQUIRE(a->last_pile_redraws() == b->last_pile_redraws());
  for (int i = 0; i < a->object_count(); ++i)
    CHECK(std::memcmp(a->object_pose(i).position.data(), b->object_pose(i).position.data(), sizeof(double) * 3) == 0);
}

TEST_CASE("a pile with an object thrown past the workspace edge is dropped again", "[sim][pile]") {
  // §5.1: a trial's pile lies in the workspace. Find a seed whose first drop throws an object
  // out (round objects roll); the redrawn pile must lie inside and be reproducible.
  std::optional<std::uint64_t> redrawn_seed;
  for (std::uint64_t seed = 1; seed <= 40 && !redrawn_seed; ++seed) {
    auto cell = make_cell(seed);
    CHECK(cell->ground_truth()->objects_out_of_workspace.empty());
    if (cell->last_pile_redraws() > 0) redrawn_seed = seed;
  }
  REQUIRE(redrawn_seed);
  auto first_drop_only = std::make_unique<SimCell>();
  Parameters p = Parameters::defaults(SimCell::schema());
  p.set("max_pile_redraws", std::int64_t{0});
  PluginContext ctx;
  ctx.instance_name = "test.cell";
  ctx.seed = *redrawn_seed;
  first_drop_only->configure(p, ctx);
  CHECK(first_drop_only->last_pile_redraws() == 0);
  CHECK_FALSE(first_drop_only->ground_truth()->objects_out_of_workspace.empty());
  auto a = make_cell(*redrawn_seed), b = make_cell(*redrawn_seed);
  REQUIRE(a->last_pile_redraws() == b->last_pile_redraws());
  for (int i = 0; i < a->object_count(); ++i)
    CHECK(std::memcmp(a->object_pose(i).position.data(), b->object_pose(i).position.data(), sizeof(double) * 3) == 0);
}

TEST_CASE("paper11 objects are graspable within 85 mm and plausibly heavy", "[sim][objects]") {
  const auto objects = paper11_objects();
  REQUIRE(objects.size() == 11);
  for (const auto& o : objects) {
    INFO(o.name);
    CHECK(o.mass > 0.01);
    CHECK(o.mass < 0.5);
    CHECK(o.friction > 0.2);
    CHECK(bounding_radius(o) < 0.1);
  }
  CHECK_THROWS_AS(objects_from_spec("random:x", 1, 11, 400, 0.6, 1), InputError);
  CHECK_THROWS_AS(objects_from_spec("no_such_folder_xyz", 1, 11, 400, 0.6, 1), InputError);
  const auto r1 = random_objects(5, 9), r2 = random_objects(5, 9);
  REQUIRE(r1.size() == 5);
  CHECK(r1[3].parts[0].vertices == r2[3].parts[0].vertices);
}

TEST_CASE("each paper11 object alone is lifted by a centred top-down pinch", "[sim][physics][objects]") {
  auto cell = make_cell(1, "random:1");
  for (const auto& o : paper11_objects()) {
    INFO(o.name);
    cell->load_scene({{o, at(0, 0, 0.06)}}, 1.0);
    // Grasp point: the middle of the object's footprint, across its narrow side, at half its
    // height (the tape roll is pinched across its wall).
    RenderBuffers clean;
    RenderSettings rs;
    rs.camera_to_table.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    rs.camera_to_table.translation() = Eigen::Vector3d(0, 0, 0.7);
    rs.draw_gripper = false;
    cell->render(rs, clean);
    Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
    double top = 0;
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * 640 + u;
        if (clean.object_id[i] != 0) continue;
        const double z = clean.depth[i];
        const Eigen::Vector2d p((u - 319.5) / 525 * z, -(v - 239.5) / 525 * z);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
        top = std::max(top, 0.7 - z);
      }
    REQUIRE(top > 0.005);
    const Eigen::Vector2d c = (lo + hi) / 2, extent = hi - lo;
    const double yaw = extent.x() < extent.y() ? 0.0 : kPi / 2;
    Eigen::Vector3d grasp(c.x(), c.y(), std::max(0.5 * top, top - 0.03));
    if (o.name == "tape_roll") grasp.x() = c.x() + 0.045;
    const auto lifted = pinch_and_lift(*cell, grasp, o.name == "tape_roll" ? 0.0 : yaw, 40.0);
    CHECK(lifted == std::vector<int>{0});
  }
}

TEST_CASE("the rendered depth of a box top matches its height within 3 sigma / sqrt(N)", "[sim][camera]") {
  auto cell = make_cell(1, "random:1");
  const double half_height = 0.03;
  cell->load_scene({{box_object("box", {0.06, 0.05, half_height}, 0.3, 0.6, {0.9, 0.6, 0.1}), at(0.02, -0.01, half_height)}}, 0.5);
  const double top = cell->object_pose(0).position.z() + half_height;
  SimKinect camera;
  PluginContext ctx;
  ctx.cell = cell.get();
  ctx.seed = 5;
  camera.configure(Parameters::defaults(SimKinect::schema()), ctx);
  auto frame = camera.grab(std::chrono::milliseconds(1000));
  REQUIRE(frame.ok());
  const RgbdFrame& f = frame.value();
  REQUIRE(f.has_camera_to_table);
  REQUIRE(f.width() == 640);
  REQUIRE(f.color.size() == 640u * 480u * 3u);
  const RenderBuffers& clean = camera.last_clean_render();
  // Interior of the top face: 6 px from any non-box pixel (lateral jitter sigma is 0.8 px).
  double sum = 0;
  int n = 0;
  const int margin = 6;
  for (int v = margin; v < 480 - margin; ++v)
    for (int u = margin; u < 640 - margin; ++u) {
      bool interior = true;
      for (int dv = -margin; dv <= margin && interior; dv += margin)
        for (int du = -margin; du <= margin && interior; du += margin)
          interior = clean.object_id[static_cast<std::size_t>(v + dv) * 640 + u + du] == 0;
      const float z = f.depth_at(u, v);
      if (!interior || !std::isfinite(z)) continue;
      const Eigen::Vector4d p = f.camera_to_table * Eigen::Vector4d((u - 319.5) / 525 * z, (v - 239.5) / 525 * z, z, 1);
      sum += p.z();
      ++n;
    }
  REQUIRE(n > 1000);
  const double z_true = 0.7 - top;
  const double sigma = std::sqrt(std::pow(kinect_axial_sigma(z_true, 0), 2) + std::pow(kinect_depth_step(z_true), 2) / 12);
  const double mean = sum / n;
  INFO("mean " << mean << " true " << top << " N " << n << " sigma " << sigma);
  CHECK(std::abs(mean - top) <= 3 * sigma / std::sqrt(n));
  // The noise is real: the per-pixel spread is near sigma, not zero.
  double var = 0;
  for (int v = margin; v < 480 - margin; ++v)
    for (int u = margin; u < 640 - margin; ++u) {
      bool interior = true;
      for (int dv = -margin; dv <= margin && interior; dv += margin)
        for (int du = -margin; du <= margin && interior; du += margin)
          interior = clean.object_id[static_cast<std::size_t>(v + dv) * 640 + u + du] == 0;
      const float z = f.depth_at(u, v);
      if (interior && std::isfinite(z)) var += std::pow(0.7 - z - mean, 2);
    }
  const double spread = std::sqrt(var / n);
  CHECK(spread > 0.7 * sigma);
  CHECK(spread < 1.3 * sigma);
  // Shadows and edges leave invalid pixels beside the box, none in the middle of the table.
  int invalid = 0;
  for (float z : f.depth) invalid += !std::isfinite(z);
  CHECK(invalid > 50);
  CHECK(std::isfinite(f.depth_at(10, 10)));
}

TEST_CASE("Kinect raw disparity round trip and a fakenect dump", "[sim][camera]") {
  for (double z : {0.6, 0.7, 1.0, 2.0}) {
    const auto raw = kinect_raw_from_depth(z);
    REQUIRE(raw != kKinectRawInvalid);
    CHECK(std::abs(kinect_depth_from_raw(raw) - z) <= kinect_depth_step(z) * 0.51);
  }
  CHECK(kinect_raw_from_depth(-1) == kKinectRawInvalid);
  CHECK(std::isnan(kinect_depth_from_raw(kKinectRawInvalid)));
  auto cell = make_cell(2, "random:2");
  const auto dir = std::filesystem::temp_directory_path() / ("pilegrasp_fakenect_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  SimKinect camera;
  Parameters p = Parameters::defaults(SimKinect::schema());
  p.set("fakenect_dir", dir.string());
  PluginContext ctx;
  ctx.cell = cell.get();
  camera.configure(p, ctx);
  REQUIRE(camera.grab(std::chrono::milliseconds(1000)).ok());
  cell->step(0.1);
  REQUIRE(camera.grab(std::chrono::milliseconds(1000)).ok());
  std::ifstream index(dir / "INDEX.txt");
  std::vector<std::string> lines;
  for (std::string l; std::getline(index, l);) lines.push_back(l);
  REQUIRE(lines.size() == 6);
  CHECK(lines[0].rfind("d-", 0) == 0);
  const auto depth_file = dir / lines[0];
  const std::string header = "P5 640 480 65535\n";
  CHECK(std::filesystem::file_size(depth_file) == header.size() + 640u * 480u * 2u);
  CHECK(std::filesystem::file_size(dir / lines[1]) == std::string("P6 640 480 255\n").size() + 640u * 480u * 3u);
  CHECK(std::filesystem::file_size(dir / lines[2]) == 12u);
  std::filesystem::remove_all(dir);
}

TEST_CASE("devices reach the cell through the plugin context", "[sim][devices]") {
  auto cell = make_cell(3, "random:2");
  PluginContext ctx;
  ctx.cell = cell.get();
  GripperDescription g;
  ctx.gripper = &g;
  SimUr5 arm;
  arm.configure(Parameters::defaults(SimUr5::schema()), ctx);
  Sim2f85 gripper;
  gripper.configure(Parameters::defaults(Sim2f85::schema()), ctx);
  CHECK(gripper.move(0.05, 0.1, 20).code == ErrorCode::NotReady);
  REQUIRE(gripper.activate().ok());
  REQUIRE(gripper.move(0.05, 0.1, 20).ok());
  CHECK(std::abs(gripper.status().value().width_m - 0.05) < 0.002);
  const Pose target_table = top_down({0.1, -0.1, 0.2});
  const Pose target_base = Pose::from_isometry(cell->table_to_base() * target_table.isometry());
  REQUIRE(arm.move_to(target_base, 0.3, 1.0).ok());
  const auto state = arm.state();
  REQUIRE(state.ok());
  CHECK((state.value().tool_pose.position - target_base.position).norm() < 1e-9);
  CHECK(state.value().joint_positions.size() == 6);
  // The joints reproduce the pose through forward kinematics and the tool offset.
  JointVector q;
  std::copy(state.value().joint_positions.begin(), state.value().joint_positions.end(), q.begin());
  const Eigen::Vector3d tcp = (ur5_forward(q) * Eigen::Translation3d(0, 0, cell->settings().tool_length)).translation();
  CHECK((tcp - target_base.position).norm() < 1e-6);
  PluginContext none;
  SimKinect camera;
  CHECK_THROWS_AS(camera.configure(Parameters::defaults(SimKinect::schema()), none), ConfigError);
}

TEST_CASE("a folder of meshes becomes a pile", "[sim][meshes]") {
  const std::filesystem::path ycb = std::filesystem::path(PILEGRASP_SHARED_DATA_DIR) / "meshes/ycb_subset/ycb";
  if (!std::filesystem::exists(ycb)) {
    WARN("skipped: " << ycb << " not found (shared data absent)");
    return;
  }
  auto cell = std::make_unique<SimCell>();
  Parameters p = Parameters::defaults(SimCell::schema());
  p.set("objects", "meshes:" + ycb.string());
  p.set("max_mesh_objects", std::int64_t{4});
  PluginContext ctx;
  ctx.seed = 4;
  cell->configure(p, ctx);
  REQUIRE(cell->object_count() == 4);
  for (int i = 0; i < 4; ++i) {
    INFO(cell->object_name(i));
    CHECK(cell->object_pose(i).position.z() > -0.01);
    CHECK(cell->object_pose(i).position.z() < 0.2);
  }
}
