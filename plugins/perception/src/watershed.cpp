// Watershed over-segmentation of the object mask (§4.1 b, Fig. 3), flooding grey level and height.
#include "cv_views.hpp"
#include "label_utils.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pilegrasp::perception {

namespace detail {

cv::Rect nonzero_bounds(const cv::Mat& mask8, int margin) {
  // A row scan (no point list): the first and last non-zero column of each row.
  int x0 = mask8.cols, x1 = -1, y0 = -1, y1 = -1;
  for (int v = 0; v < mask8.rows; ++v) {
    const auto* row = mask8.ptr<std::uint8_t>(v);
    int first = 0;
    while (first < mask8.cols && !row[first]) ++first;
    if (first == mask8.cols) continue;
    int last = mask8.cols - 1;
    while (!row[last]) --last;
    x0 = std::min(x0, first);
    x1 = std::max(x1, last);
    if (y0 < 0) y0 = v;
    y1 = v;
  }
  if (y0 < 0) return {};
  cv::Rect r(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  r.x -= margin; r.y -= margin; r.width += 2 * margin; r.height += 2 * margin;
  return r & cv::Rect(0, 0, mask8.cols, mask8.rows);
}

void merge_edgeless(cv::Mat& labels, const cv::Mat& edges, double min_edge_fraction) {
  double max_label_d = 0;
  cv::minMaxLoc(labels, nullptr, &max_label_d);
  const int n = static_cast<int>(max_label_d) + 1;
  std::map<std::pair<int, int>, std::pair<int, int>> border;  // (a < b) -> (edge pairs, all pairs)
  auto visit = [&](int a, int b, bool edge) {
    if (a <= 0 || b <= 0 || a == b) return;
    auto& c = border[std::minmax(a, b)];
    c.first += edge;
    ++c.second;
  };
  for (int v = 0; v < labels.rows; ++v) {
    const int* row = labels.ptr<int>(v);
    const int* below = v + 1 < labels.rows ? labels.ptr<int>(v + 1) : nullptr;
    const auto* e = edges.ptr<std::uint8_t>(v);
    const auto* eb = v + 1 < labels.rows ? edges.ptr<std::uint8_t>(v + 1) : nullptr;
    for (int u = 0; u < labels.cols; ++u) {
      if (u + 1 < labels.cols) visit(row[u], row[u + 1], e[u] || e[u + 1]);
      if (below) visit(row[u], below[u], e[u] || eb[u]);
    }
  }
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int x) { while (parent[x] != x) x = parent[x] = parent[parent[x]]; return x; };
  for (const auto& [pair, count] : border)
    if (static_cast<double>(count.first) < min_edge_fraction * count.second) {
      const int ra = root(pair.first), rb = root(pair.second);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  for (int v = 0; v < labels.rows; ++v) {
    int* row = labels.ptr<int>(v);
    for (int u = 0; u < labels.cols; ++u) if (row[u] > 0) row[u] = root(row[u]);
  }
}

int merge_small_and_renumber(cv::Mat& labels, int min_area) {
  double max_label_d = 0;
  cv::minMaxLoc(labels, nullptr, &max_label_d);
  const int n = static_cast<int>(max_label_d) + 1;
  std::vector<int> area(static_cast<std::size_t>(n), 0);
  std::map<std::pair<int, int>, int> border;  // (a < b) -> shared 4-neighbour edges
  for (int v = 0; v < labels.rows; ++v) {
    const int* row = labels.ptr<int>(v);
    const int* below = v + 1 < labels.rows ? labels.ptr<int>(v + 1) : nullptr;
    for (int u = 0; u < labels.cols; ++u) {
      const int a = row[u];
      if (a <= 0) continue;
      ++area[a];
      if (u + 1 < labels.cols && row[u + 1] > 0 && row[u + 1] != a) ++border[std::minmax(a, row[u + 1])];
      if (below && below[u] > 0 && below[u] != a) ++border[std::minmax(a, below[u])];
    }
  }
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int x) { while (parent[x] != x) x = parent[x] = parent[parent[x]]; return x; };
  std::vector<int> order;
  for (int i = 1; i < n; ++i) if (area[i] > 0 && area[i] < min_area) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return area[a] < area[b]; });
  std::vector<int> merged_area = area;
  for (int s : order) {
    const int rs = root(s);
    if (merged_area[rs] >= min_area) continue;  // grew by earlier merges
    int best = -1, best_len = 0;
    for (const auto& [pair, len] : border) {
      int other = -1;
      if (root(pair.first) == rs && root(pair.second) != rs) other = root(pair.second);
      else if (root(pair.second) == rs && root(pair.first) != rs) other = root(pair.first);
      if (other >= 0 && len > best_len) { best = other; best_len = len; }
    }
    if (best < 0) continue;
    parent[rs] = best;
    merged_area[best] += merged_area[rs];
  }
  std::vector<int> renumber(static_cast<std::size_t>(n), 0);
  int next = 0;
  for (int i = 1; i < n; ++i)
    if (area[i] > 0 && renumber[root(i)] == 0) renumber[root(i)] = ++next;
  for (int v = 0; v < labels.rows; ++v) {
    int* row = labels.ptr<int>(v);
    for (int u = 0; u < labels.cols; ++u) row[u] = row[u] > 0 ? renumber[root(row[u])] : 0;
  }
  return next;
}

