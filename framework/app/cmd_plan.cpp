// `pilegrasp plan --config C --color X.png --depth Y.png|Y.npy [--camera K.yaml] --out DIR`
// and `pilegrasp plan --config C --pcd S.pcd --out DIR`: one frame in, DIR/plan.json (objects,
// every hypothesis with its filter reason or interference score and index value, the
// interference matrix, global scores, the chosen grasp, per-stage timings) and
// DIR/overlay.png drawn like the paper's Fig. 8 out.
#include "command.hpp"
#include "frame_io.hpp"
#include "run_output.hpp"

#include <pilegrasp/host.hpp>
#include <pilegrasp/planner.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numbers>

namespace pilegrasp::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct PlanOptions {
  std::string config;
  std::vector<std::string> sets;
  std::string color, depth, camera, pcd;
  std::string out;
  std::uint64_t seed = 1;
};

json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// True when the frame carries a table frame (given, or copied from the segmenter's fit).
bool can_project(const RgbdFrame& frame) { return frame.has_camera_to_table; }

json pixel_json(const RgbdFrame& frame, const Eigen::Vector3d& p) {
  if (!can_project(frame)) return {nullptr, nullptr};
  const Eigen::Vector2d px = project(frame, p);
  return {number_or_null(px.x()), number_or_null(px.y())};
}

json index_json(const IndexResult& r) {
  return {{"value", number_or_null(r.value)}, {"feasible", r.feasible}, {"score", number_or_null(r.score)},
          {"unit", r.unit}, {"case", r.case_name}};
}

json hypothesis_json(const GraspHypothesis& h, const IndexResult* index, const RgbdFrame& frame) {
  json contacts = json::array();
  for (const auto& c : h.contacts) contacts.push_back({{"position", vec_json(c.position)}, {"normal", vec_json(c.normal)}});
  return {{"object_id", h.object_id},
          {"index_in_object", h.index_in_object},
          {"contacts", contacts},
          {"x", h.centre.x()},
          {"y", h.centre.y()},
          {"z", h.approach_height_m},
          {"yaw", h.yaw_rad},
          {"width", h.width_m},
          {"pixel", pixel_json(frame, Eigen::Vector3d(h.centre.x(), h.centre.y(), h.approach_height_m))},
          {"rejected_reason", h.rejected() ? json(h.rejected_reason) : json(nullptr)},
          {"interference_score", number_or_null(h.interference_score)},
          {"index", index ? index_json(*index) : json(nullptr)}};
}

json plan_json(const PlanResult& r, const RgbdFrame& frame, const std::string& index_name) {
  json doc;
  doc["objects"] = json::array();
  for (const auto& o : r.scene.objects) doc["objects"].push_back(object_json(o));
  doc["hypotheses"] = json::array();
  for (std::size_t i = 0; i < r.hypotheses.size(); ++i) {
    const auto it = r.index_results.find(i);
    doc["hypotheses"].push_back(hypothesis_json(r.hypotheses[i], it == r.index_results.end() ? nullptr : &it->second, frame));
  }
  doc["interference"] = {{"object_ids", r.ranking.object_ids}, {"matrix", r.ranking.interference}};
  doc["global_scores"] = json::array();
  for (std::size_t i = 0; i < r.ranking.object_ids.size() && i < r.ranking.global_scores.size(); ++i)
    doc["global_scores"].push_back({{"object_id", r.ranking.object_ids[i]}, {"score", number_or_null(r.ranking.global_scores[i])}});
  doc["order"] = r.ranking.order;
  if (r.chosen) {
    const auto& g = r.chosen->grasp;
    const Eigen::Vector3d centre(g.centre.x(), g.centre.y(), g.approach_height_m);
    doc["chosen"] = {{"object_id", g.object_id},
                     {"index_in_object", g.index_in_object},
                     {"x", centre.x()},
                     {"y", centre.y()},
                     {"z", centre.z()},
                     {"yaw", g.yaw_rad},
                     {"width", g.width_m},
                     {"pixel", pixel_json(frame, centre)},
                     {"index", {{"name", index_name}, {"value", number_or_null(r.chosen->index.value)}, {"unit", r.chosen->index.unit}}}};
    doc["reason"] = nullptr;
  } else {
    doc["chosen"] = nullptr;
    doc["reason"] = r.reason;
  }
  const auto& t = r.timings_ms;
  doc["timings_ms"] = {{"segment", t.segment},           {"sample", t.sample}, {"filter", t.filter},
                       {"interference", t.interference}, {"robustness", t.robustness}, {"total", t.total}};
  doc["exact_evaluations"] = r.exact_evaluations;
  doc["early_exits"] = r.early_exits;
  return doc;
}

