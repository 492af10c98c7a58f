// The planner's robustness choice (framework/src/planner.cpp, choose_in_object) with the
// paper's index (the equilibrium_robustness plugin, as configs/plan_paper.yaml configures it)
// on the benchmark's 11-object pile: evaluating only where the index's upper bound can still
// win or tie, with and without re-bounding each candidate just before its exact evaluation,
// chooses exactly what evaluating every candidate chooses, object by object.
#include <catch2/catch.hpp>
#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/loader.hpp>
#include <pilegrasp/planner.hpp>

#include <cmath>
#include <map>
#include <string>

#include "../../plugins/grasping/bench/pile_scene.hpp"

using namespace pilegrasp;
namespace g = pilegrasp::grasping;

namespace {

/// The benchmark pile after configs/plan_paper.yaml's filters, and the paper's index as that
/// file configures it (wrench box in the grasp frame).
struct PaperPile {
  PluginRegistry registry{{PILEGRASP_PLUGIN_BUILD_DIR}};
  Parameters params;
  PluginContext ctx;
  Scene pile = g::bench::pile_scene();
  std::vector<GraspHypothesis> hyps;
  PaperPile() {
    registry.scan();
    params = Parameters::defaults(registry.find(PluginKind::RobustnessIndex, "equilibrium_robustness").entry.schema);
    params.set("wrench_box_frame", std::string("grasp"));
    for (const auto& o : pile.objects) {
      auto h = g::sample_parallel_lines(o, {});
      hyps.insert(hyps.end(), h.begin(), h.end());
    }
    g::apply_stroke_filter(pile.gripper, hyps);
    g::apply_finger_collision_filter(pile, hyps);
    g::apply_friction_cone_filter(pile, hyps);
  }
};

}  // namespace

TEST_CASE("bounded robustness choice equals exhaustive evaluation, with and without re-bounding") {
  PaperPile fixture;
  auto& [registry, params, ctx, pile, hyps] = fixture;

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

TEST_CASE("one object's search gives the same results whatever the index searched before") {
  // equilibrium_robustness keeps recent binding normals to tighten its bounds and stop early.
  // Kept from one search to the next, they made which grasps are evaluated exactly, and the
  // values plan.json lists, depend on what the process had planned before (a frame planned
  // again, or replayed with `pilegrasp plan`, gave another plan.json). Each search now starts
  // afresh (RobustnessIndex::begin_search): an index that has searched every other object
  // first must give each object the results a new index gives it, bit for bit.
  PaperPile fixture;
  auto& [registry, params, ctx, pile, hyps] = fixture;

  std::vector<std::vector<std::size_t>> candidates;
  for (const auto& o : pile.objects) {
    candidates.emplace_back();
    for (std::size_t i = 0; i < hyps.size(); ++i)
      if (hyps[i].object_id == o.id && !hyps[i].rejected()) candidates.back().push_back(i);
  }
  const PlannerOptions options;  // bounds and early exits on, as the planner runs them
  REQUIRE(options.use_bounds);
  const auto search = [&](RobustnessIndex& index, std::size_t object, std::map<std::size_t, IndexResult>& results) {
    const Eigen::Vector2d centroid = hyps[candidates[object].front()].object_centroid.head<2>();
    return choose_in_object(hyps, candidates[object], index, options, centroid, results);
  };
  int searched = 0, early_exits = 0;
  for (std::size_t object = 0; object < candidates.size(); ++object) {
    if (candidates[object].empty()) continue;
    std::map<std::size_t, IndexResult> fresh_results;
    const ObjectChoice fresh = search(*registry.create<RobustnessIndex>("equilibrium_robustness", params, ctx), object,
                                      fresh_results);
    // Every other object first (both orders around this one), then this one again.
    auto used = registry.create<RobustnessIndex>("equilibrium_robustness", params, ctx);
    for (std::size_t other = candidates.size(); other-- > 0;) {
      if (other == object || candidates[other].empty()) continue;
      std::map<std::size_t, IndexResult> ignored;
      search(*used, other, ignored);
    }
    std::map<std::size_t, IndexResult> used_results;
    const ObjectChoice again = search(*used, object, used_results);
    INFO("object " << pile.objects[object].id << ", " << candidates[object].size() << " candidates");
    CHECK(again.chosen == fresh.chosen);
    CHECK(again.exact_evaluations == fresh.exact_evaluations);
    CHECK(again.early_exits == fresh.early_exits);
    CHECK(again.bounds_asked == fresh.bounds_asked);
    REQUIRE(used_results.size() == fresh_results.size());
    for (const auto& [i, result] : fresh_results) {
      REQUIRE(used_results.count(i) == 1);
      const double value = used_results.at(i).value;
      CHECK((value == result.value || (std::isnan(value) && std::isnan(result.value))));
      CHECK(used_results.at(i).case_name == result.case_name);
    }
    ++searched;
    early_exits += fresh.early_exits;
  }
  CHECK(searched >= 5);
  // The test means something only where a warm start is used: some searches exit early.
  CHECK(early_exits > 0);
}
