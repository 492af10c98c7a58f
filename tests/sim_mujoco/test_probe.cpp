// Index-study probe: the measured slip load of a centred pinch matches Coulomb friction.
#include <catch2/catch.hpp>
#include <pilegrasp/sim/sim_cell.hpp>

#include <cmath>

using namespace pilegrasp;
using namespace pilegrasp::sim;

namespace {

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

GraspHypothesis centred_pinch(double z) {
  GraspHypothesis g;
  g.centre = Eigen::Vector3d(0, 0, z);
  g.approach_height_m = z;
  g.yaw_rad = 0.0;
  return g;
}

// A pinch whose pad patch is centred on the box's centre of mass: TCP 1 cm above the pad tips
// (cell default), pads 38 mm long, so TCP at 16 mm puts the pads over z = 6..44 mm of the 50 mm
// box (centroid 25 mm). Higher grasps put the patch above the centre of mass, and a sideways
// pull then also twists the object about the grasp axis (a real effect, not what is tested).
constexpr double kPatchCentredTcpZ = 0.016;

Eigen::Matrix<double, 6, 1> axis_direction(int axis, double sign) {
  Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
  d[axis] = sign;
  return d;
}

}  // namespace

TEST_CASE("a centred pinch of a box slips at 2 mu F -/+ m g under a vertical pull", "[sim][probe]") {
  const double mass = 0.3, g = 9.81, grip = 20.0;
  auto cell = make_cell();
  const double mu = cell->gripper_description().friction_coefficient;  // pads have contact priority
  Pose at;
  at.position = Eigen::Vector3d(0, 0, 0.025);
  cell->load_scene({{box_object("box", {0.025, 0.025, 0.025}, mass, 0.5, {0.8, 0.1, 0.1}), at}}, 0.3);
  const Pose before = cell->object_pose(0);

  ProbeOptions o;
  o.grip_force_n = grip;
  o.max_magnitude_n = 60.0;
  // 5 N/s: past the friction limit the box accelerates with the excess load, so it needs
  // ~0.09 s (0.45 N, 2 %) to move the 2 mm slip distance; slower ramps cost test time.
  o.ramp_rate_n_per_s = 5.0;
  o.directions = {(Eigen::Matrix<double, 6, 1>() << 0, 0, -1, 0, 0, 0).finished(),
                  (Eigen::Matrix<double, 6, 1>() << 0, 0, 1, 0, 0, 0).finished()};
  const auto r = cell->probe_grasp(centred_pinch(0.025), o);
  REQUIRE(r.ok());
  REQUIRE(r->lifted);
  REQUIRE(r->directions.size() == 2);
  const double down = 2 * mu * grip - mass * g, up = 2 * mu * grip + mass * g;
  INFO("down " << r->directions[0].magnitude_n << " N vs " << down << ", up " << r->directions[1].magnitude_n << " N vs " << up);
  CHECK_FALSE(r->directions[0].censored);
  CHECK_FALSE(r->directions[1].censored);
  // Elliptic cones matched Coulomb within ~2 % (notes); plus up to 2 % ramp overshoot.
  CHECK(r->directions[0].magnitude_n == Approx(down).epsilon(0.04));
  CHECK(r->directions[1].magnitude_n == Approx(up).epsilon(0.04));
  // The probe leaves the scene as it found it.
  CHECK((cell->object_pose(0).position - before.position).norm() < 1e-9);
}

// Tolerance of the friction-limit checks: the elliptic cone matched Coulomb within ~2 % in the
// notes' lift scans; past the limit the object needs ~0.09 s at 5 N/s ramp (0.45 N, ~2 %) to
// move the 2 mm slip distance. Together 4 %.
constexpr double kFrictionLimitTolerance = 0.04;

