#pragma once
// Plain data types handed between pipeline steps. No OpenCV/PCL types here: images are
// row-major vectors that a plugin wraps zero-copy (cv::Mat(h, w, CV_8UC3, data())).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// A binary or label image of a frame, one byte per pixel, stored only over a rectangle of
/// interest: `width` x `height` is the frame, `data` holds the `roi_width` x `roi_height`
/// rectangle at (`roi_x`, `roi_y`) row-major, and every pixel outside it is 0. Per-object masks
/// stay as small as the object instead of frame-sized.
struct Mask {
  int width = 0;   ///< frame width, px
  int height = 0;  ///< frame height, px
  int roi_x = 0, roi_y = 0;            ///< top-left corner of the stored rectangle, frame px
  int roi_width = 0, roi_height = 0;   ///< size of the stored rectangle (inside the frame)
  std::vector<std::uint8_t> data;      ///< roi_width * roi_height, row-major

  /// A mask covering the whole frame, every pixel `value`.
  static Mask full_frame(int frame_width, int frame_height, std::uint8_t value = 0) {
    return region(frame_width, frame_height, 0, 0, frame_width, frame_height, value);
  }
  /// A mask of a frame storing the given rectangle, every stored pixel `value`.
  static Mask region(int frame_width, int frame_height, int x, int y, int w, int h, std::uint8_t value = 0) {
    Mask m;
    m.width = frame_width;
    m.height = frame_height;
    m.roi_x = x;
    m.roi_y = y;
    m.roi_width = w;
    m.roi_height = h;
    m.data.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), value);
    return m;
  }
  [[nodiscard]] bool empty() const { return data.empty(); }
  [[nodiscard]] bool in_roi(int u, int v) const {
    return u >= roi_x && v >= roi_y && u < roi_x + roi_width && v < roi_y + roi_height;
  }
  /// The pixel at frame coordinates (u, v); 0 outside the stored rectangle.
  [[nodiscard]] std::uint8_t at(int u, int v) const {
    return in_roi(u, v) ? data[static_cast<std::size_t>(v - roi_y) * roi_width + (u - roi_x)] : 0;
  }
  /// Writable pixel at frame coordinates (u, v), which must lie inside the stored rectangle.
  [[nodiscard]] std::uint8_t& at_roi(int u, int v) {
    return data[static_cast<std::size_t>(v - roi_y) * roi_width + (u - roi_x)];
  }
  /// True when the stored rectangle lies inside the frame and `data` matches its size.
  [[nodiscard]] bool consistent() const {
    return roi_x >= 0 && roi_y >= 0 && roi_width >= 0 && roi_height >= 0 && roi_x + roi_width <= width &&
           roi_y + roi_height <= height &&
           data.size() == static_cast<std::size_t>(roi_width) * static_cast<std::size_t>(roi_height);
  }
};

/// One RGB-D frame. Depth is in metres along the optical axis; invalid pixels are NaN.
struct RgbdFrame {
  CameraIntrinsics intrinsics;
  std::vector<std::uint8_t> color;  ///< RGB8, width*height*3
  std::vector<float> depth;         ///< metres, width*height, NaN = invalid
  /// p_table = camera_to_table * p_camera (camera axes as OpenCV: x right, y down, z forward).
  Eigen::Matrix4d camera_to_table = Eigen::Matrix4d::Identity();
  bool has_camera_to_table = false;  ///< false: the segmenter must fit the table plane
  double timestamp_s = 0.0;
  std::uint64_t sequence = 0;

  [[nodiscard]] int width() const { return intrinsics.width; }
  [[nodiscard]] int height() const { return intrinsics.height; }
  [[nodiscard]] float depth_at(int u, int v) const {
    return depth[static_cast<std::size_t>(v) * intrinsics.width + u];
  }
};

using PixelContour = std::vector<Eigen::Vector2i>;
using Polygon2d = std::vector<Eigen::Vector2d>;  ///< table-frame x, y in metres