/// Side walls seen in perspective are steep surfaces; a segment made mostly of steep pixels is
/// the wall of the object it hangs from: merged into the highest neighbour it joins in 3-D.
void merge_walls(cv::Mat& labels, const TableView& view, cv::Rect roi, double wall_slope_deg) {
  constexpr int kBaseline = 4;        // px; beyond the per-pixel depth noise of a flat top
  constexpr float kMinRise = 0.004f;  // m; rises below this are noise, not walls
  constexpr float kJoin = 0.02f;      // m; border pixel pairs closer than this are joined in 3-D
  const float slope = static_cast<float>(std::tan(wall_slope_deg * M_PI / 180.0));
  double max_label_d = 0;
  cv::minMaxLoc(labels, nullptr, &max_label_d);
  const int n = static_cast<int>(max_label_d) + 1;
  std::vector<int> pixels(static_cast<std::size_t>(n), 0), steep(static_cast<std::size_t>(n), 0);
  std::vector<std::vector<float>> heights(static_cast<std::size_t>(n));
  std::map<std::pair<int, int>, std::pair<int, int>> border;  // (a, b) -> (joined pairs, all pairs)
  auto at = [&](int u, int v) { return view.index(u + roi.x, v + roi.y); };
  auto is_steep = [&](std::size_t a, std::size_t b) {
    const float dz = std::abs(view.z[a] - view.z[b]);
    const float dxy = std::hypot(view.x[a] - view.x[b], view.y[a] - view.y[b]);
    return dz > kMinRise && dz > slope * dxy;  // false when either is NaN
  };
  for (int v = 0; v < labels.rows; ++v) {
    const int* row = labels.ptr<int>(v);
    for (int u = 0; u < labels.cols; ++u) {
      const int l = row[u];
      if (l <= 0) continue;
      const std::size_t i = at(u, v);
      if (!std::isfinite(view.z[i])) continue;
      ++pixels[l];
      heights[l].push_back(view.z[i]);
      bool st = false;
      if (u + kBaseline < labels.cols && row[u + kBaseline] == l) st = st || is_steep(i, at(u + kBaseline, v));
      if (v + kBaseline < labels.rows && labels.at<int>(v + kBaseline, u) == l) st = st || is_steep(i, at(u, v + kBaseline));
      steep[l] += st;
      auto pair = [&](int uu, int vv) {
        const int o = labels.at<int>(vv, uu);
        if (o <= 0 || o == l) return;
        const std::size_t j = at(uu, vv);
        const float d = std::hypot(view.x[i] - view.x[j], view.y[i] - view.y[j], view.z[i] - view.z[j]);
        auto& c1 = border[{l, o}];
        auto& c2 = border[{o, l}];
        const bool joined = d < kJoin;
        c1.first += joined; ++c1.second;
        c2.first += joined; ++c2.second;
      };
      if (u + 1 < labels.cols) pair(u + 1, v);
      if (v + 1 < labels.rows) pair(u, v + 1);
    }
  }
  std::vector<float> median(static_cast<std::size_t>(n), 0.0f);
  for (int l = 1; l < n; ++l) {
    auto& h = heights[l];
    if (h.empty()) continue;
    std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(h.size() / 2), h.end());
    median[l] = h[h.size() / 2];
  }
  std::vector<int> target(static_cast<std::size_t>(n));
  std::iota(target.begin(), target.end(), 0);
  auto is_wall = [&](int l) { return pixels[l] > 0 && 2 * steep[l] > pixels[l]; };
  for (int l = 1; l < n; ++l) {
    if (!is_wall(l)) continue;
    int best = -1;
    for (const auto& [key, count] : border) {
      if (key.first != l || is_wall(key.second) || 2 * count.first < count.second) continue;
      if (best < 0 || median[key.second] > median[best]) best = key.second;
    }
    if (best > 0) target[l] = best;
  }
  for (int v = 0; v < labels.rows; ++v) {
    int* row = labels.ptr<int>(v);
    for (int u = 0; u < labels.cols; ++u) if (row[u] > 0) row[u] = target[row[u]];
  }
}

}  // namespace detail

