#pragma once
// Perception algorithms (paper §4.1): table removal, watershed and depth-cluster segmentation,
// top-view object footprints, change detection. Plain types only; OpenCV lives in the .cpp files.
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/types.hpp>

#include <Eigen/Core>

#include <array>

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

namespace pilegrasp::perception {

/// True for a usable depth value (finite and > 0): NaN and 0 both mean "no measurement".
inline bool valid_depth(float z) { return z > 0.0f && z < std::numeric_limits<float>::infinity(); }

// ---------------------------------------------------------------------------------------------
// Table frame
// ---------------------------------------------------------------------------------------------

enum class TableSource {
  Auto,   ///< the frame's camera_to_table when it has one, else a plane fit
  Frame,  ///< the frame's camera_to_table (InputError when the frame has none)
  Fit,    ///< always fit the dominant plane
};

struct PlaneFitOptions {
  double inlier_distance = 0.01;  ///< m, RANSAC inlier band
  int iterations = 300;
  int sample_stride = 4;          ///< use every n-th pixel in u and v
  double max_tilt_deg = 90.0;     ///< reject planes whose normal is further than this from the optical axis
};

/// A table plane in the camera frame: n · p = offset, n pointing towards the camera.
struct TablePlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  double inlier_fraction = 0.0;  ///< of the sampled valid pixels
};

/// Seeded RANSAC fit of the dominant plane followed by a least-squares refit on its inliers.
/// Throws InputError when fewer than 3 valid depth pixels exist or no plane has inliers.
TablePlane fit_table_plane(const RgbdFrame& frame, const PlaneFitOptions& options);

/// The table frame built on a plane: z up along the normal (towards the camera), origin = the
/// camera centre projected on the plane, x = the camera x axis projected on the plane.
Eigen::Matrix4d table_frame_from_plane(const TablePlane& plane);

/// Per-pixel table-frame coordinates of one frame (NaN where depth is invalid).
struct TableView {
  Eigen::Matrix4d camera_to_table = Eigen::Matrix4d::Identity();
  bool fitted = false;
  int width = 0, height = 0;
  std::vector<float> x, y, z;        ///< table frame, m; z = height above the table
  std::vector<float> pixel_area;     ///< m^2, footprint of the pixel on a plane parallel to the table
  Eigen::Vector3d normal_camera = Eigen::Vector3d::UnitZ();  ///< table normal in camera coordinates
  [[nodiscard]] std::size_t index(int u, int v) const { return static_cast<std::size_t>(v) * width + u; }
};

/// Checks the frame's buffers against its intrinsics; throws InputError naming the field.
void check_frame(const RgbdFrame& frame);
TableView make_table_view(const RgbdFrame& frame, TableSource source, const PlaneFitOptions& fit);
/// The same into an existing view, reusing its buffers (the segmenters keep one per thread).
void fill_table_view(const RgbdFrame& frame, TableSource source, const PlaneFitOptions& fit, TableView& view);

// ---------------------------------------------------------------------------------------------
// Object extraction (paper §4.1 a)
// ---------------------------------------------------------------------------------------------

/// Table colour in HSV (OpenCV ranges: hue in degrees 0..360, saturation and value 0..1).
struct TableColorModel {
  bool enabled = false;
  double hue_min_deg = 0.0, hue_max_deg = 360.0;  ///< wraps around when min > max
  double saturation_min = 0.0, saturation_max = 1.0;
  double value_min = 0.0, value_max = 1.0;
};

/// Learns a colour model from pixels of an empty table (`table_mask` 255 = table; empty = all):
/// the mean ± `sigmas` standard deviations of hue (circular), saturation and value.
TableColorModel learn_table_color(const RgbdFrame& empty_table, const Mask& table_mask, double sigmas = 3.0);

/// Table-frame rectangle limiting what is segmented (infinite by default).
struct Workspace {
  double x_min = -std::numeric_limits<double>::infinity();
  double x_max = std::numeric_limits<double>::infinity();
  double y_min = -std::numeric_limits<double>::infinity();
  double y_max = std::numeric_limits<double>::infinity();
  [[nodiscard]] bool contains(double x, double y) const { return x >= x_min && x <= x_max && y >= y_min && y <= y_max; }
};

