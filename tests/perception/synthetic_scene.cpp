// Analytic ray caster for the synthetic scenes (first hit of each pixel ray).
#include "synthetic_scene.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace pilegrasp::testing {

Shape make_box(double x, double y, double sx, double sy, double height, double yaw, Rgb color, double base) {
  Shape s;
  s.kind = Shape::Kind::Box;
  s.centre = {x, y};
  s.size = {sx, sy};
  s.height = height;
  s.yaw = yaw;
  s.color = color;
  s.base = base;
  return s;
}

Shape make_cylinder(double x, double y, double radius, double height, Rgb color, double base) {
  Shape s;
  s.kind = Shape::Kind::Cylinder;
  s.centre = {x, y};
  s.radius = radius;
  s.height = height;
  s.color = color;
  s.base = base;
  return s;
}

Shape make_ring(double x, double y, double outer, double inner, double height, Rgb color) {
  Shape s = make_cylinder(x, y, outer, height, color);
  s.kind = Shape::Kind::Ring;
  s.inner_radius = inner;
  return s;
}

SyntheticCamera overhead_camera(double height, double x, double y, int width, int image_height, double focal) {
  SyntheticCamera c;
  c.intrinsics = {width, image_height, focal, focal, (width - 1) / 2.0, (image_height - 1) / 2.0};
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(1) = -Eigen::Vector3d::UnitY();
  r.col(2) = -Eigen::Vector3d::UnitZ();
  c.camera_to_table.topLeftCorner<3, 3>() = r;
  c.camera_to_table.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, height);
  return c;
}

SyntheticCamera look_at_camera(const Eigen::Vector3d& position, const Eigen::Vector3d& target, int width,
                               int image_height, double focal) {
  SyntheticCamera c;
  c.intrinsics = {width, image_height, focal, focal, (width - 1) / 2.0, (image_height - 1) / 2.0};
  const Eigen::Vector3d z = (target - position).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  c.camera_to_table.topLeftCorner<3, 3>() = r;
  c.camera_to_table.topRightCorner<3, 1>() = position;
  return c;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Point in the shape's local frame (centre at the origin, box axes aligned, z from the table).
Eigen::Vector3d to_local(const Shape& s, const Eigen::Vector3d& p) {
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  const double dx = p.x() - s.centre.x(), dy = p.y() - s.centre.y();
  return {c * dx + sn * dy, -sn * dx + c * dy, p.z()};
}
Eigen::Vector3d dir_to_local(const Shape& s, const Eigen::Vector3d& d) {
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  return {c * d.x() + sn * d.y(), -sn * d.x() + c * d.y(), d.z()};
}

bool inside(const Shape& s, const Eigen::Vector3d& q) {
  if (q.z() < s.base || q.z() > s.top()) return false;
  switch (s.kind) {
    case Shape::Kind::Box: return std::abs(q.x()) <= s.size.x() / 2 && std::abs(q.y()) <= s.size.y() / 2;
    case Shape::Kind::Cylinder: return q.head<2>().norm() <= s.radius;
    case Shape::Kind::Ring: {
      const double rho = q.head<2>().norm();
      return rho <= s.radius && rho >= s.inner_radius;
    }
  }
  return false;
}

/// First entry of the ray into the shape: (distance, is_top_face) or (inf, false).
std::pair<double, bool> intersect(const Shape& s, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) {
  const Eigen::Vector3d o = to_local(s, origin), d = dir_to_local(s, dir);
  std::vector<std::pair<double, bool>> cand;
  auto plane = [&](int axis, double value, bool top) {
    if (std::abs(d[axis]) > 1e-12) cand.emplace_back((value - o[axis]) / d[axis], top);
  };
  plane(2, s.top(), true);
  plane(2, s.base, false);
  auto cylinder = [&](double r) {
    const double a = d.x() * d.x() + d.y() * d.y();
    if (a < 1e-15) return;
    const double b = 2 * (o.x() * d.x() + o.y() * d.y());
    const double c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - 4 * a * c;
    if (disc < 0) return;
    const double sq = std::sqrt(disc);
    cand.emplace_back((-b - sq) / (2 * a), false);
    cand.emplace_back((-b + sq) / (2 * a), false);
  };
  if (s.kind == Shape::Kind::Box) {
    plane(0, -s.size.x() / 2, false);
    plane(0, s.size.x() / 2, false);
    plane(1, -s.size.y() / 2, false);
    plane(1, s.size.y() / 2, false);
  } else {
    cylinder(s.radius);
    if (s.kind == Shape::Kind::Ring) cylinder(s.inner_radius);
  }
  std::sort(cand.begin(), cand.end());
  for (const auto& [t, top] : cand) {
    if (t <= 0) continue;
    if (inside(s, o + (t + 1e-7) * d)) return {t, top};
  }
  return {kInf, false};
}

}  // namespace

