// Segmentation quality on the real scenes in ../shared/data, through the same code path as
// `pilegrasp segment` + `pilegrasp eval-segmentation`: the config is loaded by the host, the
// segmenter plugin is created from it, frames come from the host's readers. Skips when the data
// folder is absent.
#include <catch2/catch.hpp>

#include "frame_io.hpp"
#include "segmentation_metrics.hpp"

#include <pilegrasp/host.hpp>

#include <filesystem>
#include <string>

using namespace pilegrasp;
namespace fs = std::filesystem;

namespace {

const fs::path kData = fs::path(PILEGRASP_SHARED_DATA_DIR) / "rgbd";
const fs::path kConfigs = fs::path(PILEGRASP_SOURCE_DIR) / "configs";

std::vector<DetectedObject> segment_with(const fs::path& config, const RgbdFrame& frame) {
  Host host = load_host(config.string(), {}, {PILEGRASP_PLUGIN_BUILD_DIR});
  REQUIRE(host.config.segmenter);
  PluginContext ctx;
  ctx.instance_name = "pipeline.segmenter";
  ctx.seed = 1;  // as `pilegrasp segment`
  auto segmenter = create_selected<Segmenter>(host, *host.config.segmenter, ctx);
  return segmenter->segment(frame);
}

/// The label image `pilegrasp segment` writes (later objects overwrite earlier ones).
std::vector<std::uint32_t> label_image(const std::vector<DetectedObject>& objects, std::size_t pixels) {
  std::vector<std::uint32_t> labels(pixels, 0);
  for (const auto& o : objects) {
    const Mask& m = o.mask;
    REQUIRE(m.consistent());
    REQUIRE(static_cast<std::size_t>(m.width) * m.height == pixels);
    for (int v = m.roi_y; v < m.roi_y + m.roi_height; ++v)
      for (int u = m.roi_x; u < m.roi_x + m.roi_width; ++u)
        if (m.at(u, v)) labels[static_cast<std::size_t>(v) * m.width + u] = static_cast<std::uint32_t>(o.id);
  }
  return labels;
}

}  // namespace

TEST_CASE("mOSD Kinect scenes: object F1 of depth_clusters (configs/segment_mosd.yaml)", "[perception][data]") {
  const fs::path dir = kData / "mosd";
  if (!fs::exists(dir / "test16.pcd")) {
    WARN("skipped: " << dir.string() << " is absent (the shared data folder is not available)");
    return;
  }
  int true_objects = 0, predicted = 0, matched = 0, under = 0;
  for (const char* scene : {"test16", "test24", "test28", "test44", "test49"}) {
    const app::PcdFrame pcd = app::load_pcd((dir / (std::string(scene) + ".pcd")).string());
    const auto objects = segment_with(kConfigs / "segment_mosd.yaml", pcd.frame);
    std::vector<std::uint32_t> truth;
    std::vector<std::uint8_t> ignore;
    app::osd_truth(pcd.labels, truth, ignore);
    const auto s = app::score_segmentation(label_image(objects, pcd.labels.size()), truth, ignore, 0.5);
    INFO(scene << ": matched " << s.matched << " of " << s.true_objects << ", predicted " << s.predicted_objects
                << ", under-segmented " << s.under_segmented);
    CHECK(s.matched >= s.true_objects - 1);  // at most one object missed per scene
    true_objects += s.true_objects;
    predicted += s.predicted_objects;
    matched += s.matched;
    under += s.under_segmented;
  }
  const double precision = static_cast<double>(matched) / predicted, recall = static_cast<double>(matched) / true_objects;
  const double f1 = 2 * precision * recall / (precision + recall);
  INFO("mOSD: " << matched << " matched of " << true_objects << " true, " << predicted << " predicted, F1 " << f1);
  CHECK(true_objects == 19);
  // Measured 0.974 (19 of 19 matched, one extra segment: a box cut in two by the can in front of
  // it, which the truth counts as one object). 0.90 allows one more missed object and one more
  // extra segment before failing, and stays above the 0.85 target.
  CHECK(f1 >= 0.90);
  CHECK(under <= 1);  // the failure the crease edges fixed: touching objects merged (was 5)
}

TEST_CASE("GQ-CNN Primesense pile: foreground IoU of table_watershed (configs/segment_gqcnn.yaml)", "[perception][data]") {
  const fs::path dir = kData / "gqcnn_primesense" / "data" / "examples" / "clutter" / "primesense";
  if (!fs::exists(dir / "depth_0.npy")) {
    WARN("skipped: " << dir.string() << " is absent (the shared data folder is not available)");
    return;
  }
  const auto camera = app::load_camera_file((kConfigs / "cameras" / "primesense_overhead.yaml").string());
  const RgbdFrame frame = app::load_rgbd((dir / "color_2.png").string(), (dir / "depth_2.npy").string(), camera);
  const auto objects = segment_with(kConfigs / "segment_gqcnn.yaml", frame);
  int w = 0, h = 0;
  const auto mask16 = app::read_label_png((dir / "segmask_2.png").string(), w, h);
  REQUIRE(w == frame.width());
  REQUIRE(h == frame.height());
  const std::vector<std::uint32_t> truth(mask16.begin(), mask16.end());
  const double iou = app::foreground_iou(label_image(objects, truth.size()), truth);
  INFO("pile 2: foreground IoU " << iou << ", " << objects.size() << " objects");
  // Measured 0.866 on this pile (0.77-0.87 over the five); 0.8 leaves room for small changes in
  // the table fit while still failing if the board or the clutter around it leaks in.
  CHECK(iou >= 0.80);
}
