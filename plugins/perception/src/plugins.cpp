// Plugin shim: table_watershed and depth_clusters (Segmenter), frame_difference (ChangeDetector).
#include <boost/dll/alias.hpp>
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp_perception/perception.hpp>

#include <cmath>

namespace {

using pilegrasp::ParamBuilder;
using pilegrasp::ParamSchema;
using pilegrasp::Parameters;
namespace pp = pilegrasp::perception;

// Parameters shared by both segmenters: table model, object extraction, footprint.
ParamSchema common_schema() {
  return {
      ParamBuilder("table").word("auto", {"auto", "frame", "fit"})
          .doc("table plane: the frame's camera_to_table (frame), a RANSAC fit (fit), or frame when present (auto)"),
      ParamBuilder("plane_inlier_distance").number(0.01).range(1e-4, 0.2).unit("m").doc("RANSAC inlier band of the table fit"),
      ParamBuilder("plane_iterations").integer(300).range(10, 100000).unit("1").doc("RANSAC iterations of the table fit"),
      ParamBuilder("plane_max_tilt_deg").number(75).range(0, 90).unit("deg")
          .doc("largest angle between the table normal and the optical axis accepted by the fit"),
      ParamBuilder("min_height").number(0.008).range(0, 1).unit("m").doc("pixels at or below this height are table"),
      ParamBuilder("max_height").number(0.5).range(0, 5).unit("m").doc("pixels above this height are not objects on the table"),
      ParamBuilder("workspace").numbers({}).unit("m")
          .doc("table-frame rectangle [x_min, x_max, y_min, y_max] limiting what is segmented; empty = everything"),
      ParamBuilder("table_color").word("none", {"none", "hsv"}).doc("remove table-coloured pixels (hsv ranges below)"),
      ParamBuilder("table_hue_range_deg").numbers({0, 360}, 2).range(0, 360).unit("deg")
          .doc("table hue range [min, max]; wraps around when min > max"),
      ParamBuilder("table_saturation_range").numbers({0, 1}, 2).range(0, 1).unit("1").doc("table saturation range [min, max]"),
      ParamBuilder("table_value_range").numbers({0, 1}, 2).range(0, 1).unit("1").doc("table value (brightness) range [min, max]"),
      ParamBuilder("open_px").integer(1).range(0, 20).unit("px").doc("radius of the opening that removes speckle"),
      ParamBuilder("close_px").integer(2).range(0, 20).unit("px").doc("radius of the closing that fills depth drop-outs"),
      ParamBuilder("min_area_px").integer(80).range(1, 1000000).unit("px").doc("mask parts smaller than this are noise"),
      ParamBuilder("footprint").word("projected_points", {"projected_points", "top_height_lift"})
          .doc("polygon from the points projected onto the table, or the image contour lifted at the top height"),
      ParamBuilder("cell_size").number(0.001).range(1e-4, 0.05).unit("m").doc("top-view raster cell"),
      ParamBuilder("polygon_tolerance").number(0.001).range(0, 0.05).unit("m").doc("polygon simplification tolerance"),
      ParamBuilder("top_height_quantile").number(0.95).range(0.5, 1).unit("1").doc("quantile of heights taken as the top"),
      ParamBuilder("min_hole_area").number(1e-4).range(0, 1).unit("m^2").doc("smaller holes are depth drop-outs"),
      ParamBuilder("min_object_area").number(2e-4).range(0, 1).unit("m^2").doc("smaller footprints are dropped"),
      ParamBuilder("close_cells").integer(2).range(0, 50).unit("1").doc("closing radius on the top-view raster (cells)"),
  };
}

pp::TableSource table_source(const std::string& w) {
  return w == "frame" ? pp::TableSource::Frame : w == "fit" ? pp::TableSource::Fit : pp::TableSource::Auto;
}

void read_common(const Parameters& p, pp::TableSource& table, pp::PlaneFitOptions& fit,
                 pp::ExtractionOptions& ex, pp::FootprintOptions& fp) {
  table = table_source(p.get_string("table"));
  fit.inlier_distance = p.get_double("plane_inlier_distance");
  fit.iterations = static_cast<int>(p.get_int("plane_iterations"));
  fit.max_tilt_deg = p.get_double("plane_max_tilt_deg");
  ex.min_height = p.get_double("min_height");
  ex.max_height = p.get_double("max_height");
  if (ex.max_height <= ex.min_height)
    throw pilegrasp::ConfigError("", "max_height must be larger than min_height");
  const auto& ws = p.get_doubles("workspace");
  if (!ws.empty()) {
    if (ws.size() != 4 || !(ws[0] < ws[1]) || !(ws[2] < ws[3]))
      throw pilegrasp::ConfigError("", "workspace must be [x_min, x_max, y_min, y_max] with min < max");
    ex.workspace = {ws[0], ws[1], ws[2], ws[3]};
  }
  ex.table_color.enabled = p.get_string("table_color") == "hsv";
  const auto& hue = p.get_doubles("table_hue_range_deg");
  const auto& sat = p.get_doubles("table_saturation_range");
  const auto& val = p.get_doubles("table_value_range");
  ex.table_color.hue_min_deg = hue[0];
  ex.table_color.hue_max_deg = hue[1];
  ex.table_color.saturation_min = sat[0];
  ex.table_color.saturation_max = sat[1];
  ex.table_color.value_min = val[0];
  ex.table_color.value_max = val[1];
  ex.open_px = static_cast<int>(p.get_int("open_px"));
  ex.close_px = static_cast<int>(p.get_int("close_px"));
  ex.min_area_px = static_cast<int>(p.get_int("min_area_px"));
  fp.mode = p.get_string("footprint") == "top_height_lift" ? pp::FootprintMode::TopHeightLift
                                                           : pp::FootprintMode::ProjectedPoints;
  fp.cell_size = p.get_double("cell_size");
  fp.polygon_tolerance = p.get_double("polygon_tolerance");
  fp.top_height_quantile = p.get_double("top_height_quantile");
  fp.min_hole_area = p.get_double("min_hole_area");
  fp.min_area = p.get_double("min_object_area");
  fp.close_cells = static_cast<int>(p.get_int("close_cells"));
}

ParamSchema with(ParamSchema base, const ParamSchema& extra) {
  base.insert(base.end(), extra.begin(), extra.end());
  return base;
}

class TableWatershed final : public pilegrasp::Segmenter {
 public:
  static ParamSchema schema() {
    return with(common_schema(), {
        ParamBuilder("marker_distance_ratio").number(0.6).range(0, 1).unit("1")
            .doc("over-segmentation knob: markers are pixels at least this fraction of their region's largest "
                 "distance from an edge; higher = more, smaller markers = more over-segmentation"),
        ParamBuilder("min_marker_distance_px").number(2).range(0, 100).unit("px").doc("thinner marker regions are ignored"),
        ParamBuilder("color_edge_threshold").number(40).range(0, 255).unit("1")
            .doc("grey-level step that separates objects (0 = no colour edges)"),
        ParamBuilder("depth_edge_threshold").number(0.01).range(0, 1).unit("m")
            .doc("height step between neighbouring pixels that separates objects (0 = no depth edges)"),
        ParamBuilder("depth_gain").number(1000).range(0, 1e5).unit("1/m").doc("grey levels per metre of height in the flooded image"),
        ParamBuilder("merge_edgeless_fraction").number(0.3).range(0, 1).unit("1")
            .doc("neighbouring segments whose common border is less than this fraction colour/depth edge are merged "
                 "(0 keeps every distance-transform split: more over-segmentation)"),
        ParamBuilder("wall_slope_deg").number(60).range(0, 90).unit("deg")
            .doc("surfaces steeper than this are side walls and join the object they hang from (90 disables)"),
        ParamBuilder("min_segment_area_px").integer(150).range(1, 1000000).unit("px")
            .doc("smaller watershed segments merge into their longest-border neighbour"),
        ParamBuilder("downscale").integer(1).range(1, 2).unit("1")
            .doc("2: the watershed runs on 2x2 blocks (outlines stay full resolution, borders between "
                 "touching objects are quantised to 2 px; faster, object F1 on synthetic piles 0.89 "
                 "instead of 0.93); 1: full resolution"),
        ParamBuilder("watershed").boolean(true)
            .doc("false: no watershed split (the paper's Fig. 3 ablation): every connected region of the "
                 "table-removed mask is one object (no colour/depth edges, one marker per region)"),
    });
  }
 protected:
  void do_configure(const Parameters& p) override {
    read_common(p, options_.table, options_.plane_fit, options_.extraction, options_.footprint);
    auto& w = options_.watershed;
    w.marker_distance_ratio = p.get_double("marker_distance_ratio");
    w.min_marker_distance_px = p.get_double("min_marker_distance_px");
    w.color_edge_threshold = p.get_double("color_edge_threshold");
    w.depth_edge_threshold = p.get_double("depth_edge_threshold");
    w.depth_gain = p.get_double("depth_gain");
    w.min_segment_area_px = static_cast<int>(p.get_int("min_segment_area_px"));
    w.merge_edgeless_fraction = p.get_double("merge_edgeless_fraction");
    w.wall_slope_deg = p.get_double("wall_slope_deg");
    w.downscale = static_cast<int>(p.get_int("downscale"));
    if (!p.get_bool("watershed")) {
      // Without edges every mask pixel is a marker, so each connected region floods as one.
      w.color_edge_threshold = 0;
      w.depth_edge_threshold = 0;
      w.marker_distance_ratio = 0;
      w.min_marker_distance_px = 0;
    }
  }
  std::vector<pilegrasp::DetectedObject> do_segment(const pilegrasp::RgbdFrame& frame) override {
    Eigen::Matrix4d used;
    auto objects = pp::segment_table_watershed(frame, options_, &used);
    report_camera_to_table(used);
    return objects;
  }
 private:
  pp::TableWatershedOptions options_;
};

class DepthClusters final : public pilegrasp::Segmenter {
 public:
  static ParamSchema schema() {
    return with(common_schema(), {
        ParamBuilder("cluster_tolerance").number(0.01).range(1e-4, 0.5).unit("m")
            .doc("largest 3-D distance between neighbouring pixels of one cluster"),
        ParamBuilder("cluster_tolerance_per_metre").number(0.005).range(0, 0.5).unit("1")
            .doc("tolerance added per metre of depth (depth noise grows with range)"),
        ParamBuilder("min_cluster_points").integer(150).range(1, 1000000).unit("1").doc("smaller clusters are noise"),
        ParamBuilder("crease_angle_deg").number(0).range(0, 180).unit("deg")
            .doc("concave creases (normals turning towards each other) sharper than this separate touching "
                 "objects; convex edges never separate (0 = off: pure Euclidean clustering)"),
        ParamBuilder("normal_radius").number(0.008).range(1e-3, 0.1).unit("m")
            .doc("support of the surface normals used by the crease edges"),
        ParamBuilder("color_edge_threshold").number(0).range(0, 255).unit("1")
            .doc("colour step (0..255) that separates clusters where depth shows no edge (0 = off)"),
    });
  }
 protected:
  void do_configure(const Parameters& p) override {
    read_common(p, options_.table, options_.plane_fit, options_.extraction, options_.footprint);
    options_.clusters.tolerance = p.get_double("cluster_tolerance");
    options_.clusters.tolerance_per_metre = p.get_double("cluster_tolerance_per_metre");
    options_.clusters.min_points = static_cast<int>(p.get_int("min_cluster_points"));
    options_.clusters.crease_angle_deg = p.get_double("crease_angle_deg");
    options_.clusters.normal_radius = p.get_double("normal_radius");
    options_.clusters.color_edge_threshold = p.get_double("color_edge_threshold");
  }
  std::vector<pilegrasp::DetectedObject> do_segment(const pilegrasp::RgbdFrame& frame) override {
    Eigen::Matrix4d used;
    auto objects = pp::segment_depth_clusters(frame, options_, &used);
    report_camera_to_table(used);
    return objects;
  }
 private:
  pp::DepthClusterOptions options_;
};

class FrameDifference final : public pilegrasp::ChangeDetector {
 public:
  static ParamSchema schema() {
    return {
        ParamBuilder("color_threshold").number(40).range(0, 255).unit("1").doc("colour difference (largest channel) above sensor noise"),
        ParamBuilder("use_depth").boolean(true).doc("also compare depth where both frames measured it"),
        ParamBuilder("depth_threshold").number(0.01).range(0, 1).unit("m").doc("depth difference above noise (constant part)"),
        ParamBuilder("depth_threshold_per_metre").number(0.01).range(0, 1).unit("1").doc("depth threshold growth per metre of range"),
        ParamBuilder("open_px").integer(2).range(0, 20).unit("px").doc("radius of the opening applied to the difference"),
        ParamBuilder("min_region_area_px").integer(100).range(1, 1000000).unit("px").doc("smaller changed regions are noise"),
        ParamBuilder("match_iou").number(0.5).range(0.01, 1).unit("1").doc("mask IoU at which two objects are the same"),
        ParamBuilder("min_overlap_px").integer(30).range(1, 1000000).unit("px")
            .doc("changed pixels inside a matched object that make it changed"),
    };
  }
 protected:
  void do_configure(const Parameters& p) override {
    options_.color_threshold = p.get_double("color_threshold");
    options_.use_depth = p.get_bool("use_depth");
    options_.depth_threshold = p.get_double("depth_threshold");
    options_.depth_threshold_per_metre = p.get_double("depth_threshold_per_metre");
    options_.open_px = static_cast<int>(p.get_int("open_px"));
    options_.min_region_area_px = static_cast<int>(p.get_int("min_region_area_px"));
    options_.match_iou = p.get_double("match_iou");
    options_.min_overlap_px = static_cast<int>(p.get_int("min_overlap_px"));
  }
  pilegrasp::ChangeReport do_detect(const pilegrasp::RgbdFrame* previous,
                                    const std::vector<pilegrasp::DetectedObject>& previous_objects,
                                    const pilegrasp::RgbdFrame& current,
                                    std::vector<pilegrasp::DetectedObject>& current_objects) override {
    return pp::detect_changes(previous, previous_objects, current, current_objects, options_, next_id_);
  }
 private:
  pp::FrameDifferenceOptions options_;
  int next_id_ = 1;
};

}  // namespace

PILEGRASP_PLUGIN_LIBRARY(
    pilegrasp::make_plugin_entry<TableWatershed>("table_watershed", "1.0.0",
        "table removal (height + colour) and watershed over-segmentation with top-view footprints (paper 4.1)"),
    pilegrasp::make_plugin_entry<DepthClusters>("depth_clusters", "1.0.0",
        "table removal and Euclidean clustering of the organised cloud above the table"),
    pilegrasp::make_plugin_entry<FrameDifference>("frame_difference", "1.0.0",
        "colour + depth frame difference with mask-IoU matching of objects (paper 4.1, change detection)"))