struct ExtractionOptions {
  double min_height = 0.008;   ///< m; pixels at or below are table
  double max_height = 0.5;     ///< m; above is not an object on the table (arm, camera mount)
  TableColorModel table_color;
  Workspace workspace;
  int open_px = 1;             ///< radius of the opening that removes speckle (0 = none)
  int close_px = 2;            ///< radius of the closing that fills depth drop-outs (0 = none)
  int min_area_px = 80;        ///< connected parts smaller than this are noise
};

/// 255 where an object is. Pixels without valid depth are never objects before the closing.
Mask extract_object_mask(const RgbdFrame& frame, const TableView& view, const ExtractionOptions& options);
/// The same into `out`, reusing its buffer (the segmenters keep one per thread).
void extract_object_mask(const RgbdFrame& frame, const TableView& view, const ExtractionOptions& options, Mask& out);

// ---------------------------------------------------------------------------------------------
// Segmentation into labels
// ---------------------------------------------------------------------------------------------

/// Row-major label image, 0 = background, 1..count = segments.
struct LabelImage {
  int width = 0, height = 0;
  std::vector<std::int32_t> data;
  int count = 0;
  /// Rectangle holding every non-zero label (x, y, width, height; width < 0 = the whole image).
  std::array<int, 4> bounds{0, 0, -1, -1};
};

struct WatershedOptions {
  /// Markers are the mask pixels whose distance to the nearest edge or background is at least
  /// this fraction of their region's maximum. Higher = more, smaller markers = more
  /// over-segmentation (the paper's knob; it preferred slight over-segmentation).
  double marker_distance_ratio = 0.6;
  double min_marker_distance_px = 2.0;  ///< markers thinner than this are ignored
  /// Grey-level gradient (Sobel magnitude / 4, 0..255) that counts as an edge between objects;
  /// 0 disables colour edges.
  double color_edge_threshold = 40.0;
  /// Height difference between neighbouring pixels (m) that counts as an edge; 0 disables.
  double depth_edge_threshold = 0.01;
  /// Grey levels per metre of height in the flooding image (depth as well as grey level).
  double depth_gain = 1000.0;
  /// Neighbouring segments whose common border is less than this fraction edge pixels are one
  /// surface split by the distance transform and are merged (0 keeps every split).
  double merge_edgeless_fraction = 0.3;
  /// Surfaces steeper than this are side walls; a segment made mostly of them joins the highest
  /// neighbouring segment it touches in 3-D (90 disables).
  double wall_slope_deg = 60.0;
  int min_segment_area_px = 150;  ///< smaller segments merge into their longest-border neighbour
  /// 2: markers, flooding and merging run on 2x2 blocks (colour edges are still found at full
  /// resolution) and each mask pixel takes its block's segment, so outlines stay at full
  /// resolution and only borders between touching segments are quantised to 2 px. Faster, but
  /// object F1 on noisy synthetic piles drops from 0.93 to 0.89, so the default is 1 (everything
  /// at full resolution). Pixel-unit options above are in frame pixels either way.
  int downscale = 1;
};

LabelImage watershed_segments(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                              const WatershedOptions& options);
/// The same into `out`, reusing its buffer; scratch images are kept per thread.
void watershed_segments(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                        const WatershedOptions& options, LabelImage& out);

struct ClusterOptions {
  double tolerance = 0.01;          ///< m, max 3-D distance between neighbouring pixels of a cluster
  double tolerance_per_metre = 0.005;  ///< m per m of depth, added for the depth noise growth
  int min_points = 150;
  /// Concave creases (surface normals turning towards each other) sharper than this separate
  /// clusters: where two touching objects meet, or an object stands on another. Convex edges
  /// (the corners of one box) never separate. 0 disables (pure Euclidean clustering).
  double crease_angle_deg = 0.0;
  /// m; support of the surface normals (central differences over this distance on the surface,
  /// converted to pixels at each pixel's depth). Larger = less depth noise, blunter creases.
  double normal_radius = 0.008;
  /// Grey-level step (0..255, largest Sobel step over R, G, B) that separates clusters where the
  /// depth shows neither a crease nor a step (two flush faces of different colour). 0 disables.
  double color_edge_threshold = 0.0;
};

/// Euclidean clustering on the organised cloud: 8-connected pixels of the mask whose 3-D points
/// are closer than the tolerance belong to one cluster. With `crease_angle_deg` (and optionally
/// `color_edge_threshold`), edge pixels are cut out first, the remaining
/// pixels are clustered, then the edge pixels join the cluster they touch in 3-D.
LabelImage depth_clusters(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                          const ClusterOptions& options);
void depth_clusters(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                    const ClusterOptions& options, LabelImage& out);