TEST_CASE("a sideways pull along the pad face of a centred pinch slips at 2 mu F with gravity in the cone", "[sim][probe]") {
  const double mass = 0.3, g = 9.81, grip = 20.0;
  auto cell = make_cell();
  const double mu = cell->gripper_description().friction_coefficient;
  Pose at;
  at.position = Eigen::Vector3d(0, 0, 0.025);
  cell->load_scene({{box_object("box", {0.025, 0.025, 0.025}, mass, 0.5, {0.8, 0.1, 0.1}), at}}, 0.3);
  ProbeOptions o;
  o.grip_force_n = grip;
  o.max_magnitude_n = 60.0;
  o.ramp_rate_n_per_s = 5.0;
  // Yaw 0: the pads close along the table x axis, so +-y is along the pad faces, horizontal.
  o.directions = {axis_direction(1, 1), axis_direction(1, -1)};
  const auto r = cell->probe_grasp(centred_pinch(kPatchCentredTcpZ), o);
  REQUIRE(r.ok());
  REQUIRE(r->lifted);
  REQUIRE(r->directions.size() == 2);
  // Each pad carries half of the pull and half of the weight in its friction disk:
  // (F_y / 2)^2 + (m g / 2)^2 = (mu F)^2.
  const double expected = 2 * std::sqrt(std::pow(mu * grip, 2) - std::pow(mass * g / 2, 2));
  INFO("+y " << r->directions[0].magnitude_n << " N, -y " << r->directions[1].magnitude_n << " N vs " << expected);
  for (const auto& d : r->directions) {
    CHECK_FALSE(d.censored);
    CHECK_FALSE(d.dropped);
    CHECK(d.magnitude_n == Approx(expected).epsilon(kFrictionLimitTolerance));
  }
}

TEST_CASE("a torque about the grasp axis slips at 2 mu_n F (one contact per pad)", "[sim][probe]") {
  // A ball touches each flat pad at one point, which is the index's soft-finger contact model
  // (a box face gives several contact points whose lever arms add torque capacity).
  const double mass = 0.3, g = 9.81, grip = 20.0, rho = 0.025;
  auto cell = make_cell();
  const double mu = cell->gripper_description().friction_coefficient;
  const double mu_n = cell->gripper_description().moment_friction_coefficient;
  ObjectSpec ball = box_object("ball", {0.025, 0.025, 0.025}, mass, 0.5, {0.8, 0.1, 0.1});
  ball.parts.front().shape = ObjectPart::Shape::Sphere;
  Pose at;
  at.position = Eigen::Vector3d(0, 0, 0.025);
  cell->load_scene({{ball, at}}, 0.3);
  ProbeOptions o;
  o.grip_force_n = grip;
  o.torque_length_m = rho;
  o.max_magnitude_n = 40.0;  // 1 N m
  o.ramp_rate_n_per_s = 5.0;  // 0.125 N m/s
  o.directions = {axis_direction(3, 1), axis_direction(3, -1)};  // about table x = the grasp axis
  const auto r = cell->probe_grasp(centred_pinch(0.025), o);
  REQUIRE(r.ok());
  REQUIRE(r->lifted);
  REQUIRE(r->directions.size() == 2);
  // condim-4 elliptic cone per pad: (f_t / mu)^2 + (tau / mu_n)^2 <= F^2 with f_t = m g / 2.
  const double expected = 2 * mu_n * std::sqrt(grip * grip - std::pow(mass * g / 2 / mu, 2));
  INFO("+tx " << r->directions[0].magnitude_n * rho << " N m, -tx " << r->directions[1].magnitude_n * rho << " N m vs " << expected);
  for (const auto& d : r->directions) {
    CHECK_FALSE(d.censored);
    CHECK(d.magnitude_n * rho == Approx(expected).epsilon(kFrictionLimitTolerance));
  }
}

