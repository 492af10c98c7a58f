// Table plane fit and per-pixel table-frame coordinates.
#include <pilegrasp/status.hpp>
#include <pilegrasp_perception/perception.hpp>

#include <Eigen/Eigenvalues>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <string>
#include <vector>

namespace pilegrasp::perception {

void check_frame(const RgbdFrame& frame) {
  const auto& k = frame.intrinsics;
  if (k.width <= 0 || k.height <= 0)
    throw InputError("frame.intrinsics: width and height must be positive, got " + std::to_string(k.width) +
                     "x" + std::to_string(k.height));
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.cx) || !std::isfinite(k.cy))
    throw InputError("frame.intrinsics: fx, fy must be positive and cx, cy finite");
  const std::size_t n = static_cast<std::size_t>(k.width) * k.height;
  if (frame.depth.size() != n)
    throw InputError("frame.depth: " + std::to_string(frame.depth.size()) + " values for a " +
                     std::to_string(k.width) + "x" + std::to_string(k.height) + " frame");
  if (frame.color.size() != 3 * n)
    throw InputError("frame.color: " + std::to_string(frame.color.size()) + " bytes, expected " +
                     std::to_string(3 * n) + " (RGB8)");
  if (frame.has_camera_to_table && !frame.camera_to_table.allFinite())
    throw InputError("frame.camera_to_table: contains NaN or infinity");
}

namespace {

constexpr std::uint32_t kNanBits = std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN());

/// One image row of the table view (see fill_table_view). Branch-free and with restrict
/// parameters (GCC ignores restrict on local pointers) so that the loop vectorises: every value
/// is computed for every pixel and invalid pixels then get NaN through a bit mask (a conditional
/// select of a computed float keeps GCC from vectorising, as the arithmetic could raise FP
/// exceptions the source would not).
void fill_view_row(const float* __restrict depth, const float* __restrict col_x, const float* __restrict col_y,
                   const float* __restrict col_z, int width, float rvx, float rvy, float rvz, float tx, float ty,
                   float tz, float inv_fxfy, float* __restrict xs, float* __restrict ys, float* __restrict zs,
                   float* __restrict areas) {
  for (int u = 0; u < width; ++u) {
    const float d = depth[u];
    // valid_depth(d) on the bits: 0 < d < inf is the bit range [1, 0x7F7FFFFF] (NaN, +-0,
    // negatives and inf fall outside).
    const std::uint32_t keep = 0u - static_cast<std::uint32_t>(std::bit_cast<std::uint32_t>(d) - 1u < 0x7F7FFFFFu);
    auto or_nan = [keep](float value) {
      return std::bit_cast<float>((std::bit_cast<std::uint32_t>(value) & keep) | (kNanBits & ~keep));
    };
    const float rz = col_z[u] + rvz;
    xs[u] = or_nan(d * (col_x[u] + rvx) + tx);
    ys[u] = or_nan(d * (col_y[u] + rvy) + ty);
    zs[u] = or_nan(d * rz + tz);
    areas[u] = or_nan(d * d * inv_fxfy / std::max(std::abs(rz), 1e-3f));
  }
}

std::vector<Eigen::Vector3d> sample_points(const RgbdFrame& frame, int stride) {
  const auto& k = frame.intrinsics;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(static_cast<std::size_t>(k.width / stride + 1) * (k.height / stride + 1));
  for (int v = 0; v < k.height; v += stride)
    for (int u = 0; u < k.width; u += stride) {
      const float z = frame.depth_at(u, v);
      if (!valid_depth(z)) continue;
      pts.emplace_back((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
    }
  return pts;
}

}  // namespace

TablePlane fit_table_plane(const RgbdFrame& frame, const PlaneFitOptions& options) {
  check_frame(frame);
  const auto pts = sample_points(frame, std::max(1, options.sample_stride));
  if (pts.size() < 3) throw InputError("table plane fit: fewer than 3 valid depth pixels in the frame");
  // PCL's RANSAC (its samplers use a fixed internal seed, so the fit is reproducible). With a
  // tilt limit the model only accepts planes whose normal is within it of the optical axis.
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(pts.size());
  for (const auto& p : pts) cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  pcl::SampleConsensusModel<pcl::PointXYZ>::Ptr model;
  if (options.max_tilt_deg < 90.0) {
    auto perpendicular = std::make_shared<pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>>(cloud);
    perpendicular->setAxis(Eigen::Vector3f::UnitZ());
    perpendicular->setEpsAngle(options.max_tilt_deg * M_PI / 180.0);
    model = perpendicular;
  } else {
    model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(cloud);
  }
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, options.inlier_distance);
  ransac.setMaxIterations(options.iterations);
  std::size_t best_count = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0.0;
  if (ransac.computeModel()) {
    Eigen::VectorXf k;
    ransac.getModelCoefficients(k);
    const Eigen::Vector3d n(k[0], k[1], k[2]);
    if (k.size() == 4 && n.norm() > 1e-9) {
      best_n = n.normalized();
      best_d = -static_cast<double>(k[3]) / n.norm();  // a x + b y + c z + d = 0  ->  n . p = -d
      for (const auto& p : pts) best_count += std::abs(best_n.dot(p) - best_d) < options.inlier_distance;
    }
  }
  if (best_count < 3) throw InputError("table plane fit: no plane with inliers (check depth units)");
  // Least-squares refit on the inliers (smallest principal axis).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t m = 0;
  for (const auto& p : pts)
    if (std::abs(best_n.dot(p) - best_d) < options.inlier_distance) { mean += p; ++m; }
  mean /= static_cast<double>(m);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts)
    if (std::abs(best_n.dot(p) - best_d) < options.inlier_distance) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  TablePlane plane;
  plane.normal = es.eigenvectors().col(0).normalized();
  plane.offset = plane.normal.dot(mean);
  if (plane.offset > 0) { plane.normal = -plane.normal; plane.offset = -plane.offset; }  // towards the camera
  plane.inlier_fraction = static_cast<double>(m) / static_cast<double>(pts.size());
  return plane;
}

