// Issue 5 §Tests, the dust pan of Fig. 8, end to end over the two algorithm libraries: the
// grasping filters keep only handle grasps, the paper's index (equilibrium robustness, the
// quality library with the parameters of configs/plan_paper.yaml) ranks the grasps
// perpendicular to the handle highest, and the planner's choice rule (framework/src/planner.cpp:
// highest index score, ties within the planner's tolerance broken by the distance to the
// centroid) picks the one nearest the centroid.
#include <catch2/catch.hpp>
#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/planner.hpp>
#include <pilegrasp/quality/quality.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

using namespace pilegrasp;
namespace g = pilegrasp::grasping;

TEST_CASE("a dust pan: handle grasps only, perpendicular ones ranked highest, the one nearest the centroid chosen") {
  // A 200 x 200 mm blade (wider than the 85 mm stroke both ways) with a 140 x 30 mm handle.
  DetectedObject pan;
  pan.id = 1;
  pan.polygon_m = {{0, -0.1}, {0.2, -0.1}, {0.2, -0.015}, {0.34, -0.015},
                   {0.34, 0.015}, {0.2, 0.015}, {0.2, 0.1}, {0, 0.1}};
  pan.top_height_m = 0.03;
  pan.volume_m3 = 0;  // prism estimate
  Scene scene;
  scene.objects.push_back(pan);
  const g::ParallelLinesOptions sampling;  // 5 mm, 10 deg, as configs/plan_paper.yaml
  auto hyps = g::sample_parallel_lines(pan, sampling);
  g::apply_stroke_filter(scene.gripper, hyps);
  g::apply_finger_collision_filter(scene, hyps);
  g::apply_friction_cone_filter(scene, hyps);

  // configs/plan_paper.yaml: equilibrium_robustness with the box in the grasp frame; the rest
  // are the plugin's defaults (fbar 200 N, mu 0.6, mu_n 0.012 m, E = +-10 N, +-0.25 N m).
  quality::ContactModel model;
  quality::WrenchBox box;
  box.frame = quality::BoxFrame::Grasp;
  struct Scored {
    std::size_t i;
    double s;
  };
  std::vector<Scored> feasible;
  for (std::size_t i = 0; i < hyps.size(); ++i) {
    if (hyps[i].rejected()) continue;
    // Only handle grasps survive the filters.
    REQUIRE(hyps[i].contacts[0].position.x() >= 0.2 - 1e-9);
    REQUIRE(hyps[i].contacts[1].position.x() >= 0.2 - 1e-9);
    const auto r = quality::equilibrium_robustness(quality::build_geometry(hyps[i].wrench_input(), model, box),
                                                   quality::Method::Fast);
    if (r.case_name == "inside" && r.s >= 0) feasible.push_back({i, r.s});  // min_index_value 0
  }
  REQUIRE(feasible.size() >= 10);
  std::stable_sort(feasible.begin(), feasible.end(), [](const Scored& a, const Scored& b) { return a.s > b.s; });
  const double step = sampling.angle_step_deg * std::numbers::pi / 180;
  const auto off_perpendicular = [&](std::size_t i) { return std::abs(hyps[i].yaw_rad - std::numbers::pi / 2); };
  // The planner's tie tolerance (PlannerOptions::tie_tolerance, relative above 1 N).
  const PlannerOptions planner;
  const double best = feasible.front().s;
  const double tol = planner.tie_tolerance * std::max(1.0, std::abs(best));
  std::vector<std::size_t> top;
  for (const auto& f : feasible)
    if (std::abs(f.s - best) <= tol) top.push_back(f.i);
  INFO("best s = " << best << " N, " << top.size() << " grasps tie at the top, " << feasible.size() << " feasible");
  // Ranked highest: the perpendicular chords (within half an angle step of 90 deg, i.e. the
  // 90-deg pattern itself), and every oblique chord ranks strictly below them.
  for (std::size_t i : top) CHECK(off_perpendicular(i) < 0.5 * step);
  double best_oblique = -1;
  for (const auto& f : feasible)
    if (off_perpendicular(f.i) >= 0.5 * step) best_oblique = std::max(best_oblique, f.s);
  CHECK(best_oblique < best - tol);

  // The choice rule of framework/src/planner.cpp over these results.
  const Eigen::Vector2d centroid = hyps.front().object_centroid.head<2>();
  std::optional<std::size_t> chosen;
  double chosen_score = -INFINITY;
  for (const auto& f : feasible) {
    const double t = planner.tie_tolerance * std::max(1.0, std::abs(chosen_score));
    const auto dist = [&](std::size_t i) { return (hyps[i].centre.head<2>() - centroid).norm(); };
    if (!chosen || f.s > chosen_score + t || (std::abs(f.s - chosen_score) <= t && dist(f.i) < dist(*chosen))) {
      chosen = f.i;
      chosen_score = std::max(chosen_score, f.s);
    }
  }
  REQUIRE(chosen);
  const GraspHypothesis& c = hyps[*chosen];
  CHECK(off_perpendicular(*chosen) < 0.5 * step);
  CHECK(c.width_m == Approx(0.03).margin(1e-9));
  // Nearest the centroid among the top-ranked: no tied grasp is nearer.
  for (std::size_t i : top)
    CHECK((hyps[i].centre.head<2>() - centroid).norm() >= (c.centre.head<2>() - centroid).norm() - 1e-12);
}