TEST_CASE("a pull along the closing axis does not rattle the object out of a stalled grasp", "[sim][probe]") {
  // Regression: with the pads free to be pushed open, a closing-axis load shoved the object and
  // both pads sideways and "slipped" at 7-17 N under a 200 N grip. Stalled fingers hold: the
  // object stays within the slip distance up to 2.5 x the friction limit.
  const double grip = 20.0;
  auto cell = make_cell();
  const double mu = cell->gripper_description().friction_coefficient;
  Pose at;
  at.position = Eigen::Vector3d(0, 0, 0.025);
  cell->load_scene({{box_object("box", {0.025, 0.025, 0.025}, 0.3, 0.5, {0.8, 0.1, 0.1}), at}}, 0.3);
  ProbeOptions o;
  o.grip_force_n = grip;
  o.max_magnitude_n = 2.5 * 2 * mu * grip;
  o.ramp_rate_n_per_s = 50.0;
  o.directions = {axis_direction(0, 1), axis_direction(0, -1)};
  const auto r = cell->probe_grasp(centred_pinch(kPatchCentredTcpZ), o);
  REQUIRE(r.ok());
  REQUIRE(r->lifted);
  for (const auto& d : r->directions) {
    INFO("closing-axis load " << d.magnitude_n << " N, moved " << d.slip_distance_m * 1e3 << " mm");
    CHECK(d.censored);
    CHECK(d.slip_distance_m < 0.001);
  }
}

TEST_CASE("a grasp beside the object fails to lift and gets no directions", "[sim][probe]") {
  auto cell = make_cell();
  Pose at;
  at.position = Eigen::Vector3d(0, 0, 0.025);
  cell->load_scene({{box_object("box", {0.025, 0.025, 0.025}, 0.3, 0.5, {0.8, 0.1, 0.1}), at}}, 0.3);
  ProbeOptions o;
  o.directions = {(Eigen::Matrix<double, 6, 1>() << 0, 0, -1, 0, 0, 0).finished()};
  const auto r = cell->probe_grasp(centred_pinch(0.025), o);
  REQUIRE(r.ok());
  CHECK(r->lifted);
  GraspHypothesis beside = centred_pinch(0.025);
  beside.centre.y() = 0.08;  // pads close on air 8 cm from the box
  const auto miss = cell->probe_grasp(beside, o);
  REQUIRE(miss.ok());
  CHECK_FALSE(miss->lifted);
  CHECK(miss->directions.empty());
}

TEST_CASE("the true footprint of a box is its top-view square", "[sim][probe]") {
  auto cell = make_cell();
  Pose at;
  at.position = Eigen::Vector3d(0.01, -0.02, 0.02);
  at.rotation = Eigen::Vector3d(0, 0, 0.3);
  cell->load_scene({{box_object("box", {0.03, 0.02, 0.02}, 0.2, 0.5, {0.8, 0.1, 0.1}), at}}, 0.3);
  const auto fps = cell->true_footprints();
  REQUIRE(fps);
  REQUIRE(fps->size() == 1);
  const auto& fp = fps->front();
  double area = 0;
  for (std::size_t i = 0; i < fp.outer.size(); ++i) {
    const auto& a = fp.outer[i];
    const auto& b = fp.outer[(i + 1) % fp.outer.size()];
    area += (a.x() * b.y() - b.x() * a.y()) / 2;
  }
  // 0.5 mm raster of a 6 x 4 cm rectangle: perimeter x half a cell ~ 0.25 cm^2 of 24 cm^2.
  CHECK(area == Approx(0.06 * 0.04).epsilon(0.02));
  CHECK(fp.holes.empty());
  CHECK(fp.top_height_m == Approx(0.04).margin(0.001));
  CHECK(fp.mass_kg == Approx(0.2).epsilon(1e-6));
  CHECK((fp.centre_of_mass.head<2>() - Eigen::Vector2d(0.01, -0.02)).norm() < 0.002);
  CHECK(fp.outer.size() < 40);  // simplified, not a staircase
}

TEST_CASE("place_single_object settles one object on the table", "[sim][probe]") {
  auto cell = make_cell();
  REQUIRE(cell->place_single_object("paper11", 5).ok());
  CHECK(cell->object_count() == 1);
  const auto fps = cell->true_footprints();
  REQUIRE(fps);
  REQUIRE(fps->size() == 1);
  CHECK(fps->front().top_height_m > 0.005);
  CHECK_FALSE(cell->place_single_object("nonsense", 5).ok());
}
