// Table plane fit and per-pixel table-frame coordinates.
#include <pilegrasp/status.hpp>
#include <pilegrasp_perception/perception.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>
#include <string>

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
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  const double cos_max_tilt = std::cos(options.max_tilt_deg * M_PI / 180.0);
  std::size_t best_count = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0.0;
  for (int it = 0; it < options.iterations; ++it) {
    const auto& a = pts[pick(rng)];
    const auto& b = pts[pick(rng)];
    const auto& c = pts[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (len < 1e-9) continue;
    n /= len;
    if (std::abs(n.z()) < cos_max_tilt - 1e-12) continue;
    const double d = n.dot(a);
    std::size_t count = 0;
    for (const auto& p : pts) count += std::abs(n.dot(p) - d) < options.inlier_distance;
    if (count > best_count) { best_count = count; best_n = n; best_d = d; }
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
  check_frame(frame);
  TableView view;
  view.width = frame.width();
  view.height = frame.height();
  if (source == TableSource::Frame && !frame.has_camera_to_table)
    throw InputError("frame.camera_to_table: the segmenter is set to table: frame but the frame has no "
                     "camera-to-table transform (give camera_to_table in the camera file or use table: fit)");
  if (source == TableSource::Fit || (source == TableSource::Auto && !frame.has_camera_to_table)) {
    view.camera_to_table = table_frame_from_plane(fit_table_plane(frame, fit));
    view.fitted = true;
  } else {
    view.camera_to_table = frame.camera_to_table;
  }
  const Eigen::Matrix3f r = view.camera_to_table.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = view.camera_to_table.topRightCorner<3, 1>().cast<float>();
  view.normal_camera = view.camera_to_table.block<1, 3>(2, 0).transpose().normalized();
  const auto& k = frame.intrinsics;
  const std::size_t n = static_cast<std::size_t>(k.width) * k.height;
  constexpr float nan = std::numeric_limits<float>::quiet_NaN();
  view.x.assign(n, nan);
  view.y.assign(n, nan);
  view.z.assign(n, nan);
  view.pixel_area.assign(n, nan);
  const float ifx = static_cast<float>(1.0 / k.fx), ify = static_cast<float>(1.0 / k.fy);
  const float inv_fxfy = ifx * ify;
  const Eigen::Vector3f nc = view.normal_camera.cast<float>();
  for (int v = 0; v < k.height; ++v) {
    const float ry = (static_cast<float>(v) - static_cast<float>(k.cy)) * ify;
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = view.index(u, v);
      const float d = frame.depth[i];
      if (!valid_depth(d)) continue;
      const Eigen::Vector3f ray((static_cast<float>(u) - static_cast<float>(k.cx)) * ifx, ry, 1.0f);
      const Eigen::Vector3f p = r * (ray * d) + t;
      view.x[i] = p.x();
      view.y[i] = p.y();
      view.z[i] = p.z();
      // Area of the pixel on the plane parallel to the table through the point: z^2/(fx fy |n.r|).
      const float cosine = std::max(std::abs(nc.dot(ray)), 1e-3f);
      view.pixel_area[i] = d * d * inv_fxfy / cosine;
    }
  }
  return view;
}

}  // namespace pilegrasp::perception
