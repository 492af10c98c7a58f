// Euclidean clustering on the organised cloud above the table (the geometric segmenter), with
// optional concave-crease and colour edges that separate touching objects.
#include "cv_views.hpp"
#include "label_utils.hpp"

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <utility>

namespace pilegrasp::perception {

namespace {

struct Vec3 {
  float x, y, z;
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  [[nodiscard]] float dot(const Vec3& o) const { return x * o.x + y * o.y + z * o.z; }
  [[nodiscard]] Vec3 cross(const Vec3& o) const { return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x}; }
  [[nodiscard]] float norm2() const { return dot(*this); }
  [[nodiscard]] bool nonzero() const { return x != 0.0f || y != 0.0f || z != 0.0f; }
};

/// Buffers reused between frames (one per thread): no page faults or large allocations per
/// frame. The per-pixel arrays cover the mask's bounding rectangle plus a border of `pad`
/// pixels that are never points, so neighbour and stencil reads need no bounds checks.
struct ClusterWorkspace {
  std::vector<std::uint8_t> flags;  // kPoint | kNormal | kFrontier
  std::vector<std::uint8_t> step;
  std::vector<std::uint8_t> edge;  // the rectangle without the border (an OpenCV image)
  std::vector<Vec3> normals;
  std::vector<std::int32_t> parent, size, id, label;
  std::vector<std::pair<std::int32_t, std::int32_t>> queue;  // (padded, frame) index
  std::vector<std::array<int, 3>> point_runs;  // (v, u0, u1): row v's points u0..u1-1
};

constexpr std::uint8_t kPoint = 1;     // a mask pixel with valid depth
constexpr std::uint8_t kNormal = 2;    // a point with a surface normal
constexpr std::uint8_t kFrontier = 4;  // next to a point that is in no seed cluster

/// Resizes `v` to `n` elements, every one `value`, reusing its capacity.
template <class T>
void refill(std::vector<T>& v, std::size_t n, T value) {
  v.resize(n);
  std::fill(v.begin(), v.end(), value);
}

constexpr int kMaxStep = 16;  // px; bounds the normal and crease stencils (normal_radius at very short range)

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
  const bool creases = options.crease_angle_deg > 0;
  const bool colour = options.color_edge_threshold > 0;
  const bool any_edges = creases || colour;

  // Three indexings of one pixel (u, v) of the rectangle: `j` in the padded workspace (stride
  // `s`), `i` in the frame (stride w), `e` in the unpadded edge image (stride rw). A neighbour
  // offset (du, dv) is du + dv * stride in each.
  const int pad = creases ? kMaxStep : 1;
  const std::ptrdiff_t s = rw + 2 * pad;
  const std::size_t np = static_cast<std::size_t>(s) * static_cast<std::size_t>(rh + 2 * pad);
  auto padded = [&](int u, int v) { return static_cast<std::ptrdiff_t>(v + pad) * s + (u + pad); };
  auto in_frame = [&](int u, int v) { return static_cast<std::ptrdiff_t>(v + roi.y) * w + (u + roi.x); };
  thread_local ClusterWorkspace workspace;
  ClusterWorkspace& ws = workspace;  // one thread-local lookup, not one per access
  const float* px = view.x.data();
  const float* py = view.y.data();
  const float* pz = view.z.data();
  const float* depth = frame.depth.data();
  auto point = [&](std::ptrdiff_t i) { return Vec3{px[i], py[i], pz[i]}; };
  const auto tol = static_cast<float>(options.tolerance), tol_slope = static_cast<float>(options.tolerance_per_metre);
  auto link_tolerance = [&](std::ptrdiff_t i) { return tol + tol_slope * depth[i]; };

