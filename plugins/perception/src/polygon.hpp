#pragma once
// Planar polygon helpers (internal): signed area, area centroid, miter offset.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pilegrasp::perception::detail {

template <class P>
double signed_area(const std::vector<P>& poly) {
  double a = 0;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % n];
    a += static_cast<double>(p.x()) * q.y() - static_cast<double>(q.x()) * p.y();
  }
  return 0.5 * a;
}

/// Sum of signed first moments (x A, y A) of a polygon (for centroids of polygons with holes).
inline Eigen::Vector2d signed_moment(const std::vector<Eigen::Vector2d>& poly) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % n];
    const double cross = p.x() * q.y() - q.x() * p.y();
    m += (p + q) * cross;
  }
  return m / 6.0;
}

/// Moves every edge by `distance` away from the material: outwards for an outer contour,
/// into the hole for a hole (works for either orientation).
inline std::vector<Eigen::Vector2d> offset_polygon(const std::vector<Eigen::Vector2d>& poly, double distance,
                                                   bool is_hole) {
  const std::size_t n = poly.size();
  if (n < 3 || distance == 0) return poly;
  const double s = (signed_area(poly) >= 0 ? 1.0 : -1.0) * (is_hole ? -1.0 : 1.0);
  std::vector<Eigen::Vector2d> normals(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d e = poly[(i + 1) % n] - poly[i];
    const double len = e.norm();
    normals[i] = len > 0 ? Eigen::Vector2d(s * e.y() / len, -s * e.x() / len) : Eigen::Vector2d::Zero();
  }
  std::vector<Eigen::Vector2d> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& n1 = normals[(i + n - 1) % n];
    const Eigen::Vector2d& n2 = normals[i];
    const double denom = std::max(1.0 + n1.dot(n2), 0.5);  // caps spikes at twice the distance
    out[i] = poly[i] + distance * (n1 + n2) / denom;
  }
  return out;
}

}  // namespace pilegrasp::perception::detail
