// `pilegrasp run --config C [--seed N] [--objects SPEC] [--out DIR]`: clears one pile with the
// configured pipeline and devices, printing each attempt and a summary. DIR/run.json is
// rewritten atomically after every attempt so nothing is lost if the run stops.
#include "command.hpp"
#include "run_output.hpp"

#include <pilegrasp/host.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace pilegrasp::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
struct RunOptions {
  std::string config;
  std::vector<std::string> sets;
  std::uint64_t seed = 1;
  std::string objects;
  std::string out;
};

int run_command(const RunOptions& opt, const GlobalOptions& g) {
  std::vector<std::string> sets = opt.sets;
  if (!opt.objects.empty()) sets.push_back("devices.cell.params.objects=" + opt.objects);
  Host host = load_host(opt.config, sets, g.plugin_paths);
  if (!host.config.gripper) throw ConfigError(opt.config, "run needs a `gripper:` description");
  Pipeline pipeline = build_pipeline(host, opt.seed);
  Devices devices = build_devices(host, opt.seed);
  if (Status s = devices.cell->reset(opt.seed); !s) {
    std::cerr << "error: cell reset failed: " << s.message << "\n";
    return 1;
  }
  if (Status s = devices.gripper->activate(); !s) {
    std::cerr << "error: gripper activation failed: " << s.message << "\n";
    return 1;
  }
  fs::path out;
  if (!opt.out.empty()) {
    out = opt.out;
    fs::create_directories(out);
  }
  PickLoop loop(pipeline, devices, *host.config.gripper, host.config.loop);
  json attempts = json::array();
  json summary_json;
  auto write_run = [&](bool final_write, const RunSummary* s) {
    if (out.empty()) return;
    json doc;
    doc["config"] = fs::absolute(opt.config).string();
    doc["seed"] = opt.seed;
    doc["index"] = pipeline.index_name;
    doc["complete"] = final_write;
    if (s)
      doc["summary"] = {{"objects", s->objects},   {"removed", s->removed}, {"attempts", s->attempts},
                        {"grasp_success", s->grasp_success}, {"cleared", s->cleared},
                        {"stop_reason", to_string(s->stop_reason)}, {"stop_message", s->stop_message}};
    else
      doc["summary"] = nullptr;
    doc["attempts"] = attempts;
    write_atomically(out / "run.json", doc.dump(2));
  };
  RunObserver observer;
  observer.on_attempt = [&](const AttemptRecord& a, const PlanResult& plan) {
    attempts.push_back(attempt_json(a, plan.scene.frame));
    const auto& gr = a.grasp.grasp;
    std::cout << "attempt " << a.number << ": object " << a.target_object << " (truth "
              << (a.target_truth_id ? std::to_string(*a.target_truth_id) : std::string("ghost")) << "), grasp x=" << gr.centre.x()
              << " y=" << gr.centre.y() << " z=" << gr.approach_height_m << " yaw=" << gr.yaw_rad << " width=" << gr.width_m << ", "
              << a.index_name << " = " << a.grasp.index.value << " " << a.grasp.index.unit << " -> " << to_string(a.outcome)
              << (a.message.empty() ? "" : " (" + a.message + ")") << "\n";
    if (!out.empty() && plan.scene.frame) {
      char name[64];
      std::snprintf(name, sizeof name, "attempt_%03d.png", a.number);
      write_overlay(out / name, plan, *plan.scene.frame, &a);
    }
    write_run(false, nullptr);
  };
  RunSummary s = loop.run(observer);
  write_run(true, &s);
  std::cout << "summary: " << s.removed << " of " << s.objects << " objects removed in " << s.attempts << " attempts, grasp success "
            << s.grasp_success * 100.0 << " %, " << (s.cleared ? "cleared" : "not cleared") << " (" << to_string(s.stop_reason)
            << (s.stop_message.empty() ? "" : ": " + s.stop_message) << ")\n";
  return s.stop_reason == StopReason::Fault ? 1 : 0;
}

void setup_run(CLI::App& root, GlobalOptions& g, std::function<void(int)> set_exit) {
  auto* cmd = root.add_subcommand("run", "clear one pile with the configured pipeline and devices");
  auto opt = std::make_shared<RunOptions>();
  cmd->add_option("--config", opt->config, "config file")->required();
  cmd->add_option("--seed", opt->seed, "seed of the pile and of every seeded step");
  cmd->add_option("--objects", opt->objects, "object set: paper11, random:N, or a folder of meshes");
  cmd->add_option("--out", opt->out, "output folder for run.json and overlays");
  cmd->add_option("--set", opt->sets, "override KEY.PATH=YAML_VALUE (repeatable)");
  cmd->callback([opt, &g, set_exit] { set_exit(run_command(*opt, g)); });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(run, setup_run);

}  // namespace pilegrasp::app