RenderedScene render(const std::vector<Shape>& shapes, const SyntheticCamera& camera, const RenderOptions& options) {
  const auto& k = camera.intrinsics;
  RenderedScene out;
  out.frame.intrinsics = k;
  out.frame.camera_to_table = camera.camera_to_table;
  out.frame.has_camera_to_table = options.give_camera_to_table;
  const std::size_t n = static_cast<std::size_t>(k.width) * k.height;
  out.frame.color.assign(3 * n, 0);
  out.frame.depth.assign(n, std::numeric_limits<float>::quiet_NaN());
  out.labels.assign(n, 0);
  const Eigen::Matrix3d r = camera.camera_to_table.topLeftCorner<3, 3>();
  const Eigen::Vector3d origin = camera.camera_to_table.topRightCorner<3, 1>();
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> depth_noise(0.0, options.depth_noise_sd > 0 ? options.depth_noise_sd : 1.0);
  std::normal_distribution<double> color_noise(0.0, options.color_noise_sd > 0 ? options.color_noise_sd : 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
      const Eigen::Vector3d ray_cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);  // z = 1: t is the depth
      const Eigen::Vector3d dir = r * ray_cam;
      double best = kInf;
      int label = 0;
      bool top = true;
      Rgb color = options.table_color;
      if (dir.z() < -1e-12) {
        const double t = -origin.z() / dir.z();
        const Eigen::Vector3d p = origin + t * dir;
        if (std::abs(p.x()) <= options.table_half_extent && std::abs(p.y()) <= options.table_half_extent) best = t;
      }
      for (std::size_t s = 0; s < shapes.size(); ++s) {
        const auto [t, is_top] = intersect(shapes[s], origin, dir);
        if (t < best) {
          best = t;
          label = static_cast<int>(s) + 1;
          top = is_top;
          color = shapes[s].color;
        }
      }
      out.labels[i] = label;
      const double shade = top ? 1.0 : 0.7;  // side walls darker, as under a ceiling light
      for (int c = 0; c < 3; ++c) {
        double value = color[c] * shade;
        if (options.color_noise_sd > 0) value += color_noise(rng);
        out.frame.color[3 * i + c] = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
      if (best < kInf) {
        double z = best;
        if (options.depth_noise_sd > 0) z += depth_noise(rng);
        out.frame.depth[i] = static_cast<float>(z);
      }
      if (options.invalid_fraction > 0 && unit(rng) < options.invalid_fraction)
        out.frame.depth[i] = options.zero_for_invalid ? 0.0f : std::numeric_limits<float>::quiet_NaN();
    }
  return out;
}

namespace {
Polygon2d circle(const Eigen::Vector2d& c, double r, int segments, bool ccw) {
  Polygon2d p;
  for (int i = 0; i < segments; ++i) {
    const double a = (ccw ? 1.0 : -1.0) * 2.0 * M_PI * i / segments;
    p.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
  }
  return p;
}
}  // namespace

Polygon2d footprint(const Shape& s, int segments) {
  if (s.kind != Shape::Kind::Box) return circle(s.centre, s.radius, segments, true);
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  Polygon2d p;
  const double hx = s.size.x() / 2, hy = s.size.y() / 2;
  for (const auto& [lx, ly] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}})
    p.emplace_back(s.centre.x() + c * lx - sn * ly, s.centre.y() + sn * lx + c * ly);
  return p;
}

std::vector<Polygon2d> footprint_holes(const Shape& s, int segments) {
  if (s.kind != Shape::Kind::Ring) return {};
  return {circle(s.centre, s.inner_radius, segments, false)};
}

double polygon_iou(const Polygon2d& a, const std::vector<Polygon2d>& a_holes, const Polygon2d& b,
                   const std::vector<Polygon2d>& b_holes, double cell) {
  double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
  for (const auto* poly : {&a, &b})
    for (const auto& p : *poly) {
      x0 = std::min(x0, p.x()); y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x()); y1 = std::max(y1, p.y());
    }
  if (!(x1 > x0 && y1 > y0)) return 0.0;
  const int w = static_cast<int>(std::ceil((x1 - x0) / cell)) + 2;
  const int h = static_cast<int>(std::ceil((y1 - y0) / cell)) + 2;
  auto raster = [&](const Polygon2d& outer, const std::vector<Polygon2d>& holes) {
    cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
    auto pts = [&](const Polygon2d& poly) {
      std::vector<cv::Point> out;
      for (const auto& p : poly)  // 8 fractional bits: sub-cell vertex positions
        out.emplace_back(static_cast<int>(std::lround((p.x() - x0) / cell * 256)),
                         static_cast<int>(std::lround((p.y() - y0) / cell * 256)));
      return out;
    };
    std::vector<std::vector<cv::Point>> o{pts(outer)};
    cv::fillPoly(m, o, cv::Scalar(255), cv::LINE_8, 8);
    for (const auto& hole : holes) {
      std::vector<std::vector<cv::Point>> hp{pts(hole)};
      cv::fillPoly(m, hp, cv::Scalar(0), cv::LINE_8, 8);
    }
    return m;
  };
  const cv::Mat ma = raster(a, a_holes), mb = raster(b, b_holes);
  const double inter = cv::countNonZero(ma & mb), uni = cv::countNonZero(ma | mb);
  return uni > 0 ? inter / uni : 0.0;
}

std::vector<Shape> eleven_object_pile(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-0.16, 0.16), yaw(0.0, M_PI), size(0.04, 0.09), hgt(0.02, 0.07);
  std::uniform_int_distribution<int> col(30, 230);
  std::vector<Shape> shapes;
  for (int i = 0; i < 10; ++i) {
    const Rgb c{static_cast<std::uint8_t>(col(rng)), static_cast<std::uint8_t>(col(rng) / 3), static_cast<std::uint8_t>(col(rng))};
    if (i % 3 == 2) shapes.push_back(make_cylinder(pos(rng), pos(rng), size(rng) / 2, hgt(rng), c));
    else shapes.push_back(make_box(pos(rng), pos(rng), size(rng), size(rng), hgt(rng), yaw(rng), c));
  }
  // The eleventh lies on the first.
  shapes.push_back(make_box(shapes[0].centre.x(), shapes[0].centre.y(), 0.03, 0.05, 0.02, 0.4, Rgb{240, 240, 60},
                            shapes[0].top()));
  return shapes;
}

}  // namespace pilegrasp::testing