Eigen::Matrix4d table_frame_from_plane(const TablePlane& plane) {
  const Eigen::Vector3d z = plane.normal.normalized();
  const Eigen::Vector3d origin = plane.offset * z;  // camera centre projected on the plane
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - z.y() * z;  // optical x along the normal
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.topLeftCorner<3, 3>() = r;
  t.topRightCorner<3, 1>() = -r * origin;
  return t;
}

TableView make_table_view(const RgbdFrame& frame, TableSource source, const PlaneFitOptions& fit) {
  TableView view;
  fill_table_view(frame, source, fit, view);
  return view;
}

void fill_table_view(const RgbdFrame& frame, TableSource source, const PlaneFitOptions& fit, TableView& view) {
  check_frame(frame);
  view.width = frame.width();
  view.height = frame.height();
  view.fitted = false;
  if (source == TableSource::Frame && !frame.has_camera_to_table)
    throw InputError("frame.camera_to_table: the segmenter is set to table: frame but the frame has no "
                     "camera-to-table transform (give camera_to_table in the camera file or use table: fit)");
  if (source == TableSource::Fit || (source == TableSource::Auto && !frame.has_camera_to_table)) {
    view.camera_to_table = table_frame_from_plane(fit_table_plane(frame, fit));
    view.fitted = true;
  } else {
    view.camera_to_table = frame.camera_to_table;
  }
  const Eigen::Matrix3d r = view.camera_to_table.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = view.camera_to_table.topRightCorner<3, 1>();
  view.normal_camera = r.row(2).transpose().normalized();
  const auto& k = frame.intrinsics;
  const std::size_t n = static_cast<std::size_t>(k.width) * k.height;
  // resize() keeps the buffers of a reused view: no page faults on every frame.
  view.x.resize(n);
  view.y.resize(n);
  view.z.resize(n);
  view.pixel_area.resize(n);
  // p_table = d * (r.col(0) rx_u + r.col(1) ry_v + r.col(2)) + t: split into per-column and
  // per-row terms so a pixel costs three multiply-adds.
  thread_local std::vector<float> col_x, col_y, col_z;
  col_x.resize(static_cast<std::size_t>(k.width));
  col_y.resize(static_cast<std::size_t>(k.width));
  col_z.resize(static_cast<std::size_t>(k.width));
  for (int u = 0; u < k.width; ++u) {
    const Eigen::Vector3d c = r.col(0) * ((u - k.cx) / k.fx);
    col_x[u] = static_cast<float>(c.x());
    col_y[u] = static_cast<float>(c.y());
    col_z[u] = static_cast<float>(c.z());
  }
  const auto tx = static_cast<float>(t.x()), ty = static_cast<float>(t.y()), tz = static_cast<float>(t.z());
  // Pixel area on the plane parallel to the table through the point: z^2 / (fx fy |n.ray|),
  // with n.ray the z component of the rotated ray.
  const auto inv_fxfy = static_cast<float>(1.0 / (k.fx * k.fy));
  const int width = k.width;
  for (int v = 0; v < k.height; ++v) {
    const Eigen::Vector3f rv = (r.col(1) * ((v - k.cy) / k.fy) + r.col(2)).cast<float>();
    const float rvx = rv.x(), rvy = rv.y(), rvz = rv.z();
    const std::size_t row = static_cast<std::size_t>(v) * k.width;
    fill_view_row(frame.depth.data() + row, col_x.data(), col_y.data(), col_z.data(), width, rvx, rvy, rvz, tx, ty,
                  tz, inv_fxfy, view.x.data() + row, view.y.data() + row, view.z.data() + row,
                  view.pixel_area.data() + row);
  }
}

}  // namespace pilegrasp::perception
