// Segments -> DetectedObject: contours with holes, table-frame polygon, centroid, height, volume.
#include "cv_views.hpp"
#include "polygon.hpp"

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <vector>

namespace pilegrasp::perception {

namespace {

struct SegmentStats {
  int u0 = std::numeric_limits<int>::max(), v0 = std::numeric_limits<int>::max(), u1 = -1, v1 = -1;  // inclusive
  int pixels = 0;
  int valid = 0;
  int boundary = 0;  ///< pixels with a 4-neighbour of another label (or background)
  int shared = 0;    ///< of those, next to another segment
  int runs = 0;      ///< row runs of the segment
  int first = 0;     ///< start of the segment's runs in the run list
  [[nodiscard]] bool seen() const { return pixels > 0; }
  [[nodiscard]] cv::Rect box() const { return {u0, v0, u1 - u0 + 1, v1 - v0 + 1}; }
};

/// Pixels [u0, u1) of image row v, all of one segment.
struct Run {
  int v, u0, u1;
};

/// std::ceil / std::floor of a float cell coordinate as an int, without the libm call (the
/// build targets baseline x86-64, which has no rounding instruction); the coordinates here are
/// a few thousand cells at most, far inside the int range where this is exact.
int ceil_to_int(float x) {
  const int t = static_cast<int>(x);
  return t + (static_cast<float>(t) < x);
}
int floor_to_int(float x) {
  const int t = static_cast<int>(x);
  return t - (static_cast<float>(t) > x);
}

struct ContourSet {
  std::vector<cv::Point> outer;
  std::vector<std::vector<cv::Point>> holes;
};

/// Largest outer contour of a binary image and its holes of at least `min_hole_area` (in the
/// image's own squared units), via the two-level RETR_CCOMP hierarchy.
ContourSet largest_contour_with_holes(const cv::Mat& bin, double min_hole_area, int method) {
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(bin, contours, hierarchy, cv::RETR_CCOMP, method);
  ContourSet out;
  int best = -1;
  double best_area = -1;
  for (int i = 0; i < static_cast<int>(contours.size()); ++i) {
    if (hierarchy[i][3] >= 0) continue;  // a hole
    const double a = cv::contourArea(contours[i]);
    if (a > best_area || (a == best_area && contours[i].size() > contours[best].size())) { best = i; best_area = a; }
  }
  if (best < 0) return out;
  out.outer = contours[best];
  for (int c = hierarchy[best][2]; c >= 0; c = hierarchy[c][0])
    if (cv::contourArea(contours[c]) >= min_hole_area) out.holes.push_back(contours[c]);
  return out;
}

PixelContour to_pixel_contour(const std::vector<cv::Point>& c, cv::Point offset) {
  PixelContour out;
  out.reserve(c.size());
  for (const auto& p : c) out.emplace_back(p.x + offset.x, p.y + offset.y);
  return out;
}

void orient(Polygon2d& poly, bool counter_clockwise) {
  if ((detail::signed_area(poly) > 0) != counter_clockwise) std::reverse(poly.begin(), poly.end());
}

double quantile(std::vector<float>& values, double q) {
  if (values.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

std::vector<DetectedObject> objects_from_labels(const RgbdFrame& frame, const TableView& view,
                                                const LabelImage& labels, const FootprintOptions& options) {
  const int w = frame.width(), h = frame.height();
  std::vector<SegmentStats> stats(static_cast<std::size_t>(labels.count) + 1);
  // Only the rectangle that holds labels (the whole image when it is not known).
  const bool bounded = labels.bounds[2] >= 0 && labels.bounds[3] >= 0;
  const int u0 = bounded ? labels.bounds[0] : 0, v0 = bounded ? labels.bounds[1] : 0;
  const int u1 = bounded ? labels.bounds[0] + labels.bounds[2] : w, v1 = bounded ? labels.bounds[1] + labels.bounds[3] : h;
  // One pass over the labels, run by run (a run is a row's stretch of one segment): the
  // statistics are summed per run, and the runs, grouped by segment below, let the per-object
  // passes visit only their own pixels, not their (in a pile, overlapping) bounding boxes.
  struct Scratch {
    std::vector<std::pair<int, Run>> scan_runs;  // row-major, with their labels
    std::vector<Run> runs;                       // grouped by label, row-major within
  };
  thread_local Scratch scratch;  // reused between frames
  auto& scan_runs = scratch.scan_runs;  // one thread-local lookup, not one per access
  auto& runs = scratch.runs;
  scan_runs.clear();
  const float* zs = view.z.data();
  for (int v = v0; v < v1; ++v) {
    const std::int32_t* row = labels.data.data() + view.index(0, v);
    const float* zrow = zs + view.index(0, v);
    for (int u = u0; u < u1;) {
      const int l = row[u];
      if (l <= 0) { ++u; continue; }
      const int begin = u;
      int boundary = 0, shared = 0, valid = 0;
      for (; u < u1 && row[u] == l; ++u) {
        const int left = u > 0 ? row[u - 1] : 0, right = u + 1 < w ? row[u + 1] : 0;
        const int up = v > 0 ? row[u - w] : 0, down = v + 1 < h ? row[u + w] : 0;
        boundary += left != l || right != l || up != l || down != l;
        shared += (left != l && left > 0) || (right != l && right > 0) || (up != l && up > 0) || (down != l && down > 0);
        valid += std::isfinite(zrow[u]);
      }
      auto& st = stats[l];
      st.u0 = std::min(st.u0, begin); st.u1 = std::max(st.u1, u - 1);
      st.v0 = std::min(st.v0, v); st.v1 = std::max(st.v1, v);
      st.pixels += u - begin;
      st.boundary += boundary;
      st.shared += shared;
      st.valid += valid;
      ++st.runs;
      scan_runs.emplace_back(l, Run{v, begin, u});
    }
  }
  {
    int total = 0;
    for (auto& st : stats) { st.first = total; total += st.runs; st.runs = 0; }
    runs.resize(static_cast<std::size_t>(total));
    for (const auto& [l, run] : scan_runs) runs[static_cast<std::size_t>(stats[l].first + stats[l].runs++)] = run;
  }

  const Eigen::Matrix3d r = view.camera_to_table.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = view.camera_to_table.topRightCorner<3, 1>();
  const auto& k = frame.intrinsics;
  // One object per label, each from its own pixels only: the labels are done in parallel, each
  // into its own slot, and collected in label order.
  const auto object_of_label = [&](int l) -> std::optional<DetectedObject> {
    const SegmentStats& s = stats[l];
    if (!s.seen() || s.valid < 3) return std::nullopt;
    const cv::Rect box = s.box();
    const Run* own = runs.data() + s.first;
    // Image-space mask and contours (the paper's pixel contours; holes via the hierarchy).
    cv::Mat seg(box.height + 2, box.width + 2, CV_8UC1, cv::Scalar(0));
    std::vector<float> heights;
    heights.reserve(static_cast<std::size_t>(s.valid));
    double volume = 0, valid_area = 0;
    float min_x = std::numeric_limits<float>::max(), max_x = -min_x, min_y = min_x, max_y = -min_x;
    for (int q = 0; q < s.runs; ++q) {
      const Run& run = own[q];
      std::fill_n(seg.ptr<std::uint8_t>(run.v - box.y + 1) + (run.u0 - box.x + 1), run.u1 - run.u0, std::uint8_t{255});
      for (std::size_t i = view.index(run.u0, run.v), end = view.index(run.u1, run.v); i < end; ++i) {
        const float z = view.z[i];
        if (!std::isfinite(z)) continue;
        heights.push_back(z);
        volume += std::max(0.0f, z) * view.pixel_area[i];
        valid_area += view.pixel_area[i];
        min_x = std::min(min_x, view.x[i]); max_x = std::max(max_x, view.x[i]);
        min_y = std::min(min_y, view.y[i]); max_y = std::max(max_y, view.y[i]);
      }
    }
    const double top = quantile(heights, options.top_height_quantile);
    const double mean_pixel_area = valid_area / static_cast<double>(s.valid);
    const cv::Point offset(box.x - 1, box.y - 1);
    const ContourSet image = largest_contour_with_holes(seg, options.min_hole_area / mean_pixel_area, cv::CHAIN_APPROX_NONE);
    if (image.outer.size() < 3) return std::nullopt;

    Polygon2d outer;
    std::vector<Polygon2d> holes;
    if (options.mode == FootprintMode::ProjectedPoints) {
      // Top-view raster: each valid pixel is splatted with its own footprint at its (x, y).
      double cell = options.cell_size;
      const double pad = 2.0 * std::sqrt(mean_pixel_area) + (options.close_cells + 2) * cell;
      while ((max_x - min_x + 2 * pad) / cell > 4096 || (max_y - min_y + 2 * pad) / cell > 4096) cell *= 2;
      const double x0 = min_x - pad, y0 = min_y - pad;
      const int gw = static_cast<int>(std::ceil((max_x - min_x + 2 * pad) / cell)) + 1;
      const int gh = static_cast<int>(std::ceil((max_y - min_y + 2 * pad) / cell)) + 1;
      cv::Mat grid(gh, gw, CV_8UC1, cv::Scalar(0));
      const auto inv_cell = static_cast<float>(1.0 / cell);
      const auto fx0 = static_cast<float>(x0), fy0 = static_cast<float>(y0);
      for (int q = 0; q < s.runs; ++q) {
        const Run& run = own[q];
        for (std::size_t i = view.index(run.u0, run.v), end = view.index(run.u1, run.v); i < end; ++i) {
          if (!std::isfinite(view.z[i])) continue;
          const float half = 0.5f * std::sqrt(view.pixel_area[i]);
          // Cells whose centre lies inside the splat square.
          const int c0 = std::max(ceil_to_int((view.x[i] - half - fx0) * inv_cell - 0.5f), 0);
          const int c1 = std::min(floor_to_int((view.x[i] + half - fx0) * inv_cell - 0.5f), gw - 1);
          const int r0 = std::max(ceil_to_int((view.y[i] - half - fy0) * inv_cell - 0.5f), 0);
          const int r1 = std::min(floor_to_int((view.y[i] + half - fy0) * inv_cell - 0.5f), gh - 1);
          const int extra_c = c1 - c0, extra_r = r1 - r0;
          if (static_cast<unsigned>(extra_c) <= 1u && static_cast<unsigned>(extra_r) <= 1u && c0 + 1 < gw && r0 + 1 < gh) {
            // The usual case at the default pixel and cell sizes: one or two cells each way,
            // written without branches (a 2x2 block where absent cells get "| 0").
            std::uint8_t* g = grid.ptr<std::uint8_t>(r0) + c0;
            const auto more_c = static_cast<std::uint8_t>(-extra_c), more_r = static_cast<std::uint8_t>(-extra_r);
            g[0] = 255;
            g[1] |= more_c;
            g[grid.step] |= more_r;
            g[grid.step + 1] |= static_cast<std::uint8_t>(more_r & more_c);
            continue;
          }
          for (int rr = r0; rr <= r1; ++rr) {
            auto* g = grid.ptr<std::uint8_t>(rr);
            for (int cc = c0; cc <= c1; ++cc) g[cc] = 255;
          }
        }
      }
      if (options.close_cells > 0)
        cv::morphologyEx(grid, grid, cv::MORPH_CLOSE, detail::disc(options.close_cells));
      const ContourSet top_view = largest_contour_with_holes(grid, options.min_hole_area / (cell * cell), cv::CHAIN_APPROX_SIMPLE);
      if (top_view.outer.size() < 3) return std::nullopt;
      auto to_metres = [&](const std::vector<cv::Point>& c, bool is_hole) {
        std::vector<cv::Point> simple;
        cv::approxPolyDP(c, simple, options.polygon_tolerance / cell, true);
        if (simple.size() < 3) simple = c;
        Polygon2d poly;
        for (const auto& p : simple) poly.emplace_back(x0 + (p.x + 0.5) * cell, y0 + (p.y + 0.5) * cell);
        // The contour runs through the centres of the boundary cells: move it to their outer edge.
        return detail::offset_polygon(poly, 0.5 * cell, is_hole);
      };
      outer = to_metres(top_view.outer, false);
      for (const auto& hc : top_view.holes) holes.push_back(to_metres(hc, true));
    } else {
      // Lift the image contour at the object's top height: ray from the camera through the pixel
      // intersected with the horizontal plane z = top (never the pixel's own depth).
      auto lift = [&](const std::vector<cv::Point>& c, bool is_hole) {
        std::vector<cv::Point> simple;
        cv::approxPolyDP(c, simple, 0.5, true);
        if (simple.size() < 3) simple = c;
        std::vector<Eigen::Vector2d> px;
        for (const auto& p : simple) px.emplace_back(p.x + offset.x, p.y + offset.y);
        px = detail::offset_polygon(px, 0.5, is_hole);  // pixel centres -> pixel edges
        Polygon2d poly;
        for (const auto& p : px) {
          const Eigen::Vector3d ray((p.x() - k.cx) / k.fx, (p.y() - k.cy) / k.fy, 1.0);
          const Eigen::Vector3d dir = r * ray;
          if (std::abs(dir.z()) < 1e-9) continue;
          const double along = (top - t.z()) / dir.z();
          const Eigen::Vector3d q = t + along * dir;
          poly.emplace_back(q.x(), q.y());
        }
        return poly;
      };
      outer = lift(image.outer, false);
      for (const auto& hc : image.holes) holes.push_back(lift(hc, true));
    }
    if (outer.size() < 3) return std::nullopt;
    orient(outer, true);
    for (auto& hp : holes) orient(hp, false);
    double area = detail::signed_area(outer);
    Eigen::Vector2d moment = detail::signed_moment(outer);
    for (const auto& hp : holes) { area += detail::signed_area(hp); moment += detail::signed_moment(hp); }
    if (area < options.min_area) return std::nullopt;

    DetectedObject o;
    o.contour_px = to_pixel_contour(image.outer, offset);
    for (const auto& hc : image.holes) o.holes_px.push_back(to_pixel_contour(hc, offset));
    o.polygon_m = std::move(outer);
    o.holes_m = std::move(holes);
    const Eigen::Vector2d c = moment / area;
    o.centroid_m = Eigen::Vector3d(c.x(), c.y(), 0.5 * top);
    o.area_m2 = area;
    o.top_height_m = top;
    o.volume_m3 = volume;
    // Confidence: share of pixels with depth, lowered when the outline is mostly a watershed
    // line to other segments (where ghost objects from over-segmentation come from).
    const double valid_fraction = static_cast<double>(s.valid) / s.pixels;
    const double shared_fraction = s.boundary > 0 ? static_cast<double>(s.shared) / s.boundary : 0.0;
    o.confidence = std::clamp(valid_fraction * (1.0 - 0.5 * shared_fraction), 0.0, 1.0);
    // The mask is stored over the segment's bounding box only (the padded image without its pad).
    o.mask = detail::to_mask(seg(cv::Rect(1, 1, box.width, box.height)), w, h, box.tl());
    return o;
  };
  std::vector<std::optional<DetectedObject>> slots(static_cast<std::size_t>(labels.count));
  std::vector<std::exception_ptr> errors(slots.size());  // the first in label order is reported
  tbb::parallel_for(1, labels.count + 1, [&](int l) {
    try {
      slots[static_cast<std::size_t>(l - 1)] = object_of_label(l);
    } catch (...) {
      errors[static_cast<std::size_t>(l - 1)] = std::current_exception();
    }
  });
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  std::vector<DetectedObject> objects;
  for (auto& slot : slots)
    if (slot) objects.push_back(std::move(*slot));
  std::stable_sort(objects.begin(), objects.end(),
                   [](const DetectedObject& a, const DetectedObject& b) { return a.area_m2 > b.area_m2; });
  for (std::size_t i = 0; i < objects.size(); ++i) objects[i].id = static_cast<int>(i) + 1;
  return objects;
}

LabelImage labels_from_objects(const std::vector<DetectedObject>& objects, int width, int height) {
  LabelImage out;
  out.width = width;
  out.height = height;
  out.data.assign(static_cast<std::size_t>(width) * height, 0);
  int u0 = width, v0 = height, u1 = 0, v1 = 0;  // rectangle written, for `bounds`
  for (const auto& o : objects) {
    const Mask& m = o.mask;
    if (m.width != width || m.height != height || !m.consistent()) continue;
    for (int v = 0; v < m.roi_height; ++v) {
      const std::uint8_t* src = m.data.data() + static_cast<std::size_t>(v) * m.roi_width;
      std::int32_t* dst = out.data.data() + static_cast<std::size_t>(v + m.roi_y) * width + m.roi_x;
      for (int u = 0; u < m.roi_width; ++u)
        if (src[u]) dst[u] = o.id;
    }
    out.count = std::max(out.count, o.id);
    if (m.roi_width > 0 && m.roi_height > 0) {
      u0 = std::min(u0, m.roi_x); v0 = std::min(v0, m.roi_y);
      u1 = std::max(u1, m.roi_x + m.roi_width); v1 = std::max(v1, m.roi_y + m.roi_height);
    }
  }
  out.bounds = u1 > u0 ? std::array<int, 4>{u0, v0, u1 - u0, v1 - v0} : std::array<int, 4>{0, 0, 0, 0};
  return out;
}

}  // namespace pilegrasp::perception
