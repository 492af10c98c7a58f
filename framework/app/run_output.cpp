#include "run_output.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>

namespace pilegrasp::app {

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
          {"fallback_segmentation", a.fallback_segmentation},
          {"descent_stop_above_m", number_or_null(a.descent_stop_above_m)},
          {"closed_width_m", number_or_null(a.closed_width_m)},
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


}  // namespace pilegrasp::app
