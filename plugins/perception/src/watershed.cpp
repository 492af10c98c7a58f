// Watershed over-segmentation of the object mask (§4.1 b, Fig. 3), flooding grey level and height.
#include "cv_views.hpp"
#include "label_utils.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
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
  PairTable<std::pair<int, int>> border(n);  // (a < b) -> (edge pairs, all pairs)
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
  for (const auto& [pair, count] : border.sorted())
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
  PairTable<int> border(n);  // (a < b) -> shared 4-neighbour edges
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
  const auto& border_pairs = border.sorted();
  for (int s : order) {
    const int rs = root(s);
    if (merged_area[rs] >= min_area) continue;  // grew by earlier merges
    int best = -1, best_len = 0;
    for (const auto& [pair, len] : border_pairs) {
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
void merge_walls(cv::Mat& labels, const TableView& view, cv::Rect roi, double wall_slope_deg, int baseline_px) {
  const int kBaseline = baseline_px;  // px; beyond the per-pixel depth noise of a flat top
  constexpr float kMinRise = 0.004f;  // m; rises below this are noise, not walls
  constexpr float kJoin = 0.02f;      // m; border pixel pairs closer than this are joined in 3-D
  const float slope = static_cast<float>(std::tan(wall_slope_deg * M_PI / 180.0));
  double max_label_d = 0;
  cv::minMaxLoc(labels, nullptr, &max_label_d);
  const int n = static_cast<int>(max_label_d) + 1;
  std::vector<int> pixels(static_cast<std::size_t>(n), 0), steep(static_cast<std::size_t>(n), 0);
  thread_local std::vector<std::vector<float>> tls_heights;  // reused: keeps each list's capacity
  auto& heights = tls_heights;  // one thread-local lookup, not one per pixel
  if (heights.size() < static_cast<std::size_t>(n)) heights.resize(static_cast<std::size_t>(n));
  for (int l = 0; l < n; ++l) heights[l].clear();
  PairTable<std::pair<int, int>> border(n);  // (a, b) -> (joined pairs, all pairs)
  auto at = [&](int u, int v) { return view.index(u + roi.x, v + roi.y); };
  const float slope2 = slope * slope;
  auto is_steep = [&](std::size_t a, std::size_t b) {
    const float dz = std::abs(view.z[a] - view.z[b]);
    const float dx = view.x[a] - view.x[b], dy = view.y[a] - view.y[b];
    return dz > kMinRise && dz * dz > slope2 * (dx * dx + dy * dy);  // false when either is NaN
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
        const float dx = view.x[i] - view.x[j], dy = view.y[i] - view.y[j], dz = view.z[i] - view.z[j];
        const bool joined = dx * dx + dy * dy + dz * dz < kJoin * kJoin;  // false when either is NaN
        auto& c1 = border[{l, o}];
        c1.first += joined; ++c1.second;
        auto& c2 = border[{o, l}];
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
  const auto& border_pairs = border.sorted();
  for (int l = 1; l < n; ++l) {
    if (!is_wall(l)) continue;
    int best = -1;
    for (const auto& [key, count] : border_pairs) {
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

namespace {

/// Sets `edges` (8-bit, the size of `colour`) to 255 where the largest Sobel response over the
/// R, G and B channels reaches a colour step of `threshold`: two objects of equal grey level but
/// different colour still have an edge between them.
void mark_colour_edges(const cv::Mat& colour, double threshold, cv::Mat& edges) {
  thread_local cv::Mat dx, dy;
  // One Sobel pass per direction on the three-channel image (no split).
  cv::Sobel(colour, dx, CV_16S, 1, 0, 3);
  cv::Sobel(colour, dy, CV_16S, 0, 1, 3);
  // A colour step of D gives a response of 4 D with the 3x3 Sobel kernel.
  const int thr4 = static_cast<int>(std::lround(4.0 * threshold));
  for (int v = 0; v < colour.rows; ++v) {
    auto* px = dx.ptr<short>(v);
    const auto* py = dy.ptr<short>(v);
    // Element-wise first (vectorises over the interleaved channels), then per pixel.
    for (int k = 0; k < 3 * colour.cols; ++k)
      px[k] = static_cast<short>(std::max(std::abs(px[k]), std::abs(py[k])));
    auto* e = edges.ptr<std::uint8_t>(v);
    for (int u = 0; u < colour.cols; ++u)
      if (std::max({px[3 * u], px[3 * u + 1], px[3 * u + 2]}) >= thr4) e[u] = 255;
  }
}

/// The watershed proper on one rectangle: `colour`, `mask` and the returned `markers` are
/// roi-sized, heights and 3-D points come from `view` at `roi`. `scale` is the size of one
/// pixel here in frame pixels (2 at half resolution): pixel-unit options are divided by it.
/// `colour_edges`, if given, replaces the colour-edge detection on `colour`.
/// Returns the number of segments (labels 1..N in `markers`).
int flood_segments(const cv::Mat& colour, const cv::Mat& mask, const TableView& view, cv::Rect roi,
                   const WatershedOptions& options, int scale, const cv::Mat* colour_edges, cv::Mat& markers) {
  // Scratch images of the mask's bounding rectangle, kept per thread: create() reuses them
  // when the size repeats, so a frame costs no allocation or page fault here.
  struct Scratch {
    cv::Mat grey, height, edges, core, dist, region, seeds, comp, flood;
  };
  thread_local Scratch scratch;
  // References: one thread-local lookup, not one per access in the pixel loops.
  cv::Mat &grey = scratch.grey, &height = scratch.height, &edges = scratch.edges, &core = scratch.core,
          &dist = scratch.dist, &region = scratch.region, &seeds = scratch.seeds, &comp = scratch.comp,
          &flood = scratch.flood;
  cv::cvtColor(colour, grey, cv::COLOR_RGB2GRAY);
  height.create(roi.size(), CV_32FC1);
  for (int v = 0; v < roi.height; ++v) {
    auto* hp = height.ptr<float>(v);
    for (int u = 0; u < roi.width; ++u) hp[u] = view.z[view.index(u + roi.x, v + roi.y)];
  }

  // Edges between objects: grey-level steps and height steps, only inside the mask.
  edges.create(roi.size(), CV_8UC1);
  edges.setTo(0);
  if (colour_edges != nullptr) edges.setTo(255, *colour_edges);
  else if (options.color_edge_threshold > 0) mark_colour_edges(colour, options.color_edge_threshold, edges);
  if (options.depth_edge_threshold > 0) {
    const auto thr = static_cast<float>(options.depth_edge_threshold);
    for (int v = 0; v < roi.height; ++v) {
      const auto* hp = height.ptr<float>(v);
      const auto* hb = v + 1 < roi.height ? height.ptr<float>(v + 1) : nullptr;
      auto* e = edges.ptr<std::uint8_t>(v);
      auto* eb = v + 1 < roi.height ? edges.ptr<std::uint8_t>(v + 1) : nullptr;
      if (scale == 1) {
        for (int u = 0; u < roi.width; ++u) {
          if (u + 1 < roi.width && std::abs(hp[u] - hp[u + 1]) > thr) e[u] = e[u + 1] = 255;  // NaN: false
          if (hb && std::abs(hp[u] - hb[u]) > thr) e[u] = eb[u] = 255;
        }
      } else {
        // A block is as wide as the two-pixel edge band at full resolution: only the upper side
        // of a step is marked, so edges do not eat twice the surface.
        for (int u = 0; u < roi.width; ++u) {
          if (u + 1 < roi.width && std::abs(hp[u] - hp[u + 1]) > thr) (hp[u] > hp[u + 1] ? e[u] : e[u + 1]) = 255;
          if (hb && std::abs(hp[u] - hb[u]) > thr) (hp[u] > hb[u] ? e[u] : eb[u]) = 255;
        }
      }
    }
  }
  mask.copyTo(core);
  core.setTo(0, edges);

  // Markers: the cores of each edge-free region (distance-transform peaks).
  cv::distanceTransform(core, dist, cv::DIST_L2, 3);
  const int n_regions = cv::connectedComponents(core, region, 8, CV_32S);
  std::vector<float> region_max(static_cast<std::size_t>(n_regions), 0.0f);
  // Region 0 (edges and background) is never a marker. Runs of one region keep their maximum
  // in a register (no store-to-load chain through region_max).
  for (int v = 0; v < roi.height; ++v) {
    const int* r = region.ptr<int>(v);
    const float* d = dist.ptr<float>(v);
    for (int u = 0; u < roi.width;) {
      const int l = r[u];
      if (l == 0) { ++u; continue; }
      float run_max = region_max[l];
      for (; u < roi.width && r[u] == l; ++u) run_max = std::max(run_max, d[u]);
      region_max[l] = run_max;
    }
  }
  seeds.create(roi.size(), CV_8UC1);
  seeds.setTo(0);
  const auto ratio = static_cast<float>(options.marker_distance_ratio);
  const auto min_dist = static_cast<float>(options.min_marker_distance_px / scale);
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
  std::array<std::uint8_t, 256> grey_level{};  // 0..254: 255 is kept for "outside the mask"
  for (int i = 0; i < 256; ++i) grey_level[i] = static_cast<std::uint8_t>(i * 254 / 255);
  for (int v = 0; v < roi.height; ++v) {
    const auto* g = grey.ptr<std::uint8_t>(v);
    const auto* hp = height.ptr<float>(v);
    const auto* mk = mask.ptr<std::uint8_t>(v);
    auto* f = flood.ptr<std::uint8_t>(v);
    for (int u = 0; u < roi.width; ++u) {
      const float hv = hp[u] * gain;  // NaN (no depth) fails the comparison: 0
      f[3 * u] = grey_level[g[u]];
      f[3 * u + 1] = static_cast<std::uint8_t>(hv > 0.0f ? std::min(hv, 254.0f) : 0.0f);
      f[3 * u + 2] = mk[u] ? 0 : 255;
    }
    const int* c = comp.ptr<int>(v);
    int* m = markers.ptr<int>(v);
    for (int u = 0; u < roi.width; ++u) {
      if (!mk[u]) m[u] = background;
      else if (own_marker[c[u]]) m[u] = comp_marker[c[u]];
    }
  }
  cv::watershed(flood, markers);

  // Watershed lines (-1) inside the mask join the neighbouring segment of the closest height
  // (a second pass for those whose neighbours were all lines, when there are any).
  bool lines_left = true;
  for (int pass = 0; pass < 2 && lines_left; ++pass) {
    lines_left = false;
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
        else lines_left = true;
      }
    }
  }
  for (int v = 0; v < roi.height; ++v) {
    int* m = markers.ptr<int>(v);
    const auto* mk = mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < roi.width; ++u) if (!mk[u] || m[u] == background || m[u] < 0) m[u] = 0;
  }
  if (options.wall_slope_deg < 90) detail::merge_walls(markers, view, roi, options.wall_slope_deg, std::max(1, 4 / scale));
  // On 2x2 blocks an edge line takes a larger share of a short border; 1.5x the fraction keeps
  // a flat surface split around an object standing on it as one (calibrated on the stacked-box
  // test scene: 0.35-0.5 works there, 0.3 does not).
  const double edgeless = std::min(1.0, options.merge_edgeless_fraction * (scale == 1 ? 1.0 : 1.5));
  if (options.merge_edgeless_fraction > 0) detail::merge_edgeless(markers, edges, edgeless);
  return detail::merge_small_and_renumber(markers, std::max(1, options.min_segment_area_px / (scale * scale)));
}

/// Half-resolution inputs of a frame rectangle: a 2x2 block is in the mask when at least two of
/// its pixels are, colour is the block mean, the 3-D point the mean of its valid pixels.
void half_resolution(const cv::Mat& colour, const cv::Mat& mask, const TableView& view, cv::Rect roi,
                     cv::Mat& colour_h, cv::Mat& mask_h, TableView& view_h) {
  const int w2 = roi.width / 2, h2 = roi.height / 2;
  cv::resize(colour(cv::Rect(0, 0, 2 * w2, 2 * h2)), colour_h, cv::Size(w2, h2), 0, 0, cv::INTER_AREA);
  mask_h.create(h2, w2, CV_8UC1);
  view_h.width = w2;
  view_h.height = h2;
  const std::size_t n = static_cast<std::size_t>(w2) * h2;
  view_h.x.resize(n);
  view_h.y.resize(n);
  view_h.z.resize(n);
  constexpr float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < h2; ++v) {
    const auto* m0 = mask.ptr<std::uint8_t>(2 * v);
    const auto* m1 = mask.ptr<std::uint8_t>(2 * v + 1);
    auto* mh = mask_h.ptr<std::uint8_t>(v);
    const std::size_t r0 = view.index(roi.x, roi.y + 2 * v), r1 = view.index(roi.x, roi.y + 2 * v + 1);
    for (int u = 0; u < w2; ++u) {
      const int in = (m0[2 * u] != 0) + (m0[2 * u + 1] != 0) + (m1[2 * u] != 0) + (m1[2 * u + 1] != 0);
      mh[u] = in >= 2 ? 255 : 0;
      float sx = 0, sy = 0, sz = 0;
      int valid = 0;
      for (const std::size_t i : {r0 + 2 * u, r0 + 2 * u + 1, r1 + 2 * u, r1 + 2 * u + 1})
        if (std::isfinite(view.z[i])) { sx += view.x[i]; sy += view.y[i]; sz += view.z[i]; ++valid; }
      const std::size_t j = static_cast<std::size_t>(v) * w2 + u;
      const float inv = valid ? 1.0f / static_cast<float>(valid) : nan;
      view_h.x[j] = sx * inv;
      view_h.y[j] = sy * inv;
      view_h.z[j] = sz * inv;
    }
  }
}

}  // namespace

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
  thread_local cv::Mat mask, markers;
  detail::mask_crop(object_mask, roi, mask);
  const cv::Mat colour = detail::color_view(frame)(roi);
  cv::Mat dst = detail::label_view(out)(roi);
  if (options.downscale <= 1 || roi.width < 8 || roi.height < 8) {
    out.count = flood_segments(colour, mask, view, roi, options, 1, nullptr, markers);
    markers.copyTo(dst);
    return;
  }
  // Half resolution: markers, flooding and merging on 2x2 blocks; then every frame pixel of the
  // mask takes its block's segment, so the outline keeps full resolution and only the borders
  // between touching segments are quantised to 2 px.
  thread_local cv::Mat colour_h, mask_h;
  thread_local TableView view_h;
  half_resolution(colour, mask, view, roi, colour_h, mask_h, view_h);
  const int w2 = view_h.width, h2 = view_h.height;
  // Colour edges are found at full resolution (block means blur texture and thin lines) and a
  // block is an edge when at least two of its pixels are.
  thread_local cv::Mat edges_full, edges_h;
  const cv::Mat* colour_edges = nullptr;
  if (options.color_edge_threshold > 0) {
    edges_full.create(roi.size(), CV_8UC1);
    edges_full.setTo(0);
    mark_colour_edges(colour, options.color_edge_threshold, edges_full);
    edges_h.create(h2, w2, CV_8UC1);
    for (int v = 0; v < h2; ++v) {
      const auto* e0 = edges_full.ptr<std::uint8_t>(2 * v);
      const auto* e1 = edges_full.ptr<std::uint8_t>(2 * v + 1);
      auto* eh = edges_h.ptr<std::uint8_t>(v);
      for (int u = 0; u < w2; ++u)
        eh[u] = (e0[2 * u] != 0) + (e0[2 * u + 1] != 0) + (e1[2 * u] != 0) + (e1[2 * u + 1] != 0) >= 2 ? 255 : 0;
    }
    colour_edges = &edges_h;
  }
  out.count = flood_segments(colour_h, mask_h, view_h, cv::Rect(0, 0, w2, h2), options, 2, colour_edges, markers);
  for (int v = 0; v < roi.height; ++v) {
    const auto* mk = mask.ptr<std::uint8_t>(v);
    auto* d = dst.ptr<std::int32_t>(v);
    const int v2 = std::min(v / 2, h2 - 1);
    for (int u = 0; u < roi.width; ++u) {
      if (!mk[u]) continue;
      const int u2 = std::min(u / 2, w2 - 1);
      int label = markers.at<int>(v2, u2);
      if (label <= 0) {
        // A mask pixel whose block is outside the half-resolution mask: the neighbouring
        // block's segment of the closest height (any segment when there is no depth).
        const float z = view.z[view.index(u + roi.x, v + roi.y)];
        float best = std::numeric_limits<float>::infinity();
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int uu = u2 + du, vv = v2 + dv;
            if (uu < 0 || vv < 0 || uu >= w2 || vv >= h2) continue;
            const int l = markers.at<int>(vv, uu);
            if (l <= 0) continue;
            float dz = std::abs(view_h.z[static_cast<std::size_t>(vv) * w2 + uu] - z);
            if (!std::isfinite(dz)) dz = 1e6f;
            if (dz < best) { best = dz; label = l; }
          }
      }
      if (label > 0) d[u] = label;
    }
  }
}


}  // namespace pilegrasp::perception