// ---------------------------------------------------------------------------------------------
// Segments -> objects
// ---------------------------------------------------------------------------------------------

enum class FootprintMode {
  /// Every valid pixel's 3-D point is projected straight down onto the table and splatted with
  /// its own footprint; contours of that top-view raster give the polygon. Side walls seen in
  /// perspective land on the wall's footprint, so the outline does not grow at the view border.
  ProjectedPoints,
  /// The image contour is lifted by intersecting each pixel ray with the plane at the object's
  /// top height (never the pixel depth). Exact for flat-topped objects seen from above when the
  /// outline is formed by the top face; the near-side wall still shifts it inwards.
  TopHeightLift,
};

struct FootprintOptions {
  FootprintMode mode = FootprintMode::ProjectedPoints;
  double cell_size = 0.001;          ///< m, top-view raster
  double polygon_tolerance = 0.001;  ///< m, Douglas-Peucker tolerance of the polygon
  double top_height_quantile = 0.95; ///< of the segment's heights (rejects flying pixels)
  double min_hole_area = 1e-4;       ///< m^2; smaller holes are depth drop-outs
  double min_area = 2e-4;            ///< m^2; smaller footprints are dropped
  int close_cells = 2;               ///< closing radius on the top-view raster
};

/// Builds one DetectedObject per label (ids 1..N by decreasing area). Objects without a valid
/// footprint (too few valid depth pixels) are dropped.
std::vector<DetectedObject> objects_from_labels(const RgbdFrame& frame, const TableView& view,
                                                const LabelImage& labels, const FootprintOptions& options);

/// Writes a 16-bit-compatible label image (0 = none, id elsewhere) from objects' masks.
LabelImage labels_from_objects(const std::vector<DetectedObject>& objects, int width, int height);

// ---------------------------------------------------------------------------------------------
// Complete segmenters
// ---------------------------------------------------------------------------------------------

struct TableWatershedOptions {
  TableSource table = TableSource::Auto;
  PlaneFitOptions plane_fit;
  ExtractionOptions extraction;
  WatershedOptions watershed;
  FootprintOptions footprint;
};
/// `camera_to_table_used`, if given, receives the table frame used (fitted when the frame has none).
std::vector<DetectedObject> segment_table_watershed(const RgbdFrame& frame, const TableWatershedOptions& options,
                                                    Eigen::Matrix4d* camera_to_table_used = nullptr);

struct DepthClusterOptions {
  TableSource table = TableSource::Auto;
  PlaneFitOptions plane_fit;
  ExtractionOptions extraction;
  ClusterOptions clusters;
  FootprintOptions footprint;
};
std::vector<DetectedObject> segment_depth_clusters(const RgbdFrame& frame, const DepthClusterOptions& options,
                                                   Eigen::Matrix4d* camera_to_table_used = nullptr);

// ---------------------------------------------------------------------------------------------
// Change detection (paper §4.1, last paragraph)
// ---------------------------------------------------------------------------------------------

struct FrameDifferenceOptions {
  double color_threshold = 40.0;      ///< max channel difference (0..255) above sensor noise
  double depth_threshold = 0.01;      ///< m, absolute part of the depth threshold
  double depth_threshold_per_metre = 0.01;  ///< m per m of depth (noise grows with range)
  bool use_depth = true;
  int open_px = 2;                    ///< radius of the opening that removes isolated noise
  int min_region_area_px = 100;       ///< changed regions smaller than this are noise
  double match_iou = 0.5;             ///< previous/current mask IoU for the same object
  int min_overlap_px = 30;            ///< changed pixels inside an object that make it changed
};

/// 255 where the two frames differ beyond noise, after opening and the area filter.
Mask difference_mask(const RgbdFrame& previous, const RgbdFrame& current, const FrameDifferenceOptions& options);

double mask_iou(const Mask& a, const Mask& b);

/// Matches objects (ids stay stable), sets `changed`. `next_id` is the first unused id and is
/// advanced for unmatched objects. With no previous frame every object is changed.
ChangeReport detect_changes(const RgbdFrame* previous, const std::vector<DetectedObject>& previous_objects,
                            const RgbdFrame& current, std::vector<DetectedObject>& current_objects,
                            const FrameDifferenceOptions& options, int& next_id);

}  // namespace pilegrasp::perception
