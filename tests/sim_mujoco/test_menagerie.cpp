// The optional menagerie Robotiq 2F-85 hand (sim_2f85 model: menagerie): stroke, a centred
// pinch with object detection and the requested squeeze, and the configuration errors.
// The model is third-party data: these cases skip with a WARN when the shared data is absent.
#include <catch2/catch.hpp>
#include <pilegrasp/sim/sim_devices.hpp>

#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace pilegrasp;
using namespace pilegrasp::sim;

namespace {

constexpr double kPi = 3.141592653589793;

std::string menagerie_file() {
  return std::string(PILEGRASP_SHARED_DATA_DIR) + "/meshes/robotiq_2f85/robotiq_2f85/2f85.xml";
}

bool have_menagerie() {
  if (std::filesystem::exists(menagerie_file())) return true;
  WARN("skipped: " << menagerie_file() << " not found (shared data absent)");
  return false;
}

std::unique_ptr<SimCell> make_cell() {
  auto cell = std::make_unique<SimCell>();
  Parameters p = Parameters::defaults(SimCell::schema());
  p.set("objects", std::string("random:1"));
  PluginContext ctx;
  ctx.instance_name = "test.cell";
  ctx.seed = 1;
  cell->configure(p, ctx);
  return cell;
}

/// The gripper device configured on `cell` with the menagerie model (as sim_paper_menagerie.yaml does).
std::unique_ptr<Sim2f85> menagerie_gripper(SimCell& cell, const GripperDescription& g) {
  auto gripper = std::make_unique<Sim2f85>();
  Parameters p = Parameters::defaults(Sim2f85::schema());
  p.set("model", std::string("menagerie"));
  p.set("menagerie_path", menagerie_file());
  PluginContext ctx;
  ctx.cell = &cell;
  ctx.gripper = &g;
  gripper->configure(p, ctx);
  REQUIRE(gripper->activate().ok());
  return gripper;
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

}  // namespace

TEST_CASE("menagerie 2F-85: opens and closes across its stroke", "[sim][menagerie]") {
  if (!have_menagerie()) return;
  auto cell = make_cell();
  const GripperDescription g;  // 2F-85: 85 mm stroke
  auto gripper = menagerie_gripper(*cell, g);
  REQUIRE(cell->hand_model().kind == HandModelSettings::Kind::Menagerie);
  cell->load_scene({}, 0.2);  // nothing to grasp
  REQUIRE(cell->move_tool(top_down({0, 0, 0.2}), 0.5, 1.5).ok());
  // Pad gap vs the request: the request maps linearly onto ctrl 0-255, the linkage is nearly
  // linear (notes §1: within 1.5 mm of linear at 64/128/192), so 2.5 mm.
  for (double width : {0.085, 0.06, 0.0425, 0.02, 0.0, 0.085}) {
    INFO("requested " << width);
    REQUIRE(gripper->move(width, 0.15, 20).ok());
    const auto s = gripper->status();
    REQUIRE(s.ok());
    CHECK(s->width_m == Approx(width).margin(0.0025));
    CHECK_FALSE(s->object_detected);  // nothing between the pads
  }
  // The pinch site (the 2F-85's tool point) lies on the hand's axis, between the pads, above
  // the tips; the TCP is tcp_above_tips above the tips (the cell's tool convention).
  const Eigen::Vector3d pinch = cell->pinch_point();
  CHECK(pinch.head<2>().norm() < 1e-3);
  const double tips_z = 0.2 - cell->settings().tcp_above_tips;
  CHECK(pinch.z() > tips_z);
  CHECK(pinch.z() < tips_z + 0.0375);  // within the 37.5 mm pad length
}

TEST_CASE("menagerie 2F-85: a centred pinch lifts a box, detects it and squeezes with the requested force", "[sim][menagerie]") {
  if (!have_menagerie()) return;
  auto cell = make_cell();
  const GripperDescription g;
  auto gripper = menagerie_gripper(*cell, g);
  const double mass = 0.2, force = 20.0;
  cell->load_scene({{box_object("box", {0.025, 0.025, 0.025}, mass, 0.5, {0.8, 0.1, 0.1}), at(0, 0, 0.025)}}, 0.3);
  REQUIRE(gripper->move(0.085, 0.15, force).ok());
  REQUIRE(cell->move_tool(top_down({0, 0, 0.15}), 0.5, 1.5).ok());
  // TCP 3 cm above the table: the 37.5 mm pads (tips 1 cm lower) cover the cube's middle.
  REQUIRE(cell->move_tool(top_down({0, 0, 0.03}), 0.2, 1.0).ok());
  REQUIRE(gripper->move(0.0, 0.1, force).ok());
  auto closed = gripper->status();
  REQUIRE(closed.ok());
  CHECK(closed->object_detected);
  CHECK(closed->width_m == Approx(0.05).margin(0.002));  // the cube's 5 cm, less the contact softness
  const auto squeeze = cell->pad_normal_forces(0);
  INFO("pad normal forces " << squeeze[0] << " / " << squeeze[1] << " N for " << force << " N requested");
  // The actuator's force limit is set to F / 9.6 (notes §1: 9.6 N of pad force per unit of
  // forcerange); 20 %: the linkage's advantage changes over the stroke.
  CHECK(squeeze[0] == Approx(force).epsilon(0.2));
  CHECK(squeeze[1] == Approx(force).epsilon(0.2));
  REQUIRE(cell->move_tool(top_down({0, 0, 0.18}), 0.1, 0.1).ok());
  cell->step(0.3);
  CHECK(cell->ground_truth()->lifted_last_attempt == std::vector<int>{0});
  CHECK(cell->object_pose(0).position.z() > 0.16);
  CHECK(gripper->status()->object_detected);
  // Released, it falls back: detection off, gripper open.
  REQUIRE(gripper->move(0.085, 0.15, force).ok());
  cell->step(0.5);
  CHECK_FALSE(gripper->status()->object_detected);
  CHECK(cell->object_pose(0).position.z() < 0.03);
}

TEST_CASE("menagerie 2F-85: a missing model file is a configuration error naming it", "[sim][menagerie]") {
  auto cell = make_cell();
  const GripperDescription g;
  Sim2f85 gripper;
  Parameters p = Parameters::defaults(Sim2f85::schema());
  p.set("model", std::string("menagerie"));
  p.set("menagerie_path", std::string("/no/such/dir/2f85.xml"));
  PluginContext ctx;
  ctx.cell = cell.get();
  ctx.gripper = &g;
  CHECK_THROWS_WITH(gripper.configure(p, ctx), Catch::Contains("/no/such/dir/2f85.xml"));
  // A file that is not the 2F-85 model: named in the error, and the cell keeps its hand.
  const auto bogus = std::filesystem::temp_directory_path() / ("pilegrasp_not_2f85_" + std::to_string(::getpid()) + ".xml");
  {
    std::ofstream(bogus) << "<mujoco><worldbody/></mujoco>\n";
  }
  p.set("menagerie_path", bogus.string());
  Sim2f85 second;
  CHECK_THROWS_WITH(second.configure(p, ctx), Catch::Contains(bogus.string()));
  CHECK(cell->hand_model().kind == HandModelSettings::Kind::Primitive);
  std::filesystem::remove(bogus);
}