  // Mask pixels with valid depth are points (table frame: distances are the same as in the
  // camera frame); pixels without depth never join. The border is never a point.
  refill<std::uint8_t>(ws.flags, np, 0);
  std::uint8_t* flags = ws.flags.data();
  const int mask_dx = roi.x - object_mask.roi_x, mask_dy = roi.y - object_mask.roi_y;
  auto& point_runs = ws.point_runs;
  point_runs.clear();
  for (int v = 0; v < rh; ++v) {
    const std::uint8_t* m = object_mask.data.data() + static_cast<std::size_t>(v + mask_dy) * object_mask.roi_width + mask_dx;
    const float* d = depth + in_frame(0, v);
    std::uint8_t* out_row = flags + padded(0, v);
    for (int u = 0; u < rw; ++u) out_row[u] = m[u] && valid_depth(d[u]) ? kPoint : 0;
    for (int u = 0; u < rw;) {
      if (!out_row[u]) { ++u; continue; }
      const int begin = u;
      while (u < rw && out_row[u]) ++u;
      point_runs.push_back({v, begin, u});
    }
  }
  auto is_point = [&](std::ptrdiff_t j) { return (flags[j] & kPoint) != 0; };
  // Every point in scan order (the ROI is mostly background in a pile): visit(u, v, j, i).
  auto for_each_point = [&](auto&& visit) {
    for (const auto& [v, u0, u1] : point_runs) {
      const std::ptrdiff_t j0 = padded(0, v), i0 = in_frame(0, v);
      for (int u = u0; u < u1; ++u) visit(u, v, j0 + u, i0 + u);
    }
  };
  // The same on the thread pool, for a visit that writes only its own pixel's entries (and
  // reads none that another visit writes), so the result does not depend on the threads.
  auto for_each_point_parallel = [&](auto&& visit) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, point_runs.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const auto& [v, u0, u1] = point_runs[k];
        const std::ptrdiff_t j0 = padded(0, v), i0 = in_frame(0, v);
        for (int u = u0; u < u1; ++u) visit(u, v, j0 + u, i0 + u);
      }
    });
  };

  refill<std::uint8_t>(ws.edge, static_cast<std::size_t>(rw) * rh, 0);
  std::uint8_t* edge = ws.edge.data();
  if (creases) {
    // Surface normals by central differences over `normal_radius` (one-sided next to a depth
    // step, so a normal never mixes two surfaces), oriented towards the camera.
    const Vec3 camera{static_cast<float>(view.camera_to_table(0, 3)), static_cast<float>(view.camera_to_table(1, 3)),
                      static_cast<float>(view.camera_to_table(2, 3))};
    const auto f = static_cast<float>(0.5 * (frame.intrinsics.fx + frame.intrinsics.fy));
    const auto radius_px = static_cast<float>(options.normal_radius) * f;
    ws.step.resize(np);  // stencil length per point, read only at points
    std::uint8_t* step = ws.step.data();
    ws.normals.resize(np);  // read only where kNormal is set
    Vec3* normal = ws.normals.data();
    // Difference along a direction over k pixels (offsets dj, di): central when both sides
    // continue the surface.
    auto difference = [&](std::ptrdiff_t j, std::ptrdiff_t i, std::ptrdiff_t dj, std::ptrdiff_t di, float limit, Vec3& d) {
      const Vec3 p = point(i);
      bool fwd = is_point(j + dj), bwd = is_point(j - dj);
      Vec3 a{}, b{};
      if (fwd) { a = point(i + di) - p; fwd = a.norm2() < limit * limit; }
      if (bwd) { b = p - point(i - di); bwd = b.norm2() < limit * limit; }
      if (fwd && bwd) d = a + b;
      else if (fwd) d = a;
      else if (bwd) d = b;
      else return false;
      return true;
    };
    // Each point writes only its own step and normal (zero: none), and reads only the flags,
    // which no one writes here; the kNormal flags are set afterwards.
    for_each_point_parallel([&](int, int, std::ptrdiff_t j, std::ptrdiff_t i) {
      const int k = std::clamp(static_cast<int>(std::lround(radius_px / depth[i])), 1, kMaxStep);
      step[j] = static_cast<std::uint8_t>(k);
      normal[j] = Vec3{0.0f, 0.0f, 0.0f};
      const float limit = static_cast<float>(k) * link_tolerance(i);
      Vec3 du{}, dv{};
      if (!difference(j, i, k, k, limit, du) || !difference(j, i, k * s, k * static_cast<std::ptrdiff_t>(w), limit, dv)) return;
      Vec3 nrm = dv.cross(du);
      const float len2 = nrm.norm2();
      if (!(len2 > 0)) return;
      const float sign = (nrm.dot(camera - point(i)) >= 0 ? 1.0f : -1.0f) / std::sqrt(len2);
      normal[j] = Vec3{sign * nrm.x, sign * nrm.y, sign * nrm.z};
    });
    for_each_point([&](int, int, std::ptrdiff_t j, std::ptrdiff_t) {
      if (normal[j].nonzero()) flags[j] |= kNormal;
    });
    const auto cos_crease = static_cast<float>(std::cos(options.crease_angle_deg * M_PI / 180.0));
    const int dirs[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
    std::ptrdiff_t dir_j[4], dir_i[4];
    for (int q = 0; q < 4; ++q) {
      dir_j[q] = dirs[q][0] + dirs[q][1] * s;
      dir_i[q] = dirs[q][0] + dirs[q][1] * static_cast<std::ptrdiff_t>(w);
    }
    // Each point reads the normals (all final) and writes its own edge pixel.
    for_each_point_parallel([&](int u, int v, std::ptrdiff_t j, std::ptrdiff_t i) {
      const int k = step[j];
      for (int q = 0; q < 4; ++q) {
        // Normals k pixels to either side: a concave turn sharper than the crease angle is
        // where two surfaces of different objects meet (LCCP-style convexity test).
        const std::ptrdiff_t ja = j - k * dir_j[q], jb = j + k * dir_j[q];
        if (!(flags[ja] & flags[jb] & kNormal)) continue;
        const Vec3 na = normal[ja], nb = normal[jb];
        if (na.dot(nb) >= cos_crease) continue;
        const Vec3 pa = point(i - k * dir_i[q]), pb = point(i + k * dir_i[q]);
        const float span = 2.0f * static_cast<float>(k) * link_tolerance(i);
        if ((pa - pb).norm2() > span * span) continue;  // a depth step, not a crease
        if ((na - nb).dot(pa - pb) < 0) {
          edge[static_cast<std::size_t>(v) * rw + u] = 255;
          return;
        }
      }
    });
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
        if (st[u] >= thr4) edge[static_cast<std::size_t>(v) * rw + u] = 255;
    }
  }
  if (any_edges) {
    // One pixel of dilation closes the gaps that depth noise leaves in an edge line.
    cv::Mat edges(rh, rw, CV_8UC1, edge);
    cv::dilate(edges, edges, cv::Mat());
  }

  // Union-find over the non-edge points: 8-neighbours closer than the tolerance join (the
  // tolerance of the pixel first in scan order). A parent always precedes its child in scan
  // order (unions hang the later root under the earlier one).
  refill<std::int32_t>(ws.parent, np, -1);  // -1: not a point (or an edge pixel, assigned later)
  std::int32_t* parent = ws.parent.data();
  for_each_point([&](int u, int v, std::ptrdiff_t j, std::ptrdiff_t) {
    if (!edge[static_cast<std::size_t>(v) * rw + u]) parent[j] = static_cast<std::int32_t>(j);
  });
  auto root = [&](std::int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto close = [&](std::ptrdiff_t ia, std::ptrdiff_t ib) {
    const float t = link_tolerance(ia);
    return (point(ia) - point(ib)).norm2() <= t * t;
  };
  const std::ptrdiff_t forward_j[4] = {1, s, s + 1, s - 1};
  const std::ptrdiff_t forward_i[4] = {1, w, w + 1, w - 1};
  for_each_point([&](int, int, std::ptrdiff_t j, std::ptrdiff_t i) {
    if (parent[j] < 0) return;
    for (int q = 0; q < 4; ++q) {
      const std::ptrdiff_t b = j + forward_j[q];
      if (parent[b] < 0 || !close(i, i + forward_i[q])) continue;
      const auto ra = root(static_cast<std::int32_t>(j)), rb = root(static_cast<std::int32_t>(b));
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  });
  // Flattening in scan order (each parent is final before its children) and component sizes
  // at the roots; the root is its component's first pixel in scan order.
  ws.size.resize(np);  // written and read at roots only
  std::int32_t* size = ws.size.data();
  for_each_point([&](int, int, std::ptrdiff_t j, std::ptrdiff_t) {
    if (parent[j] < 0) return;
    if (parent[j] == j) size[j] = 1;
    else ++size[parent[j] = parent[parent[j]]];
  });

  // Seeds: clusters of at least min_points (before growth, a quarter of it when edges were cut
  // out, since the edge bands take pixels from every cluster). Then edge pixels and smaller
  // fragments join the seed they touch in 3-D first (breadth-first, so each pixel goes to the
  // nearest seed along the surface). Only seed pixels next to such a point can grow (the
  // others would be taken from the queue without effect), so only they are queued, in scan
  // order as all seed pixels would be.
  const int seed_points = any_edges ? std::max(1, options.min_points / 4) : options.min_points;
  ws.label.resize(np);  // read only at points, so only those are written
  std::int32_t* label = ws.label.data();
  std::vector<int> count(1, 0);  // pixels per seed number, grown ones included
  ws.id.resize(np);  // seed number, written and read at the roots of seeds only
  std::int32_t* id = ws.id.data();
  const std::ptrdiff_t nb_j[8] = {1, -1, s, -s, s + 1, -s - 1, -s + 1, s - 1};
  const std::ptrdiff_t nb_i[8] = {1, -1, w, -w, w + 1, -w - 1, -w + 1, w - 1};
  for_each_point([&](int, int, std::ptrdiff_t j, std::ptrdiff_t) {
    const std::int32_t r = parent[j];
    if (r >= 0 && size[r] >= seed_points) {
      if (r == j) {
        id[r] = static_cast<std::int32_t>(count.size());
        count.push_back(size[r]);
      }
      label[j] = id[r];
    } else {
      label[j] = 0;
      if (any_edges)
        for (const std::ptrdiff_t d : nb_j) flags[j + d] |= kFrontier;
    }
  });
  auto& queue = ws.queue;
  queue.clear();
  if (any_edges)
    for_each_point([&](int, int, std::ptrdiff_t j, std::ptrdiff_t i) {
      if ((flags[j] & kFrontier) && label[j] != 0) queue.emplace_back(static_cast<std::int32_t>(j), static_cast<std::int32_t>(i));
    });
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const auto [j, i] = queue[head];
    for (int q = 0; q < 8; ++q) {
      const std::ptrdiff_t b = j + nb_j[q];
      if (!is_point(b) || label[b] != 0 || !close(i, i + nb_i[q])) continue;
      label[b] = label[j];
      ++count[static_cast<std::size_t>(label[b])];
      queue.emplace_back(static_cast<std::int32_t>(b), static_cast<std::int32_t>(i + nb_i[q]));
    }
  }
  // Final size filter on the grown clusters and renumbering 1..N.
  std::vector<int> renumber(count.size(), 0);
  int kept = 0;
  for (std::size_t l = 1; l < count.size(); ++l) if (count[l] >= options.min_points) renumber[l] = ++kept;
  std::int32_t* dst = out.data.data();
  for_each_point([&](int, int, std::ptrdiff_t j, std::ptrdiff_t i) {
    if (label[j]) dst[i] = renumber[static_cast<std::size_t>(label[j])];
  });
  out.count = kept;
}

}  // namespace pilegrasp::perception