LabelImage watershed_segments(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                              const WatershedOptions& options) {
  LabelImage out;
  watershed_segments(frame, view, object_mask, options, out);
  return out;
}

void watershed_segments(const RgbdFrame& frame, const TableView& view, const Mask& object_mask,
                        const WatershedOptions& options, LabelImage& out) {
  const int w = frame.width(), h = frame.height();
  detail::reset_labels(out, w, h);
  cv::Rect roi = detail::nonzero_bounds(detail::mask_view(object_mask), 0);
  if (roi.empty()) return;  // an all-black mask: no objects, a normal result
  // Frame rectangle of the objects plus a background margin for the watershed's outer marker.
  constexpr int kMargin = 2;
  roi = cv::Rect(roi.x + object_mask.roi_x - kMargin, roi.y + object_mask.roi_y - kMargin, roi.width + 2 * kMargin,
                 roi.height + 2 * kMargin) & cv::Rect(0, 0, w, h);
  out.bounds = {roi.x, roi.y, roi.width, roi.height};

  // Scratch images of the mask's bounding rectangle, kept per thread: create() reuses them
  // when the size repeats, so a frame costs no allocation or page fault here.
  thread_local cv::Mat mask, grey, height, edges, strength, dx, dy, core, dist, region, seeds, markers, comp, flood;
  thread_local cv::Mat channels[3];
  detail::mask_crop(object_mask, roi, mask);
  cv::cvtColor(detail::color_view(frame)(roi), grey, cv::COLOR_RGB2GRAY);
  height.create(roi.size(), CV_32FC1);
  for (int v = 0; v < roi.height; ++v) {
    auto* hp = height.ptr<float>(v);
    for (int u = 0; u < roi.width; ++u) hp[u] = view.z[view.index(u + roi.x, v + roi.y)];
  }

  // Edges between objects: grey-level steps and height steps, only inside the mask.
  edges.create(roi.size(), CV_8UC1);
  edges.setTo(0);
  if (options.color_edge_threshold > 0) {
    // Largest Sobel response over the R, G and B channels: two objects of equal grey level but
    // different colour still have an edge between them.
    cv::split(detail::color_view(frame)(roi), channels);
    strength.create(roi.size(), CV_16S);
    strength.setTo(0);
    for (const auto& ch : channels) {
      cv::Sobel(ch, dx, CV_16S, 1, 0, 3);
      cv::Sobel(ch, dy, CV_16S, 0, 1, 3);
      for (int v = 0; v < roi.height; ++v) {
        const auto* px = dx.ptr<short>(v);
        const auto* py = dy.ptr<short>(v);
        auto* st = strength.ptr<short>(v);
        for (int u = 0; u < roi.width; ++u)
          st[u] = std::max<short>(st[u], static_cast<short>(std::max(std::abs(px[u]), std::abs(py[u]))));
      }
    }
    // A colour step of D gives a response of 4 D with the 3x3 Sobel kernel.
    const int thr4 = static_cast<int>(std::lround(4.0 * options.color_edge_threshold));
    for (int v = 0; v < roi.height; ++v) {
      const auto* st = strength.ptr<short>(v);
      auto* e = edges.ptr<std::uint8_t>(v);
      for (int u = 0; u < roi.width; ++u)
        if (st[u] >= thr4) e[u] = 255;
    }
  }
  if (options.depth_edge_threshold > 0) {
    const auto thr = static_cast<float>(options.depth_edge_threshold);
    for (int v = 0; v < roi.height; ++v) {
      const auto* hp = height.ptr<float>(v);
      const auto* hb = v + 1 < roi.height ? height.ptr<float>(v + 1) : nullptr;
      auto* e = edges.ptr<std::uint8_t>(v);
      auto* eb = v + 1 < roi.height ? edges.ptr<std::uint8_t>(v + 1) : nullptr;
      for (int u = 0; u < roi.width; ++u) {
        if (u + 1 < roi.width && std::abs(hp[u] - hp[u + 1]) > thr) e[u] = e[u + 1] = 255;  // NaN: false
        if (hb && std::abs(hp[u] - hb[u]) > thr) e[u] = eb[u] = 255;
      }
    }
  }
  mask.copyTo(core);
  core.setTo(0, edges);

  // Markers: the cores of each edge-free region (distance-transform peaks).
  cv::distanceTransform(core, dist, cv::DIST_L2, 3);
  const int n_regions = cv::connectedComponents(core, region, 8, CV_32S);
  std::vector<float> region_max(static_cast<std::size_t>(n_regions), 0.0f);
  for (int v = 0; v < roi.height; ++v) {
    const int* r = region.ptr<int>(v);
    const float* d = dist.ptr<float>(v);
    for (int u = 0; u < roi.width; ++u) region_max[r[u]] = std::max(region_max[r[u]], d[u]);
  }
  seeds.create(roi.size(), CV_8UC1);
  seeds.setTo(0);
  const auto ratio = static_cast<float>(options.marker_distance_ratio);
  const auto min_dist = static_cast<float>(options.min_marker_distance_px);
  for (int v = 0; v < roi.height; ++v) {
    const int* r = region.ptr<int>(v);
    const float* d = dist.ptr<float>(v);
    auto* s = seeds.ptr<std::uint8_t>(v);
    for (int u = 0; u < roi.width; ++u)
      if (r[u] > 0 && region_max[r[u]] >= min_dist && d[u] >= std::max(ratio * region_max[r[u]], min_dist)) s[u] = 255;
  }
  int n_markers = cv::connectedComponents(seeds, markers, 8, CV_32S) - 1;
  // A mask component without any marker (thin, or all edge) becomes one marker of its own.
  const int n_comp = cv::connectedComponents(mask, comp, 8, CV_32S);
  std::vector<int> comp_marker(static_cast<std::size_t>(n_comp), 0);
  for (int v = 0; v < roi.height; ++v) {
    const int* c = comp.ptr<int>(v);
    const int* m = markers.ptr<int>(v);
    for (int u = 0; u < roi.width; ++u) if (m[u] > 0) comp_marker[c[u]] = m[u];
  }
  std::vector<std::uint8_t> own_marker(static_cast<std::size_t>(n_comp), 0);
  for (int i = 1; i < n_comp; ++i)
    if (comp_marker[i] == 0) { comp_marker[i] = ++n_markers; own_marker[i] = 1; }
  const int background = n_markers + 1;

  // Flooding image: grey level, height, and a channel that makes leaving the mask the most
  // expensive step, so the background marker never floods object pixels.
  flood.create(roi.size(), CV_8UC3);
  const auto gain = static_cast<float>(options.depth_gain);
  for (int v = 0; v < roi.height; ++v) {
    const auto* g = grey.ptr<std::uint8_t>(v);
    const auto* hp = height.ptr<float>(v);
    const auto* mk = mask.ptr<std::uint8_t>(v);
    const int* c = comp.ptr<int>(v);
    int* m = markers.ptr<int>(v);
    auto* f = flood.ptr<cv::Vec3b>(v);
    for (int u = 0; u < roi.width; ++u) {
      const float hv = std::isfinite(hp[u]) ? std::clamp(hp[u] * gain, 0.0f, 254.0f) : 0.0f;
      f[u] = cv::Vec3b(static_cast<std::uint8_t>(g[u] * 254 / 255), static_cast<std::uint8_t>(hv),
                       mk[u] ? 0 : 255);
      if (!mk[u]) m[u] = background;
      else if (own_marker[c[u]]) m[u] = comp_marker[c[u]];
    }
  }
  cv::watershed(flood, markers);

  // Watershed lines (-1) inside the mask join the neighbouring segment of the closest height.
  for (int pass = 0; pass < 2; ++pass)
    for (int v = 0; v < roi.height; ++v) {
      int* m = markers.ptr<int>(v);
      for (int u = 0; u < roi.width; ++u) {
        if (m[u] != -1) continue;
        if (!mask.at<std::uint8_t>(v, u)) { m[u] = 0; continue; }
        const float hz = height.at<float>(v, u);
        int best = -1;
        float best_dz = std::numeric_limits<float>::infinity();
        const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
        for (int q = 0; q < 4; ++q) {
          const int uu = u + du[q], vv = v + dv[q];
          if (uu < 0 || vv < 0 || uu >= roi.width || vv >= roi.height) continue;
          const int c = markers.at<int>(vv, uu);
          if (c <= 0 || c == background) continue;
          float dz = std::abs(height.at<float>(vv, uu) - hz);
          if (!std::isfinite(dz)) dz = 1e6f;  // no depth: any segment, last choice
          if (best < 0 || dz < best_dz) { best = c; best_dz = dz; }
        }
        if (best > 0) m[u] = best;
      }
    }
  for (int v = 0; v < roi.height; ++v) {
    int* m = markers.ptr<int>(v);
    const auto* mk = mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < roi.width; ++u) if (!mk[u] || m[u] == background || m[u] < 0) m[u] = 0;
  }
  if (options.wall_slope_deg < 90) detail::merge_walls(markers, view, roi, options.wall_slope_deg);
  if (options.merge_edgeless_fraction > 0) detail::merge_edgeless(markers, edges, options.merge_edgeless_fraction);
  out.count = detail::merge_small_and_renumber(markers, options.min_segment_area_px);
  cv::Mat dst = detail::label_view(out)(roi);
  markers.copyTo(dst);
}

}  // namespace pilegrasp::perception
