// `pilegrasp segment --config C (--color X.png --depth Y.png|Y.npy [--camera K.yaml] | --pcd S.pcd)
//  --out DIR`: runs the configured segmenter on one recorded frame and writes DIR/labels.png
// (16-bit, 0 = none, else object id), DIR/objects.json and DIR/overlay.png.
#include "command.hpp"
#include "frame_io.hpp"

#include <pilegrasp/host.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace pilegrasp::app {
namespace {

namespace fs = std::filesystem;

struct SegmentOptions {
  std::string config, color, depth, camera, pcd, out;
  std::vector<std::string> sets;
};

void write_overlay_image(const fs::path& path, const RgbdFrame& frame, const std::vector<DetectedObject>& objects) {
  cv::Mat rgb(frame.height(), frame.width(), CV_8UC3, const_cast<std::uint8_t*>(frame.color.data()));
  cv::Mat img;
  cv::cvtColor(rgb, img, cv::COLOR_RGB2BGR);
  for (const auto& o : objects) {
    // A distinct colour per id (golden-angle hue steps).
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((o.id * 47) % 180, 255, 255)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Scalar colour(bgr.at<cv::Vec3b>(0)[0], bgr.at<cv::Vec3b>(0)[1], bgr.at<cv::Vec3b>(0)[2]);
    std::vector<std::vector<cv::Point>> contours(1);
    for (const auto& p : o.contour_px) contours[0].emplace_back(p.x(), p.y());
    for (const auto& h : o.holes_px) {
      contours.emplace_back();
      for (const auto& p : h) contours.back().emplace_back(p.x(), p.y());
    }
    cv::polylines(img, contours, true, colour, 2);
    cv::Point2d c(0, 0);
    for (const auto& p : contours[0]) c += cv::Point2d(p.x, p.y);
    if (!contours[0].empty()) c *= 1.0 / static_cast<double>(contours[0].size());
    cv::putText(img, std::to_string(o.id), c, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3);
    cv::putText(img, std::to_string(o.id), c, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1);
  }
  if (!cv::imwrite(path.string(), img)) throw std::runtime_error("cannot write " + path.string());
}

int run_segment(const SegmentOptions& opt, const GlobalOptions& g) {
  const bool have_pcd = !opt.pcd.empty();
  if (have_pcd == (!opt.color.empty() || !opt.depth.empty()))
    throw InputError("segment: give either --pcd, or --color and --depth");
  if (!have_pcd && (opt.color.empty() || opt.depth.empty())) throw InputError("segment: --color and --depth go together");
  if (!have_pcd && opt.camera.empty())
    throw InputError("segment: --camera K.yaml is needed with --color/--depth (the intrinsics are not in the images)");
  Host host = load_host(opt.config, opt.sets, g.plugin_paths);
  if (!host.config.segmenter) throw ConfigError(opt.config, "segment needs a `pipeline.segmenter` selection");
  RgbdFrame frame;
  if (have_pcd) {
    frame = load_pcd(opt.pcd).frame;
    if (!opt.camera.empty()) {
      const CameraFile cam = load_camera_file(opt.camera);
      if (cam.camera_to_table) { frame.camera_to_table = *cam.camera_to_table; frame.has_camera_to_table = true; }
    }
  } else {
    frame = load_rgbd(opt.color, opt.depth, load_camera_file(opt.camera));
  }
  PluginContext ctx;
  ctx.instance_name = "pipeline.segmenter";
  ctx.seed = 1;
  auto segmenter = create_selected<Segmenter>(host, *host.config.segmenter, ctx);
  const auto objects = segmenter->segment(frame);
  spdlog::info("{}: {} objects in {:.1f} ms", host.config.segmenter->plugin, objects.size(), segmenter->last_call_ms());

  const fs::path out(opt.out);
  fs::create_directories(out);
  std::vector<std::uint16_t> labels(static_cast<std::size_t>(frame.width()) * frame.height(), 0);
  for (const auto& o : objects) {
    // Masks are stored over the object's rectangle; later objects overwrite earlier ones.
    const Mask& m = o.mask;
    if (m.width != frame.width() || m.height != frame.height() || !m.consistent()) continue;
    for (int v = 0; v < m.roi_height; ++v)
      for (int u = 0; u < m.roi_width; ++u)
        if (m.data[static_cast<std::size_t>(v) * m.roi_width + u])
          labels[static_cast<std::size_t>(v + m.roi_y) * frame.width() + (u + m.roi_x)] = static_cast<std::uint16_t>(o.id);
  }
  write_label_png((out / "labels.png").string(), labels, frame.width(), frame.height());
  {
    std::ofstream f(out / "objects.json");
    f << objects_json(objects).dump(1) << "\n";
    if (!f) throw std::runtime_error("cannot write " + (out / "objects.json").string());
  }
  write_overlay_image(out / "overlay.png", frame, objects);
  for (const auto& o : objects)
    std::cout << "object " << o.id << ": centroid (" << o.centroid_m.x() << ", " << o.centroid_m.y() << ", " << o.centroid_m.z()
              << ") m, area " << o.area_m2 * 1e4 << " cm^2, top " << o.top_height_m * 1e3 << " mm, holes " << o.holes_m.size()
              << ", confidence " << o.confidence << "\n";
  std::cout << objects.size() << " objects; wrote " << (out / "labels.png").string() << ", objects.json, overlay.png\n";
  return 0;
}

void setup_segment(CLI::App& root, GlobalOptions& g, std::function<void(int)> set_exit) {
  auto opt = std::make_shared<SegmentOptions>();
  auto* cmd = root.add_subcommand("segment", "segment one recorded frame with the configured segmenter");
  cmd->add_option("--config", opt->config, "configuration file (pipeline.segmenter)")->required();
  cmd->add_option("--color", opt->color, "colour image (PNG)");
  cmd->add_option("--depth", opt->depth, "depth: 16-bit PNG (depth_scale m per unit) or float32 .npy in metres");
  cmd->add_option("--camera", opt->camera, "camera file: width, height, fx, fy, cx, cy, [depth_scale], [camera_to_table]");
  cmd->add_option("--pcd", opt->pcd, "organised PCD with x y z rgb/rgba (instead of --color/--depth)");
  cmd->add_option("--out", opt->out, "output folder")->required();
  cmd->add_option("--set", opt->sets, "override a config value, KEY=VALUE (repeatable)");
  cmd->callback([opt, &g, set_exit] { set_exit(run_segment(*opt, g)); });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(segment, setup_segment);

}  // namespace pilegrasp::app