/// One object extracted from a frame (the paper's top-view contour model).
struct DetectedObject {
  int id = 0;                         ///< stable across iterations when matched
  PixelContour contour_px;            ///< outer contour
  std::vector<PixelContour> holes_px; ///< inner contours (e.g. a roll of tape)
  Polygon2d polygon_m;                ///< outer polygon, table frame, counter-clockwise
  std::vector<Polygon2d> holes_m;     ///< holes, table frame
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  ///< area centroid at half top height
  double area_m2 = 0.0;
  double top_height_m = 0.0;          ///< above the table
  double volume_m3 = 0.0;             ///< integral of height over the mask
  double confidence = 1.0;            ///< [0, 1]
  Mask mask;                          ///< 255 where the object is; stored over its bounding box
  bool changed = true;                ///< set by the change detector
};

struct Contact {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< m
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    ///< outward unit normal (paper's u_i)
};

/// The input every robustness index works on.
struct GraspWrenchInput {
  std::vector<Contact> contacts;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double mass_kg = 0.0;
};

/// A two-finger parallel grasp hypothesis.
struct GraspHypothesis {
  int object_id = 0;
  int index_in_object = 0;
  std::array<Contact, 2> contacts;
  double width_m = 0.0;       ///< opening between the contacts
  double yaw_rad = 0.0;       ///< [0, pi): direction from contact 1 to contact 2
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< grasp centre at grasp height, table frame
  double approach_height_m = 0.0;                    ///< grasp height z
  Eigen::Vector3d object_centroid = Eigen::Vector3d::Zero();
  double object_mass_kg = 0.0;
  std::string rejected_reason;       ///< empty = survives every filter so far
  double interference_score = kNaN;  ///< m; positive = clear, negative = penetration
  [[nodiscard]] bool rejected() const { return !rejected_reason.empty(); }
  [[nodiscard]] GraspWrenchInput wrench_input() const {
    return GraspWrenchInput{{contacts[0], contacts[1]}, object_centroid, object_mass_kg};
  }
};

enum class Better { Higher, Lower };

struct IndexResult {
  double value = kNaN;   ///< NaN when there is no finite value (JSON null)
  bool feasible = false;
  double score = 0.0;    ///< finite, higher is better, used for ranking
  std::string unit;      ///< "N", or "1" when dimensionless
  Better better = Better::Higher;
  std::string case_name; ///< "inside" | "outside" | "degenerate" | "" (not applicable)
  /// Set only by RobustnessIndex::evaluate_above: the index proved score < floor and stopped;
  /// `score` is then an upper bound below floor, and value/case are not exact.
  bool proven_below = false;
};

struct ScoredGrasp {
  GraspHypothesis grasp;
  IndexResult index;
};

/// A tool pose: position in metres and rotation vector (axis * angle, rad), as UR uses.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
  [[nodiscard]] Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    const double angle = rotation.norm();
    if (angle > 0) t.linear() = Eigen::AngleAxisd(angle, rotation / angle).toRotationMatrix();
    t.translation() = position;
    return t;
  }
  static Pose from_isometry(const Eigen::Isometry3d& t) {
    Eigen::AngleAxisd aa(t.linear());
    return Pose{t.translation(), aa.axis() * aa.angle()};
  }
};

/// A parallel two-finger gripper (configs/grippers/*.yaml).
struct GripperDescription {
  std::string name;
  double max_stroke = 0.085;            ///< m
  double min_stroke = 0.0;              ///< m
  double finger_width = 0.022;          ///< m, pad extent across the closing direction
  double finger_thickness = 0.01;       ///< m, pad extent along the closing direction
  double finger_depth = 0.04;           ///< m, pad length along the approach
  double max_grip_force = 200.0;        ///< N per finger
  double friction_coefficient = 0.6;
  double moment_friction_coefficient = 0.012;  ///< m
  double approach_clearance = 0.005;    ///< m, pad placed this far outside its contact
  /// m per side: the fingers open this much beyond the planned pad placement, for contours
  /// that lie inside the true outline; the collision filter checks the pads out to there.
  double opening_margin = 0.005;
  double interference_distance = 0.015; ///< m, paper's "gripper width" of the interference matrix
};

}  // namespace pilegrasp