/// Fig. 8 style: every hypothesis the index valued is a segment between its contacts,
/// coloured by the value; hypotheses without a value (rejected by a filter or skipped by the
/// bounds) are thin grey; the chosen grasp is thick, outlined; a colour bar gives the units.
void write_plan_overlay(const fs::path& path, const PlanResult& r, const RgbdFrame& frame) {
  cv::Mat img;
  if (!frame.color.empty()) {
    cv::Mat rgb(frame.height(), frame.width(), CV_8UC3, const_cast<std::uint8_t*>(frame.color.data()));
    cv::cvtColor(rgb, img, cv::COLOR_RGB2BGR);
  } else {
    img = cv::Mat(frame.height(), frame.width(), CV_8UC3, cv::Scalar(40, 40, 40));
  }
  img = img * 0.6;  // dim the photo so the segments stand out
  for (const auto& o : r.scene.objects) {
    std::vector<std::vector<cv::Point>> contours(1);
    for (const auto& p : o.contour_px) contours[0].emplace_back(p.x(), p.y());
    for (const auto& h : o.holes_px) {
      contours.emplace_back();
      for (const auto& p : h) contours.back().emplace_back(p.x(), p.y());
    }
    cv::polylines(img, contours, true, cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
    if (!o.contour_px.empty())
      cv::putText(img, std::to_string(o.id), cv::Point(o.contour_px[0].x(), o.contour_px[0].y()), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1);
  }

  double lo = INFINITY, hi = -INFINITY;
  std::string unit;
  for (const auto& [i, res] : r.index_results)
    if (std::isfinite(res.value)) {
      lo = std::min(lo, res.value);
      hi = std::max(hi, res.value);
      unit = res.unit;
    }
  const bool has_values = lo <= hi;
  if (has_values && hi - lo < 1e-12) hi = lo + 1;  // one value: any colour is fine
  auto colour_of = [&](double v) {
    cv::Mat one(1, 1, CV_8UC1, cv::Scalar(std::clamp((v - lo) / (hi - lo), 0.0, 1.0) * 255.0));
    cv::Mat rgb;
    cv::applyColorMap(one, rgb, cv::COLORMAP_JET);
    const cv::Vec3b c = rgb.at<cv::Vec3b>(0, 0);
    return cv::Scalar(c[0], c[1], c[2]);
  };
  auto segment = [&](const GraspHypothesis& h, const cv::Scalar& colour, int thickness) {
    if (!can_project(frame)) return;
    const Eigen::Vector2d a = project(frame, h.contacts[0].position), b = project(frame, h.contacts[1].position);
    if (a.allFinite() && b.allFinite())
      cv::line(img, cv::Point2d(a.x(), a.y()), cv::Point2d(b.x(), b.y()), colour, thickness, cv::LINE_AA);
  };
  for (std::size_t i = 0; i < r.hypotheses.size(); ++i)
    if (!r.index_results.count(i)) segment(r.hypotheses[i], cv::Scalar(90, 90, 90), 1);
  // Low values first so the best grasps are drawn on top.
  std::vector<std::pair<double, std::size_t>> valued;
  for (const auto& [i, res] : r.index_results)
    if (std::isfinite(res.value)) valued.emplace_back(res.value, i);
  std::sort(valued.begin(), valued.end());
  for (const auto& [v, i] : valued) segment(r.hypotheses[i], colour_of(v), 1);
  if (r.chosen) {
    segment(r.chosen->grasp, cv::Scalar(255, 255, 255), 5);
    segment(r.chosen->grasp, has_values && std::isfinite(r.chosen->index.value) ? colour_of(r.chosen->index.value)
                                                                                 : cv::Scalar(0, 0, 255), 2);
    for (const auto& c : r.chosen->grasp.contacts) {
      if (!can_project(frame)) break;
      const Eigen::Vector2d p = project(frame, c.position);
      if (p.allFinite()) cv::circle(img, cv::Point2d(p.x(), p.y()), 4, cv::Scalar(255, 255, 255), -1, cv::LINE_AA);
    }
  }

  // Colour bar on the right, with its unit.
  const int bar_w = 14, margin = 10, bar_h = std::max(40, img.rows / 2);
  const int x0 = img.cols - bar_w - 60, y0 = margin + 16;
  if (has_values && x0 > 0) {
    for (int y = 0; y < bar_h; ++y) {
      const double v = hi - (hi - lo) * y / (bar_h - 1);
      cv::rectangle(img, cv::Rect(x0, y0 + y, bar_w, 1), colour_of(v), cv::FILLED);
    }
    cv::rectangle(img, cv::Rect(x0, y0, bar_w, bar_h), cv::Scalar(255, 255, 255), 1);
    char text[64];
    auto label = [&](double v, int y) {
      std::snprintf(text, sizeof text, "%.2f", v);
      cv::putText(img, text, cv::Point(x0 + bar_w + 4, y), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1);
    };
    label(hi, y0 + 8);
    label(lo, y0 + bar_h);
    const std::string caption = "index [" + (unit.empty() ? std::string("1") : unit) + "]";
    cv::putText(img, caption, cv::Point(x0 - 30, y0 - 6), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1);
  }
  char text[200];
  if (r.chosen)
    std::snprintf(text, sizeof text, "chosen: object %d, yaw %.0f deg, width %.1f mm, index %.2f %s", r.chosen->grasp.object_id,
                  r.chosen->grasp.yaw_rad * 180 / std::numbers::pi, r.chosen->grasp.width_m * 1000, r.chosen->index.value,
                  r.chosen->index.unit.c_str());
  else
    std::snprintf(text, sizeof text, "no grasp: %s", r.reason.c_str());
  if (!can_project(frame))
    cv::putText(img, "table frame fitted by the segmenter: grasps not drawn (give camera_to_table in --camera)",
                cv::Point(8, img.rows - 28), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 255), 1);
  cv::putText(img, text, cv::Point(8, img.rows - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 3);
  cv::putText(img, text, cv::Point(8, img.rows - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
  if (!cv::imwrite(path.string(), img)) throw std::runtime_error("cannot write " + path.string());
}

int plan_command(const PlanOptions& opt, const GlobalOptions& g) {
  const bool from_pcd = !opt.pcd.empty();
  if (from_pcd == (!opt.color.empty() || !opt.depth.empty()))
    throw InputError("plan: give either --color, --depth and --camera, or --pcd");
  if (!from_pcd && (opt.color.empty() || opt.depth.empty())) throw InputError("plan: --color and --depth go together");
  if (!from_pcd && opt.camera.empty())
    throw InputError("plan: --color/--depth need --camera K.yaml (the images carry no intrinsics)");
  Host host = load_host(opt.config, opt.sets, g.plugin_paths);
  if (!host.config.gripper) throw ConfigError(opt.config, "plan needs a `gripper:` description");
  RgbdFrame frame = from_pcd ? load_pcd(opt.pcd).frame : load_rgbd(opt.color, opt.depth, load_camera_file(opt.camera));
  Pipeline pipeline = build_pipeline(host, opt.seed);
  const PlannerOptions options = planner_options(host.config.loop);
  Planner planner(pipeline, *host.config.gripper, options);
  // One frame offline: no cell, so no inverse kinematics; the reachability filter keeps all.
  PlanResult result = planner.plan(frame);
  // As the pick loop does: no feasible grasp on the main segmentation -> the fallback's plan.
  bool used_fallback = false;
  if (!result.chosen && !result.scene.objects.empty() && pipeline.fallback) {
    Planner coarse_planner(*pipeline.fallback, *host.config.gripper, options);
    PlanResult coarse = coarse_planner.plan(frame);
    if (coarse.chosen) {
      std::cout << "main segmentation: " << result.reason << "; planned on the fallback segmentation\n";
      result = std::move(coarse);
      used_fallback = true;
    } else {
      result.reason += "; the fallback segmentation: " + coarse.reason;
    }
  }
  // Without camera_to_table in the input, draw in the table frame the segmenter fitted.
  if (!frame.has_camera_to_table && result.camera_to_table) {
    frame.camera_to_table = *result.camera_to_table;
    frame.has_camera_to_table = true;
  }

  const fs::path out = opt.out;
  fs::create_directories(out);
  json doc = plan_json(result, frame, pipeline.index_name);
  doc["config"] = fs::absolute(opt.config).string();
  doc["input"] = from_pcd ? json{{"pcd", opt.pcd}} : json{{"color", opt.color}, {"depth", opt.depth}, {"camera", opt.camera}};
  doc["index_name"] = pipeline.index_name;
  doc["gripper"] = host.config.gripper->name;
  doc["fallback_segmentation"] = used_fallback;
  write_atomically(out / "plan.json", doc.dump(2));
  write_plan_overlay(out / "overlay.png", result, frame);

  std::size_t kept = 0;
  for (const auto& h : result.hypotheses) kept += h.rejected() ? 0 : 1;
  std::cout << result.scene.objects.size() << " objects, " << result.hypotheses.size() << " hypotheses (" << kept
            << " pass the filters), " << result.exact_evaluations << " exact index evaluations\n";
  if (result.chosen) {
    const auto& c = *result.chosen;
    std::printf("chosen: object %d at x=%.4f y=%.4f z=%.4f m, yaw=%.4f rad, width=%.4f m, %s = %.3f %s\n", c.grasp.object_id,
                c.grasp.centre.x(), c.grasp.centre.y(), c.grasp.approach_height_m, c.grasp.yaw_rad, c.grasp.width_m,
                pipeline.index_name.c_str(), c.index.value, c.index.unit.c_str());
  } else {
    std::cout << "no grasp chosen: " << result.reason << "\n";
  }
  const auto& t = result.timings_ms;
  std::printf("timings [ms]: segment %.2f, sample %.2f, filter %.2f, interference %.2f, robustness %.2f, total %.2f\n", t.segment,
              t.sample, t.filter, t.interference, t.robustness, t.total);
  std::cout << "wrote " << (out / "plan.json").string() << " and " << (out / "overlay.png").string() << "\n";
  return 0;
}

void setup_plan(CLI::App& root, GlobalOptions& g, std::function<void(int)> set_exit) {
  auto* cmd = root.add_subcommand("plan", "plan one grasp on one RGB-D frame (writes plan.json and overlay.png)");
  auto opt = std::make_shared<PlanOptions>();
  cmd->add_option("--config", opt->config, "config file (pipeline + gripper)")->required();
  cmd->add_option("--color", opt->color, "colour image (PNG)");
  cmd->add_option("--depth", opt->depth, "depth image: 16-bit PNG (depth_scale of the camera file) or float32 .npy in metres");
  cmd->add_option("--camera", opt->camera, "camera file (YAML: width, height, fx, fy, cx, cy, depth_scale, camera_to_table)");
  cmd->add_option("--pcd", opt->pcd, "organised point cloud (x y z rgb), instead of --color/--depth");
  cmd->add_option("--out", opt->out, "output folder")->required();
  cmd->add_option("--seed", opt->seed, "seed of every seeded step");
  cmd->add_option("--set", opt->sets, "override KEY.PATH=YAML_VALUE (repeatable)");
  cmd->callback([opt, &g, set_exit] { set_exit(plan_command(*opt, g)); });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(plan, setup_plan);

}  // namespace pilegrasp::app
