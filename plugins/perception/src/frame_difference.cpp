// Change detection between pick iterations (§4.1, last paragraph): colour and depth difference
// above noise, opened and area-filtered, plus mask-IoU matching so object ids stay stable.
#include "cv_views.hpp"

#include <pilegrasp/status.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace pilegrasp::perception {

Mask difference_mask(const RgbdFrame& previous, const RgbdFrame& current, const FrameDifferenceOptions& options) {
  check_frame(previous);
  check_frame(current);
  if (previous.width() != current.width() || previous.height() != current.height())
    throw InputError("change detection: previous frame is " + std::to_string(previous.width()) + "x" +
                     std::to_string(previous.height()) + ", current is " + std::to_string(current.width()) + "x" +
                     std::to_string(current.height()));
  const int w = current.width(), h = current.height();
  cv::Mat diff(h, w, CV_8UC1, cv::Scalar(0));
  const int cthr = static_cast<int>(std::lround(options.color_threshold));
  const auto dthr = static_cast<float>(options.depth_threshold);
  const auto dslope = static_cast<float>(options.depth_threshold_per_metre);
  for (int v = 0; v < h; ++v) {
    auto* d = diff.ptr<std::uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      const std::uint8_t* a = &previous.color[3 * i];
      const std::uint8_t* b = &current.color[3 * i];
      const int dc = std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
      bool changed = dc > cthr;
      if (!changed && options.use_depth) {
        // Only where both frames measured: drop-outs flicker at edges and are not changes.
        const float za = previous.depth[i], zb = current.depth[i];
        if (valid_depth(za) && valid_depth(zb)) changed = std::abs(za - zb) > dthr + dslope * std::min(za, zb);
      }
      if (changed) d[u] = 255;
    }
  }
  if (options.open_px > 0) cv::morphologyEx(diff, diff, cv::MORPH_OPEN, detail::disc(options.open_px));
  if (options.min_region_area_px > 1) {
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(diff, labels, stats, centroids, 8, CV_32S);
    for (int v = 0; v < h; ++v) {
      const int* l = labels.ptr<int>(v);
      auto* d = diff.ptr<std::uint8_t>(v);
      for (int u = 0; u < w; ++u)
        if (d[u] && stats.at<int>(l[u], cv::CC_STAT_AREA) < options.min_region_area_px) d[u] = 0;
    }
    (void)n;
  }
  return detail::to_mask(diff, w, h);
}

namespace {

/// Bounding box (frame px) of a mask's set pixels; IoU and overlap loops only visit boxes.
struct MaskBox {
  int u0 = 0, v0 = 0, u1 = -1, v1 = -1;  // inclusive; empty when u1 < u0
  std::size_t count = 0;
};

MaskBox mask_box(const Mask& m) {
  MaskBox b;
  b.u0 = m.width; b.v0 = m.height;
  if (!m.consistent()) return {};
  for (int v = 0; v < m.roi_height; ++v) {
    const std::uint8_t* row = m.data.data() + static_cast<std::size_t>(v) * m.roi_width;
    for (int u = 0; u < m.roi_width; ++u)
      if (row[u]) {
        b.u0 = std::min(b.u0, u + m.roi_x); b.u1 = std::max(b.u1, u + m.roi_x);
        b.v0 = std::min(b.v0, v + m.roi_y); b.v1 = std::max(b.v1, v + m.roi_y);
        ++b.count;
      }
  }
  if (b.count == 0) return {};
  return b;
}

/// Set pixels common to both masks, visiting the overlap of the two boxes clipped to both
/// stored rectangles (everything outside them is 0).
std::size_t intersection(const Mask& a, const MaskBox& ba, const Mask& b, const MaskBox& bb) {
  const int u0 = std::max({ba.u0, bb.u0, a.roi_x, b.roi_x});
  const int u1 = std::min({ba.u1, bb.u1, a.roi_x + a.roi_width - 1, b.roi_x + b.roi_width - 1});
  const int v0 = std::max({ba.v0, bb.v0, a.roi_y, b.roi_y});
  const int v1 = std::min({ba.v1, bb.v1, a.roi_y + a.roi_height - 1, b.roi_y + b.roi_height - 1});
  std::size_t n = 0;
  for (int v = v0; v <= v1; ++v) {
    const std::uint8_t* ra = a.data.data() + static_cast<std::size_t>(v - a.roi_y) * a.roi_width;
    const std::uint8_t* rb = b.data.data() + static_cast<std::size_t>(v - b.roi_y) * b.roi_width;
    for (int u = u0; u <= u1; ++u) n += ra[u - a.roi_x] && rb[u - b.roi_x];
  }
  return n;
}

}  // namespace

