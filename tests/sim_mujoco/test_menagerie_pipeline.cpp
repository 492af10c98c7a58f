// The whole sim_paper pipeline with the menagerie Robotiq 2F-85 (configs/sim_paper_menagerie.yaml):
// one paper11 object alone on the table is picked, loaded through the plugins as `pilegrasp run`
// loads them. Skips with a WARN when the shared data (the third-party model) is absent.
#include <catch2/catch.hpp>

#include <pilegrasp/host.hpp>
#include <pilegrasp/pick_loop.hpp>

#include <filesystem>
#include <string>

using namespace pilegrasp;

TEST_CASE("sim_paper_menagerie: a paper11 object alone is picked by the pipeline with the menagerie 2F-85",
          "[sim][menagerie][pipeline]") {
  const std::string model = std::string(PILEGRASP_SHARED_DATA_DIR) + "/meshes/robotiq_2f85/robotiq_2f85/2f85.xml";
  if (!std::filesystem::exists(model)) {
    WARN("skipped: " << model << " not found (shared data absent)");
    return;
  }
  const std::string config = std::string(PILEGRASP_SOURCE_DIR) + "/configs/sim_paper_menagerie.yaml";
  // The wooden block (seed 108, as in tests/pipeline): its straight sides give the 2F-85's
  // linkage room, so this checks the hand and the wiring, not the planner's clearance model.
  // Three attempts, as the precondition test allows.
  const std::uint64_t seed = 108;
  Host host = load_host(config,
                        {"devices.cell.params.only_object=wooden_block", "loop.max_attempts=3",
                         "devices.gripper.params.menagerie_path=" + model},
                        {PILEGRASP_PLUGIN_BUILD_DIR});
  Pipeline pipeline = build_pipeline(host, seed);
  Devices devices = build_devices(host, seed);
  REQUIRE(devices.cell->reset(seed));
  REQUIRE(devices.gripper->activate());
  PickLoop loop(pipeline, devices, *host.config.gripper, host.config.loop);
  const RunSummary summary = loop.run();
  INFO(summary.attempts << " attempts, stop " << to_string(summary.stop_reason) << " (" << summary.stop_message << ")");
  CHECK(summary.objects == 1);
  CHECK(summary.removed == 1);
  CHECK(summary.cleared);
  REQUIRE_FALSE(loop.attempts().empty());
  CHECK(loop.attempts().back().lifted_ids == std::vector<int>{0});
}

// Measurement, not a check (run by hand: test_sim_menagerie_pipeline "[.measure]"): each
// paper11 object alone (seed 100 + i, one resting pose each, as tests/pipeline), picked with the
// primitive hand (sim_paper.yaml) and with the menagerie 2F-85 (sim_paper_menagerie.yaml).
TEST_CASE("measure: paper11 objects alone, primitive vs menagerie hand", "[.measure]") {
  const std::vector<std::string> names = {"bath_duck", "squeaky_ball", "squeaking_eggs", "whiteboard_eraser", "spoons", "plastic_toy",
                                          "tape_roll", "marker", "sponge", "bottle", "wooden_block"};
  for (const char* file : {"sim_paper.yaml", "sim_paper_menagerie.yaml"}) {
    int first_try = 0, cleared = 0, attempts = 0;
    std::string line;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::uint64_t seed = 100 + i;
      Host host = load_host(std::string(PILEGRASP_SOURCE_DIR) + "/configs/" + file,
                            {"devices.cell.params.only_object=" + names[i], "loop.max_attempts=3"}, {PILEGRASP_PLUGIN_BUILD_DIR});
      Pipeline pipeline = build_pipeline(host, seed);
      Devices devices = build_devices(host, seed);
      REQUIRE(devices.cell->reset(seed));
      REQUIRE(devices.gripper->activate());
      PickLoop loop(pipeline, devices, *host.config.gripper, host.config.loop);
      const RunSummary s = loop.run();
      first_try += s.cleared && s.attempts == 1;
      cleared += s.cleared;
      attempts += s.attempts;
      line += names[i] + ":" + (s.cleared ? "ok" : to_string(s.stop_reason)) + "/" + std::to_string(s.attempts) + " ";
    }
    WARN(file << ": first try " << first_try << "/11, cleared within 3 attempts " << cleared << "/11, attempts " << attempts
              << " | " << line);
  }
}

// Measurement (by hand: test_sim_menagerie_pipeline "[.measure_pile]"): one 11-object paper11
// pile (seed 1), 15 attempts at most, with each hand.
TEST_CASE("measure: one paper11 pile, primitive vs menagerie hand", "[.measure_pile]") {
  for (const char* file : {"sim_paper.yaml", "sim_paper_menagerie.yaml"}) {
    const std::uint64_t seed = 1;
    Host host = load_host(std::string(PILEGRASP_SOURCE_DIR) + "/configs/" + file, {"loop.max_attempts=15"}, {PILEGRASP_PLUGIN_BUILD_DIR});
    Pipeline pipeline = build_pipeline(host, seed);
    Devices devices = build_devices(host, seed);
    REQUIRE(devices.cell->reset(seed));
    REQUIRE(devices.gripper->activate());
    PickLoop loop(pipeline, devices, *host.config.gripper, host.config.loop);
    const RunSummary s = loop.run();
    std::string outcomes;
    for (const auto& a : loop.attempts()) outcomes += std::string(to_string(a.outcome)) + " ";
    WARN(file << ": removed " << s.removed << "/" << s.objects << " in " << s.attempts << " attempts, success " << s.grasp_success
              << ", stop " << to_string(s.stop_reason) << " | " << outcomes);
  }
}
