// Object extraction: everything that is neither table-coloured nor at table height (§4.1 a).
#include "cv_views.hpp"
#include "label_utils.hpp"

#include <pilegrasp/status.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

namespace pilegrasp::perception {

namespace {

bool hue_in_range(double hue_deg, double lo, double hi) {
  return lo <= hi ? (hue_deg >= lo && hue_deg <= hi) : (hue_deg >= lo || hue_deg <= hi);
}

/// 255 where the pixel matches the table colour.
cv::Mat table_colored(const RgbdFrame& frame, const TableColorModel& model) {
  cv::Mat hsv;
  cv::cvtColor(detail::color_view(frame), hsv, cv::COLOR_RGB2HSV_FULL);  // H 0..255 = 0..360 deg
  // Look-up tables per channel keep the per-pixel cost at three loads.
  std::array<std::uint8_t, 256> hue_ok{}, sat_ok{}, val_ok{};
  for (int i = 0; i < 256; ++i) {
    hue_ok[i] = hue_in_range(i * 360.0 / 256.0, model.hue_min_deg, model.hue_max_deg);
    sat_ok[i] = i / 255.0 >= model.saturation_min && i / 255.0 <= model.saturation_max;
    val_ok[i] = i / 255.0 >= model.value_min && i / 255.0 <= model.value_max;
  }
  cv::Mat out(hsv.size(), CV_8UC1);
  for (int v = 0; v < hsv.rows; ++v) {
    const auto* p = hsv.ptr<cv::Vec3b>(v);
    auto* o = out.ptr<std::uint8_t>(v);
    for (int u = 0; u < hsv.cols; ++u) o[u] = (hue_ok[p[u][0]] & sat_ok[p[u][1]] & val_ok[p[u][2]]) ? 255 : 0;
  }
  return out;
}

/// m[u] = 255 where lo < zs[u] <= hi, else 0 (NaN: 0); returns whether any pixel is set.
/// Restrict parameters and bitwise logic let the loop vectorise.
std::uint8_t mark_height_band(const float* __restrict zs, int width, float lo, float hi, std::uint8_t* __restrict m) {
  std::uint8_t any = 0;
  for (int u = 0; u < width; ++u) {
    const auto in = static_cast<std::uint8_t>((zs[u] > lo) & (zs[u] <= hi));
    m[u] = static_cast<std::uint8_t>(0u - in);
    any |= in;
  }
  return any;
}

void remove_small_components(cv::Mat& mask, int min_area) {
  if (min_area <= 1) return;
  // Plain labelling and our own area count: connectedComponentsWithStats costs about eight
  // times as much here (it also computes centroids and boxes).
  struct Scratch {
    cv::Mat labels;
    std::vector<int> area;
  };
  thread_local Scratch scratch;  // reused: no page faults per frame
  cv::Mat& labels = scratch.labels;
  const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
  scratch.area.assign(static_cast<std::size_t>(n), 0);
  int* area = scratch.area.data();  // one thread-local lookup, not one per pixel
  // Counted run by run, skipping the background (label 0): no store-to-load chain through
  // area[] along a row of one label.
  for (int v = 0; v < mask.rows; ++v) {
    const auto* l = labels.ptr<int>(v);
    for (int u = 0; u < mask.cols;) {
      const int label = l[u];
      const int begin = u;
      while (u < mask.cols && l[u] == label) ++u;
      if (label != 0) area[label] += u - begin;
    }
  }
  // Label 0 is the background (already 0 in the mask).
  if (std::none_of(area + 1, area + n, [&](int a) { return a < min_area; })) return;
  for (int v = 0; v < mask.rows; ++v) {
    const auto* l = labels.ptr<int>(v);
    auto* m = mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < mask.cols; ++u)
      if (area[l[u]] < min_area) m[u] = 0;
  }
}

}  // namespace

Mask extract_object_mask(const RgbdFrame& frame, const TableView& view, const ExtractionOptions& options) {
  Mask out;
  extract_object_mask(frame, view, options, out);
  return out;
}

