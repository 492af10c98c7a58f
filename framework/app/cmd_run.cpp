// `pilegrasp run --config C [--seed N] [--objects SPEC] [--out DIR]`: clears one pile with the
// configured pipeline and devices, printing each attempt and a summary. DIR/run.json is
// rewritten atomically after every attempt so nothing is lost if the run stops.
#include "command.hpp"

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

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// Image position of a table-frame point, or NaN when the frame has no extrinsics.
Eigen::Vector2d project(const RgbdFrame& f, const Eigen::Vector3d& p_table) {
  const Eigen::Vector4d pc = f.camera_to_table.inverse() * Eigen::Vector4d(p_table.x(), p_table.y(), p_table.z(), 1.0);
  if (pc.z() <= 0) return {kNaN, kNaN};
  return {f.intrinsics.fx * pc.x() / pc.z() + f.intrinsics.cx, f.intrinsics.fy * pc.y() / pc.z() + f.intrinsics.cy};
}

json attempt_json(const AttemptRecord& a, const RgbdFrame* frame) {
  const auto& g = a.grasp.grasp;
  json grasp = {{"x", g.centre.x()}, {"y", g.centre.y()}, {"z", g.approach_height_m}, {"yaw", g.yaw_rad}, {"width", g.width_m}};
  if (frame) {
    auto px = project(*frame, Eigen::Vector3d(g.centre.x(), g.centre.y(), g.approach_height_m));
    grasp["pixel"] = {number_or_null(px.x()), number_or_null(px.y())};
  }
  return {{"attempt", a.number},
          {"target_object", a.target_object},
          {"target_truth_id", a.target_truth_id ? json(*a.target_truth_id) : json(nullptr)},
          {"lifted_ids", a.lifted_ids},
          {"grasp", grasp},
          {"index", {{"name", a.index_name}, {"value", number_or_null(a.grasp.index.value)}}},
          {"outcome", to_string(a.outcome)},
          {"pushed_out", a.pushed_out},
          {"plan_ms", a.plan_ms},
          {"execute_s", a.execute_s},
          {"hypotheses_regenerated", a.hypotheses_regenerated},
          {"hypotheses_reused", a.hypotheses_reused},
          {"message", a.message}};
}

void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);  // atomic on POSIX within one file system
}

void write_overlay(const fs::path& path, const PlanResult& plan, const RgbdFrame& frame, const AttemptRecord* attempt) {
  if (frame.color.empty()) return;
  cv::Mat rgb(frame.height(), frame.width(), CV_8UC3, const_cast<std::uint8_t*>(frame.color.data()));
  cv::Mat img;
  cv::cvtColor(rgb, img, cv::COLOR_RGB2BGR);
  for (const auto& o : plan.scene.objects) {
    std::vector<std::vector<cv::Point>> contours(1);
    for (const auto& p : o.contour_px) contours[0].emplace_back(p.x(), p.y());
    for (const auto& h : o.holes_px) {
      contours.emplace_back();
      for (const auto& p : h) contours.back().emplace_back(p.x(), p.y());
    }
    cv::polylines(img, contours, true, cv::Scalar(255, 255, 0), 1);
    if (!o.contour_px.empty())
      cv::putText(img, std::to_string(o.id), cv::Point(o.contour_px[0].x(), o.contour_px[0].y()), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(255, 255, 255), 1);
  }
  if (plan.chosen) {
    const auto& g = plan.chosen->grasp;
    auto a = project(frame, g.contacts[0].position), b = project(frame, g.contacts[1].position);
    if (a.allFinite() && b.allFinite()) {
      cv::line(img, cv::Point2d(a.x(), a.y()), cv::Point2d(b.x(), b.y()), cv::Scalar(0, 0, 255), 2);
      cv::circle(img, cv::Point2d(a.x(), a.y()), 4, cv::Scalar(0, 0, 255), -1);
      cv::circle(img, cv::Point2d(b.x(), b.y()), 4, cv::Scalar(0, 0, 255), -1);
    }
    char text[160];
    std::snprintf(text, sizeof text, "attempt %d: object %d, %s = %.2f %s -> %s", attempt ? attempt->number : 0, g.object_id,
                  attempt ? attempt->index_name.c_str() : "", plan.chosen->index.value, plan.chosen->index.unit.c_str(),
                  attempt ? to_string(attempt->outcome) : "");
    cv::putText(img, text, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3);
    cv::putText(img, text, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1);
  }
  cv::imwrite(path.string(), img);
}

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