double mask_iou(const Mask& a, const Mask& b) {
  if (a.width != b.width || a.height != b.height) return 0.0;
  const MaskBox ba = mask_box(a), bb = mask_box(b);
  if (ba.count + bb.count == 0) return 0.0;
  const auto inter = static_cast<double>(ba.count && bb.count ? intersection(a, ba, b, bb) : 0);
  return inter / (static_cast<double>(ba.count + bb.count) - inter);
}


ChangeReport detect_changes(const RgbdFrame* previous, const std::vector<DetectedObject>& previous_objects,
                            const RgbdFrame& current, std::vector<DetectedObject>& current_objects,
                            const FrameDifferenceOptions& options, int& next_id) {
  ChangeReport report;
  for (const auto& o : previous_objects) next_id = std::max(next_id, o.id + 1);
  if (previous == nullptr) {
    report.changed_region = Mask::full_frame(current.width(), current.height(), 255);
    for (auto& o : current_objects) {
      o.id = next_id++;
      o.changed = true;
      report.changed_ids.push_back(o.id);
    }
    return report;
  }
  report.changed_region = difference_mask(*previous, current, options);

  // Greedy one-to-one matching by decreasing mask IoU (only pairs at or above the threshold).
  struct Pair { double iou; std::size_t cur, prev; };
  std::vector<Pair> pairs;
  const auto same_size = [&](const Mask& m) { return m.width == current.width() && m.height == current.height(); };
  std::vector<MaskBox> cur_box(current_objects.size()), prev_box(previous_objects.size());
  for (std::size_t c = 0; c < current_objects.size(); ++c)
    if (same_size(current_objects[c].mask)) cur_box[c] = mask_box(current_objects[c].mask);
  for (std::size_t p = 0; p < previous_objects.size(); ++p)
    if (same_size(previous_objects[p].mask)) prev_box[p] = mask_box(previous_objects[p].mask);
  for (std::size_t c = 0; c < current_objects.size(); ++c)
    for (std::size_t p = 0; p < previous_objects.size(); ++p) {
      if (cur_box[c].count == 0 || prev_box[p].count == 0) continue;
      const auto inter = static_cast<double>(intersection(current_objects[c].mask, cur_box[c], previous_objects[p].mask, prev_box[p]));
      const double iou = inter / (static_cast<double>(cur_box[c].count + prev_box[p].count) - inter);
      if (iou >= options.match_iou) pairs.push_back({iou, c, p});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.iou > b.iou; });
  std::vector<int> match(current_objects.size(), -1);
  std::vector<std::uint8_t> prev_taken(previous_objects.size(), 0);
  for (const auto& pr : pairs) {
    if (match[pr.cur] >= 0 || prev_taken[pr.prev]) continue;
    match[pr.cur] = static_cast<int>(pr.prev);
    prev_taken[pr.prev] = 1;
  }
  for (std::size_t c = 0; c < current_objects.size(); ++c) {
    auto& o = current_objects[c];
    const int overlap = cur_box[c].count
        ? static_cast<int>(intersection(o.mask, cur_box[c], report.changed_region, cur_box[c])) : 0;
    if (match[c] >= 0) {
      o.id = previous_objects[static_cast<std::size_t>(match[c])].id;
      o.changed = overlap >= options.min_overlap_px;
    } else {
      o.id = next_id++;
      o.changed = true;
    }
    (o.changed ? report.changed_ids : report.kept_ids).push_back(o.id);
  }
  return report;
}

}  // namespace pilegrasp::perception
