// The planner's robustness choice (framework/src/planner.cpp, choose_in_object) with the
// paper's index (the equilibrium_robustness plugin, as configs/plan_paper.yaml configures it)
// on the benchmark's 11-object pile: evaluating only where the index's upper bound can still
// win or tie, with and without re-bounding each candidate just before its exact evaluation,
// chooses exactly what evaluating every candidate chooses, object by object.
#include <catch2/catch.hpp>
#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/loader.hpp>
#include <pilegrasp/planner.hpp>

#include <map>
#include <string>

#include "../../plugins/grasping/bench/pile_scene.hpp"

using namespace pilegrasp;
namespace g = pilegrasp::grasping;

TEST_CASE("bounded robustness choice equals exhaustive evaluation, with and without re-bounding") {
  PluginRegistry registry({PILEGRASP_PLUGIN_BUILD_DIR});
  registry.scan();
  Parameters params = Parameters::defaults(registry.find(PluginKind::RobustnessIndex, "equilibrium_robustness").entry.schema);
  params.set("wrench_box_frame", std::string("grasp"));  // configs/plan_paper.yaml
  PluginContext ctx;

  const Scene pile = g::bench::pile_scene();
  std::vector<GraspHypothesis> hyps;
  for (const auto& o : pile.objects) {
    auto h = g::sample_parallel_lines(o, {});
    hyps.insert(hyps.end(), h.begin(), h.end());
  }
  g::apply_stroke_filter(pile.gripper, hyps);
  g::apply_finger_collision_filter(pile, hyps);
  g::apply_friction_cone_filter(pile, hyps);  // configs/plan_paper.yaml's filters

  int exact_bounded = 0, exact_rebound = 0, exact_all = 0, objects_with_choice = 0;
  for (const auto& o : pile.objects) {
    std::vector<std::size_t> candidates;
    for (std::size_t i = 0; i < hyps.size(); ++i)
      if (hyps[i].object_id == o.id && !hyps[i].rejected()) candidates.push_back(i);
    if (candidates.empty()) continue;
    const Eigen::Vector2d centroid = hyps[candidates.front()].object_centroid.head<2>();
    std::optional<std::size_t> chosen[3];
    double value[3] = {0, 0, 0};
    for (int mode = 0; mode < 3; ++mode) {
      // A fresh index each time: the plugin's remembered binding normals must not leak
      // between the modes (they only tighten bounds, but each mode must stand alone).
      auto index = registry.create<RobustnessIndex>("equilibrium_robustness", params, ctx);
      PlannerOptions options;
      options.use_bounds = mode != 0;
      options.rebound = mode == 2;
      std::map<std::size_t, IndexResult> results;
      const ObjectChoice c = choose_in_object(hyps, candidates, *index, options, centroid, results);
      chosen[mode] = c.chosen;
      if (c.chosen) value[mode] = results.at(*c.chosen).value;
      (mode == 0 ? exact_all : mode == 1 ? exact_bounded : exact_rebound) += c.exact_evaluations;
      if (mode == 0) CHECK(c.exact_evaluations == static_cast<int>(candidates.size()));
    }
    INFO("object " << o.id << ", " << candidates.size() << " candidates");
    CHECK(chosen[1] == chosen[0]);
    CHECK(chosen[2] == chosen[0]);
    if (chosen[0]) {
      ++objects_with_choice;
      // With bounds, candidates after the first go through evaluate_above, whose search is
      // warm-started: the same exact s, equal to rounding (spec accuracy is 1e-6 N).
      CHECK(value[1] == Approx(value[0]).margin(1e-9));
      CHECK(value[2] == Approx(value[0]).margin(1e-9));
    }
  }
  INFO("exact evaluations: all " << exact_all << ", bounded " << exact_bounded << ", re-bounded " << exact_rebound);
  CHECK(objects_with_choice >= 5);
  // The bounds must save work for the comparison to mean anything, and re-bounding more.
  CHECK(exact_bounded < exact_all / 2);
  CHECK(exact_rebound <= exact_bounded);
}