void extract_object_mask(const RgbdFrame& frame, const TableView& view, const ExtractionOptions& options, Mask& out) {
  const int w = frame.width(), h = frame.height();
  // The threshold pass writes the whole frame into `out`'s buffer (resize() keeps a reused
  // buffer: no page faults), then the mask is cut down in place to the candidates' rectangle.
  out.width = w;
  out.height = h;
  out.data.resize(static_cast<std::size_t>(w) * h);  // every pixel is written below
  cv::Mat mask(h, w, CV_8UC1, out.data.data());
  const auto lo = static_cast<float>(options.min_height), hi = static_cast<float>(options.max_height);
  const bool bounded_workspace = std::isfinite(options.workspace.x_min) || std::isfinite(options.workspace.x_max) ||
                                 std::isfinite(options.workspace.y_min) || std::isfinite(options.workspace.y_max);
  // Candidate rectangle, found during the pass: a row's first and last candidate are searched
  // only in rows that have one.
  int x0 = w, x1 = -1, y0 = -1, y1 = -1;
  for (int v = 0; v < h; ++v) {
    auto* m = mask.ptr<std::uint8_t>(v);
    const std::size_t row = view.index(0, v);
    const float* zs = view.z.data() + row;
    std::uint8_t any = 0;
    if (bounded_workspace) {
      const float* xs = view.x.data() + row;
      const float* ys = view.y.data() + row;
      for (int u = 0; u < w; ++u) {  // NaN for invalid depth: every comparison is false
        m[u] = (zs[u] > lo && zs[u] <= hi && options.workspace.contains(xs[u], ys[u])) ? 255 : 0;
        any |= m[u];
      }
    } else {
      any = mark_height_band(zs, w, lo, hi, m);
    }
    if (!any) continue;
    // The row's first and last candidate (every value is 0 or 255), with the C library's
    // vectorised byte search.
    const int first = static_cast<int>(static_cast<const std::uint8_t*>(std::memchr(m, 255, static_cast<std::size_t>(w))) - m);
    const int last = static_cast<int>(static_cast<const std::uint8_t*>(memrchr(m, 255, static_cast<std::size_t>(w))) - m);
    x0 = std::min(x0, first);
    x1 = std::max(x1, last);
    if (y0 < 0) y0 = v;
    y1 = v;
  }
  if (options.table_color.enabled) {
    const cv::Mat table = table_colored(frame, options.table_color);
    mask.setTo(0, table);  // the rectangle stays a superset of the candidates
  }
  // Morphology and the area filter only on the part of the frame that has candidates.
  const int margin = 2 * std::max(options.open_px, options.close_px) + 2;
  cv::Rect roi;
  if (y0 >= 0)
    roi = cv::Rect(x0 - margin, y0 - margin, x1 - x0 + 1 + 2 * margin, y1 - y0 + 1 + 2 * margin) & cv::Rect(0, 0, w, h);
  if (!roi.empty()) {
    cv::Mat part = mask(roi);
    if (options.open_px > 0) cv::morphologyEx(part, part, cv::MORPH_OPEN, detail::disc(options.open_px));
    if (options.close_px > 0) cv::morphologyEx(part, part, cv::MORPH_CLOSE, detail::disc(options.close_px));
    remove_small_components(part, options.min_area_px);
    roi = detail::nonzero_bounds(part, 0) + roi.tl();
  }
  // Keep only the rectangle: rows move towards the front of the same buffer (never overlapping
  // a row that is still to be read).
  if (roi.empty()) roi = cv::Rect(0, 0, 0, 0);
  for (int v = 0; v < roi.height; ++v)
    std::memmove(out.data.data() + static_cast<std::size_t>(v) * roi.width,
                 out.data.data() + view.index(roi.x, roi.y + v), static_cast<std::size_t>(roi.width));
  out.data.resize(static_cast<std::size_t>(roi.width) * roi.height);
  out.roi_x = roi.x;
  out.roi_y = roi.y;
  out.roi_width = roi.width;
  out.roi_height = roi.height;
}

TableColorModel learn_table_color(const RgbdFrame& empty_table, const Mask& table_mask, double sigmas) {
  check_frame(empty_table);
  if (!table_mask.empty() && (table_mask.width != empty_table.width() || table_mask.height != empty_table.height()))
    throw InputError("learn_table_color: table_mask size differs from the frame");
  cv::Mat hsv;
  cv::cvtColor(detail::color_view(empty_table), hsv, cv::COLOR_RGB2HSV_FULL);
  double cs = 0, sn = 0, s1 = 0, s2 = 0, v1 = 0, v2 = 0;
  std::size_t n = 0;
  for (int v = 0; v < hsv.rows; ++v)
    for (int u = 0; u < hsv.cols; ++u) {
      if (!table_mask.empty() && !table_mask.at(u, v)) continue;
      const auto p = hsv.at<cv::Vec3b>(v, u);
      const double a = p[0] * 2.0 * M_PI / 256.0;
      cs += std::cos(a); sn += std::sin(a);
      s1 += p[1] / 255.0; s2 += (p[1] / 255.0) * (p[1] / 255.0);
      v1 += p[2] / 255.0; v2 += (p[2] / 255.0) * (p[2] / 255.0);
      ++n;
    }
  if (n == 0) throw InputError("learn_table_color: the table mask selects no pixel");
  const double dn = static_cast<double>(n);
  const double mean_hue = std::atan2(sn, cs);
  double hue_var = 0;
  for (int v = 0; v < hsv.rows; ++v)
    for (int u = 0; u < hsv.cols; ++u) {
      if (!table_mask.empty() && !table_mask.at(u, v)) continue;
      const double a = hsv.at<cv::Vec3b>(v, u)[0] * 2.0 * M_PI / 256.0;
      const double d = std::remainder(a - mean_hue, 2.0 * M_PI);
      hue_var += d * d;
    }
  const double hue_sd_deg = std::sqrt(hue_var / dn) * 180.0 / M_PI;
  const double s_mean = s1 / dn, v_mean = v1 / dn;
  const double s_sd = std::sqrt(std::max(0.0, s2 / dn - s_mean * s_mean));
  const double v_sd = std::sqrt(std::max(0.0, v2 / dn - v_mean * v_mean));
  TableColorModel m;
  m.enabled = true;
  const double hue_deg = std::fmod(mean_hue * 180.0 / M_PI + 360.0, 360.0);
  const double half = std::min(180.0, sigmas * hue_sd_deg + 2.0);  // 2 deg: hue quantisation of 8-bit HSV
  m.hue_min_deg = half >= 180.0 ? 0.0 : std::fmod(hue_deg - half + 360.0, 360.0);
  m.hue_max_deg = half >= 180.0 ? 360.0 : std::fmod(hue_deg + half, 360.0);
  constexpr double quantum = 2.0 / 255.0;  // 8-bit HSV rounding
  m.saturation_min = std::clamp(s_mean - sigmas * s_sd - quantum, 0.0, 1.0);
  m.saturation_max = std::clamp(s_mean + sigmas * s_sd + quantum, 0.0, 1.0);
  m.value_min = std::clamp(v_mean - sigmas * v_sd - quantum, 0.0, 1.0);
  m.value_max = std::clamp(v_mean + sigmas * v_sd + quantum, 0.0, 1.0);
  return m;
}

}  // namespace pilegrasp::perception
