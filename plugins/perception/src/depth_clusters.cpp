// Euclidean clustering on the organised cloud above the table (the geometric segmenter), with
// optional concave-crease and colour edges that separate touching objects.
#include "cv_views.hpp"
#include "label_utils.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pilegrasp::perception {

namespace {

/// Buffers reused between frames (one per thread): no page faults or memsets of frame-sized
/// scratch on every call. Everything is sized to the mask's bounding rectangle.
struct ClusterWorkspace {
  std::vector<std::int32_t> parent;
  std::vector<std::uint8_t> valid, edge;
  std::vector<float> nx, ny, nz;
  std::vector<std::int32_t> size, id, label, queue;
};

struct Vec3 {
  float x, y, z;
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  [[nodiscard]] float dot(const Vec3& o) const { return x * o.x + y * o.y + z * o.z; }
  [[nodiscard]] Vec3 cross(const Vec3& o) const { return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x}; }
  [[nodiscard]] float norm2() const { return dot(*this); }
};

}  // namespace

LabelImage depth_clusters(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                          const ClusterOptions& options) {
  LabelImage out;
  depth_clusters(frame, view, object_mask, options, out);
  return out;
}

void depth_clusters(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                    const ClusterOptions& options, LabelImage& out) {
  const int w = frame.width(), h = frame.height();
  detail::reset_labels(out, w, h);
  const cv::Rect roi = detail::nonzero_bounds(detail::mask_view(object_mask), 0) +
                       cv::Point(object_mask.roi_x, object_mask.roi_y);
  if (roi.empty()) return;  // no object pixel: no clusters, a normal result
  out.bounds = {roi.x, roi.y, roi.width, roi.height};
  const int rw = roi.width, rh = roi.height;
  const std::size_t n = static_cast<std::size_t>(rw) * rh;
  thread_local ClusterWorkspace ws;
  auto full = [&](int j) { return static_cast<std::size_t>(j / rw + roi.y) * w + static_cast<std::size_t>(j % rw + roi.x); };
  auto point = [&](std::size_t i) { return Vec3{view.x[i], view.y[i], view.z[i]}; };

  // Mask pixels with valid depth are points (table frame: distances are the same as in the
  // camera frame); pixels without depth never join.
  ws.valid.assign(n, 0);
  for (int v = 0; v < rh; ++v) {
    const std::size_t row = static_cast<std::size_t>(v + roi.y) * w + roi.x;
    for (int u = 0; u < rw; ++u) {
      const std::size_t i = row + u;
      ws.valid[static_cast<std::size_t>(v) * rw + u] = object_mask.at(u + roi.x, v + roi.y) && valid_depth(frame.depth[i]);
    }
  }
  const auto tol = static_cast<float>(options.tolerance), tol_slope = static_cast<float>(options.tolerance_per_metre);
  auto link_tolerance = [&](std::size_t i) { return tol + tol_slope * frame.depth[i]; };

  const bool creases = options.crease_angle_deg > 0;
  const bool colour = options.color_edge_threshold > 0;
  ws.edge.assign(n, 0);
  if (creases) {
    // Surface normals by central differences over `normal_radius` (one-sided next to a depth
    // step, so a normal never mixes two surfaces), oriented towards the camera.
    const Vec3 camera{static_cast<float>(view.camera_to_table(0, 3)), static_cast<float>(view.camera_to_table(1, 3)),
                      static_cast<float>(view.camera_to_table(2, 3))};
    const auto f = static_cast<float>(0.5 * (frame.intrinsics.fx + frame.intrinsics.fy));
    const auto radius_px = static_cast<float>(options.normal_radius) * f;
    constexpr int kMaxStep = 16;  // px; bounds the stencil (normal_radius at very short range)
    ws.nx.assign(n, 0.0f);
    ws.ny.assign(n, 0.0f);
    ws.nz.assign(n, 0.0f);
    auto in_roi_valid = [&](int u, int v) { return u >= 0 && v >= 0 && u < rw && v < rh && ws.valid[static_cast<std::size_t>(v) * rw + u]; };
    auto full_uv = [&](int u, int v) { return static_cast<std::size_t>(v + roi.y) * w + static_cast<std::size_t>(u + roi.x); };
    auto step_px = [&](std::size_t i) {
      return std::clamp(static_cast<int>(std::lround(radius_px / frame.depth[i])), 1, kMaxStep);
    };
    // Difference along (du, dv) over k pixels: central when both sides continue the surface.
    auto difference = [&](int u, int v, int du, int dv, int k, float limit, Vec3& d) {
      const Vec3 p = point(full_uv(u, v));
      bool fwd = in_roi_valid(u + k * du, v + k * dv), bwd = in_roi_valid(u - k * du, v - k * dv);
      Vec3 a{}, b{};
      if (fwd) { a = point(full_uv(u + k * du, v + k * dv)) - p; fwd = a.norm2() < limit * limit; }
      if (bwd) { b = p - point(full_uv(u - k * du, v - k * dv)); bwd = b.norm2() < limit * limit; }
      if (fwd && bwd) d = a + b;
      else if (fwd) d = a;
      else if (bwd) d = b;
      else return false;
      return true;
    };
    for (int v = 0; v < rh; ++v)
      for (int u = 0; u < rw; ++u) {
        const std::size_t j = static_cast<std::size_t>(v) * rw + u;
        if (!ws.valid[j]) continue;
        const std::size_t i = full_uv(u, v);
        const int k = step_px(i);
        const float limit = static_cast<float>(k) * link_tolerance(i);
        Vec3 du{}, dv{};
        if (!difference(u, v, 1, 0, k, limit, du) || !difference(u, v, 0, 1, k, limit, dv)) continue;
        Vec3 nrm = dv.cross(du);
        const float len2 = nrm.norm2();
        if (!(len2 > 0)) continue;
        const float s = (nrm.dot(camera - point(i)) >= 0 ? 1.0f : -1.0f) / std::sqrt(len2);
        ws.nx[j] = s * nrm.x;
        ws.ny[j] = s * nrm.y;
        ws.nz[j] = s * nrm.z;
      }
    auto normal = [&](std::size_t j) { return Vec3{ws.nx[j], ws.ny[j], ws.nz[j]}; };
    auto has_normal = [&](std::size_t j) { return ws.nx[j] != 0.0f || ws.ny[j] != 0.0f || ws.nz[j] != 0.0f; };
    const auto cos_crease = static_cast<float>(std::cos(options.crease_angle_deg * M_PI / 180.0));
    const int dirs[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
    for (int v = 0; v < rh; ++v)
      for (int u = 0; u < rw; ++u) {
        const std::size_t j = static_cast<std::size_t>(v) * rw + u;
        if (!ws.valid[j]) continue;
        const std::size_t i = full_uv(u, v);
        const int k = step_px(i);
        bool edge = false;
        for (const auto& d : dirs) {
          // Normals k pixels to either side: a concave turn sharper than the crease angle is
          // where two surfaces of different objects meet (LCCP-style convexity test).
          const int ua = u - k * d[0], va = v - k * d[1], ub = u + k * d[0], vb = v + k * d[1];
          if (!in_roi_valid(ua, va) || !in_roi_valid(ub, vb)) continue;
          const std::size_t ja = static_cast<std::size_t>(va) * rw + ua, jb = static_cast<std::size_t>(vb) * rw + ub;
          if (!has_normal(ja) || !has_normal(jb)) continue;
          const Vec3 na = normal(ja), nb = normal(jb);
          if (na.dot(nb) >= cos_crease) continue;
          const Vec3 pa = point(full_uv(ua, va)), pb = point(full_uv(ub, vb));
          const float span = 2.0f * static_cast<float>(k) * link_tolerance(i);
          if ((pa - pb).norm2() > span * span) continue;  // a depth step, not a crease
          if ((na - nb).dot(pa - pb) < 0) { edge = true; break; }
        }
        ws.edge[j] = edge ? 255 : 0;
      }
  }
  if (colour) {
    cv::Mat channels[3];
    cv::split(detail::color_view(frame)(roi), channels);
    cv::Mat strength(roi.size(), CV_16S, cv::Scalar(0));
    for (const auto& ch : channels) {
      cv::Mat dx, dy;
      cv::Sobel(ch, dx, CV_16S, 1, 0, 3);
      cv::Sobel(ch, dy, CV_16S, 0, 1, 3);
      cv::Mat ax = cv::abs(dx), ay = cv::abs(dy);
      strength = cv::max(strength, cv::max(ax, ay));
    }
    // A colour step of D gives a response of 4 D with the 3x3 Sobel kernel.
    const int thr4 = static_cast<int>(std::lround(4.0 * options.color_edge_threshold));
    for (int v = 0; v < rh; ++v) {
      const auto* st = strength.ptr<short>(v);
      for (int u = 0; u < rw; ++u)
        if (st[u] >= thr4) ws.edge[static_cast<std::size_t>(v) * rw + u] = 255;
    }
  }
  const bool any_edges = creases || colour;
  if (any_edges) {
    // One pixel of dilation closes the gaps that depth noise leaves in an edge line.
    cv::Mat edges(rh, rw, CV_8UC1, ws.edge.data());
    cv::dilate(edges, edges, cv::Mat());
  }

  // Union-find over the non-edge points: 8-neighbours closer than the tolerance join.
  ws.parent.assign(n, -1);  // -1: not a point (or an edge pixel, assigned later)
  for (std::size_t j = 0; j < n; ++j)
    if (ws.valid[j] && !ws.edge[j]) ws.parent[j] = static_cast<std::int32_t>(j);
  auto root = [&](std::int32_t x) {
    while (ws.parent[x] != x) x = ws.parent[x] = ws.parent[ws.parent[x]];
    return x;
  };
  auto close = [&](std::size_t a, std::size_t b) {
    const std::size_t ia = full(static_cast<int>(a)), ib = full(static_cast<int>(b));
    const float t = link_tolerance(ia);
    return (point(ia) - point(ib)).norm2() <= t * t;
  };
  auto link = [&](std::size_t a, std::size_t b) {
    if (ws.parent[b] < 0 || !close(a, b)) return;
    const auto ra = root(static_cast<std::int32_t>(a)), rb = root(static_cast<std::int32_t>(b));
    if (ra != rb) ws.parent[std::max(ra, rb)] = std::min(ra, rb);
  };
  for (int v = 0; v < rh; ++v)
    for (int u = 0; u < rw; ++u) {
      const std::size_t j = static_cast<std::size_t>(v) * rw + u;
      if (ws.parent[j] < 0) continue;
      if (u + 1 < rw) link(j, j + 1);
      if (v + 1 < rh) {
        link(j, j + rw);
        if (u + 1 < rw) link(j, j + rw + 1);
        if (u > 0) link(j, j + rw - 1);
      }
    }
  ws.size.assign(n, 0);
  for (std::size_t j = 0; j < n; ++j) if (ws.parent[j] >= 0) ++ws.size[root(static_cast<std::int32_t>(j))];

  // Seeds: clusters of at least min_points (before growth, a quarter of it when edges were cut
  // out, since the edge bands take pixels from every cluster). Then edge pixels and smaller
  // fragments join the seed they touch in 3-D first (breadth-first, so each pixel goes to the
  // nearest seed along the surface).
  const int seed_points = any_edges ? std::max(1, options.min_points / 4) : options.min_points;
  ws.id.assign(n, 0);
  ws.label.assign(n, 0);
  ws.queue.clear();
  int next = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (ws.parent[j] < 0) continue;
    const auto r = root(static_cast<std::int32_t>(j));
    if (ws.size[r] < seed_points) continue;
    if (ws.id[r] == 0) ws.id[r] = ++next;
    ws.label[j] = ws.id[r];
    if (any_edges) ws.queue.push_back(static_cast<std::int32_t>(j));
  }
  for (std::size_t head = 0; head < ws.queue.size(); ++head) {
    const auto j = static_cast<std::size_t>(ws.queue[head]);
    const int u = static_cast<int>(j % rw), v = static_cast<int>(j / rw);
    const int nb[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}, {1, -1}, {-1, 1}};
    for (const auto& d : nb) {
      const int uu = u + d[0], vv = v + d[1];
      if (uu < 0 || vv < 0 || uu >= rw || vv >= rh) continue;
      const std::size_t q = static_cast<std::size_t>(vv) * rw + uu;
      if (!ws.valid[q] || ws.label[q] != 0 || !close(j, q)) continue;
      ws.label[q] = ws.label[j];
      ws.queue.push_back(static_cast<std::int32_t>(q));
    }
  }
  // Final size filter on the grown clusters and renumbering 1..N.
  std::vector<int> count(static_cast<std::size_t>(next) + 1, 0), renumber(static_cast<std::size_t>(next) + 1, 0);
  for (std::size_t j = 0; j < n; ++j) ++count[ws.label[j]];
  int kept = 0;
  for (int l = 1; l <= next; ++l) if (count[l] >= options.min_points) renumber[l] = ++kept;
  for (std::size_t j = 0; j < n; ++j)
    if (ws.label[j]) out.data[full(static_cast<int>(j))] = renumber[ws.label[j]];
  out.count = kept;
}

}  // namespace pilegrasp::perception
