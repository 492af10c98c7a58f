// `pilegrasp run --config C [--seed N] [--objects SPEC] [--out DIR]`: clears one pile with the
// configured pipeline and devices, printing each attempt and a summary. DIR/run.json is
// rewritten atomically after every attempt so nothing is lost if the run stops.
// `--dry-run --frames DIR [--camera K.yaml]`: plans from recorded frames, the arm and gripper
// replaced by their `<plugin>_dry_run` counterparts, which connect to nothing and print every
// message they would send as PORT<TAB>payload on stdout (the attempt lines go to stderr).
#include "command.hpp"
#include "frame_io.hpp"
#include "recorded_camera.hpp"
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
  bool dry_run = false;
  std::string frames;
  std::string camera;
  bool save_frames = false;
};

/// `<plugin>_dry_run` for the arm or gripper of the config, or a ConfigError saying which exist.
std::string dry_run_counterpart(const Host& host, const std::optional<PluginSelection>& sel, PluginKind kind, const std::string& key) {
  if (!sel) throw ConfigError(host.config.path, "--dry-run: the config has no " + key);
  if (sel->plugin.size() > 8 && sel->plugin.ends_with("_dry_run")) return sel->plugin;
  const std::string wanted = sel->plugin + "_dry_run";
  const DiscoveredPlugin* p = host.registry->find_any(wanted);
  if (p && p->entry.kind == kind) return wanted;
  std::string known;
  for (const auto& n : host.registry->names_of_kind(kind))
    if (n.ends_with("_dry_run")) known += (known.empty() ? "" : ", ") + n;
  throw ConfigError(host.config.path, "--dry-run: " + key + " plugin '" + sel->plugin + "' has no dry-run counterpart '" + wanted +
                                          "' (dry-run " + to_string(kind) + " plugins: " + (known.empty() ? "none" : known) + ")");
}

int run_command(const RunOptions& opt, const GlobalOptions& g) {
  std::vector<std::string> sets = opt.sets;
  if (!opt.objects.empty()) sets.push_back("devices.cell.params.objects=" + opt.objects);
  if (opt.save_frames && opt.out.empty()) throw InputError("--save-frames needs --out DIR (the frames go to DIR/frames)");
  if (opt.dry_run != !opt.frames.empty())
    throw InputError(opt.dry_run ? "--dry-run needs --frames DIR (a dry run does not open the camera)"
                                 : "--frames needs --dry-run (recorded frames must not drive a real arm)");
  std::unique_ptr<RecordedFramesCamera> recorded;
  if (opt.dry_run) {
    // Swap the arm and gripper for their dry-run counterparts before validation, so their
    // parameters are checked against the dry-run schemas (the real ones plus start state).
    const Host configured = load_host(opt.config, sets, g.plugin_paths);
    sets.push_back("devices.arm.plugin=" + dry_run_counterpart(configured, configured.config.arm, PluginKind::Arm, "devices.arm"));
    sets.push_back("devices.gripper.plugin=" +
                   dry_run_counterpart(configured, configured.config.gripper_device, PluginKind::Gripper, "devices.gripper"));
    std::optional<CameraFile> camera;
    std::string camera_path = opt.camera;
    if (camera_path.empty() && fs::is_regular_file(fs::path(opt.frames) / "camera.yaml")) camera_path = (fs::path(opt.frames) / "camera.yaml").string();
    if (!camera_path.empty()) camera = load_camera_file(camera_path);
    recorded = std::make_unique<RecordedFramesCamera>(list_recorded_frames(opt.frames), camera);
  }
  // In a dry run stdout carries only the device messages.
  std::ostream& info = opt.dry_run ? std::cerr : std::cout;
  Host host = load_host(opt.config, sets, g.plugin_paths);
  if (!host.config.gripper) throw ConfigError(opt.config, "run needs a `gripper:` description");
  Pipeline pipeline = build_pipeline(host, opt.seed);
  Devices devices = build_devices(host, opt.seed, std::move(recorded));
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
    doc["dry_run"] = opt.dry_run;
    if (s)
      doc["summary"] = {{"objects", s->objects},   {"removed", s->removed}, {"attempts", s->attempts},
                        {"grasp_success", s->grasp_success}, {"cleared", s->cleared},
                        {"stop_reason", to_string(s->stop_reason)}, {"stop_message", s->stop_message}};
    else
      doc["summary"] = nullptr;
    doc["attempts"] = attempts;
    write_atomically(out / "run.json", doc.dump(2));
  };
  const bool cell_has_truth = devices.cell->ground_truth().has_value();
  RunObserver observer;
  observer.on_attempt = [&](const AttemptRecord& a, const PlanResult& plan) {
    attempts.push_back(attempt_json(a, plan.scene.frame));
    const auto& gr = a.grasp.grasp;
    const std::string truth =
        !cell_has_truth ? "" : " (truth " + (a.target_truth_id ? std::to_string(*a.target_truth_id) : std::string("ghost")) + ")";
    info << "attempt " << a.number << ": object " << a.target_object << truth << ", grasp x=" << gr.centre.x()
              << " y=" << gr.centre.y() << " z=" << gr.approach_height_m << " yaw=" << gr.yaw_rad << " width=" << gr.width_m << ", "
              << a.index_name << " = " << a.grasp.index.value << " " << a.grasp.index.unit << " -> " << to_string(a.outcome)
              << (a.message.empty() ? "" : " (" + a.message + ")") << "\n";
    if (!out.empty() && plan.scene.frame) {
      char name[64];
      std::snprintf(name, sizeof name, "attempt_%03d.png", a.number);
      write_overlay(out / name, plan, *plan.scene.frame, &a);
      // The frame each attempt was planned on, replayable with `plan` or `run --dry-run --frames`.
      if (opt.save_frames) {
        std::snprintf(name, sizeof name, "attempt_%03d", a.number);
        write_rgbd((out / "frames").string(), name, *plan.scene.frame);
      }
    }
    write_run(false, nullptr);
  };
  RunSummary s = loop.run(observer);
  write_run(true, &s);
  info << "summary: " << s.removed << " of " << s.objects << " objects removed in " << s.attempts << " attempts, grasp success "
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
  cmd->add_flag("--dry-run", opt->dry_run, "connect to no device: print every arm/gripper message as PORT<TAB>payload");
  cmd->add_option("--frames", opt->frames, "with --dry-run: folder of recorded frames (*color*.png + *depth*.png|.npy, or .pcd)");
  cmd->add_flag("--save-frames", opt->save_frames, "with --out: write each attempt's frame to OUT/frames (colour, 0.1 mm depth PNG, camera.yaml)");
  cmd->add_option("--camera", opt->camera, "camera file for the recorded frames (default: FRAMES/camera.yaml)");
  cmd->callback([opt, &g, set_exit] { set_exit(run_command(*opt, g)); });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(run, setup_run);

}  // namespace pilegrasp::app
