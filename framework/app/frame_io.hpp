#pragma once
// Reading recorded frames: colour PNG + 16-bit depth PNG or .npy depth, organised PCD files,
// and the camera file shared by every command. Label images for segmentation output.
#include <pilegrasp/types.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp::app {

/// `--camera K.yaml`: width, height, fx, fy, cx, cy, optional depth_scale (metres per depth
/// unit, default 0.001) and optional camera_to_table (4x4 row-major, 16 numbers or 4 rows).
struct CameraFile {
  CameraIntrinsics intrinsics;
  double depth_scale = 0.001;
  std::optional<Eigen::Matrix4d> camera_to_table;
};

/// Throws ConfigError with "FILE:LINE:COL" for a missing, unknown or bad key.
CameraFile load_camera_file(const std::string& path);

/// Colour PNG/JPEG (any 8-bit image) and depth: a 16-bit PNG (value * depth_scale metres) or a
/// float32 .npy in metres, (H, W) or (H, W, 1). Depth 0 / NaN becomes NaN. Without a camera
/// file the intrinsics are unknown, so one is required here. Throws InputError.
RgbdFrame load_rgbd(const std::string& color_path, const std::string& depth_path, const CameraFile& camera);

/// Writes a frame so that load_rgbd / `run --dry-run --frames` read it back: DIR/STEM_color.png
/// (RGB), DIR/STEM_depth.png (16-bit, `depth_scale` metres per unit, 0 = invalid; depth beyond
/// 65535 units is written as invalid) and, once per folder, DIR/camera.yaml with the intrinsics,
/// depth_scale and the frame's camera_to_table. Throws std::runtime_error when a file cannot be written.
void write_rgbd(const std::string& dir, const std::string& stem, const RgbdFrame& frame, double depth_scale = 0.0001);

/// Float32/float64 .npy as float, with its shape. Throws InputError.
std::vector<float> read_npy(const std::string& path, std::vector<std::size_t>& shape);

/// An organised PCD (ascii, binary or binary_compressed) with x y z and optionally rgb/rgba and
/// label. Depth is the point's z (camera frame); invalid points (NaN, z <= 0) have NaN depth.
/// The intrinsics are fitted to the points (least squares on u = fx x/z + cx, v = fy y/z + cy).
struct PcdFrame {
  RgbdFrame frame;
  std::vector<std::uint32_t> labels;  ///< empty when the file has no label field
};
PcdFrame load_pcd(const std::string& path);

/// 16-bit single-channel PNG (0 = none). Throws InputError / std::runtime_error.
void write_label_png(const std::string& path, const std::vector<std::uint16_t>& labels, int width, int height);
std::vector<std::uint16_t> read_label_png(const std::string& path, int& width, int& height);

/// `{"objects": [...]}` entries in the schema of objects.json and plan.json: id, contour_px,
/// holes_px, polygon_m, holes_m, centroid_m (3), area_m2, top_height_m, volume_m3, confidence.
nlohmann::json object_json(const DetectedObject& o);
nlohmann::json objects_json(const std::vector<DetectedObject>& objects);

}  // namespace pilegrasp::app
