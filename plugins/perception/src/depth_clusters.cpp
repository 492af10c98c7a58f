// Euclidean clustering on the organised cloud above the table (the geometric segmenter).
#include "cv_views.hpp"
#include "label_utils.hpp"

#include <numeric>

namespace pilegrasp::perception {

LabelImage depth_clusters(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                          const ClusterOptions& options) {
  const int w = frame.width(), h = frame.height();
  LabelImage out;
  out.width = w;
  out.height = h;
  out.data.assign(static_cast<std::size_t>(w) * h, 0);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<std::int32_t> parent(n, -1);  // -1: not a point of the mask
  auto root = [&](std::int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  // Mask pixels with valid depth are points (table frame: distances are the same as in the
  // camera frame); pixels without depth never join.
  for (std::size_t i = 0; i < n; ++i)
    if (object_mask.data[i] && valid_depth(frame.depth[i])) parent[i] = static_cast<std::int32_t>(i);
  const auto tol = static_cast<float>(options.tolerance), tol_slope = static_cast<float>(options.tolerance_per_metre);
  auto link = [&](std::size_t a, std::size_t b) {
    if (parent[b] < 0) return;
    const float t = tol + tol_slope * frame.depth[a];
    const float dx = view.x[a] - view.x[b], dy = view.y[a] - view.y[b], dz = view.z[a] - view.z[b];
    if (dx * dx + dy * dy + dz * dz > t * t) return;
    const auto ra = root(static_cast<std::int32_t>(a)), rb = root(static_cast<std::int32_t>(b));
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = view.index(u, v);
      if (parent[i] < 0) continue;
      if (u + 1 < w) link(i, i + 1);
      if (v + 1 < h) {
        link(i, i + w);
        if (u + 1 < w) link(i, i + w + 1);
        if (u > 0) link(i, i + w - 1);
      }
    }
  std::vector<int> size(n, 0);
  for (std::size_t i = 0; i < n; ++i) if (parent[i] >= 0) ++size[root(static_cast<std::int32_t>(i))];
  std::vector<int> id(n, 0);
  int next = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (parent[i] < 0) continue;
    const auto r = root(static_cast<std::int32_t>(i));
    if (size[r] < options.min_points) continue;
    if (id[r] == 0) id[r] = ++next;
    out.data[i] = id[r];
  }
  out.count = next;
  return out;
}

}  // namespace pilegrasp::perception
