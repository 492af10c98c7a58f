#pragma once
// Zero-copy OpenCV views of the plain framework buffers (internal to the library).
#include <pilegrasp/types.hpp>
#include <pilegrasp_perception/perception.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace pilegrasp::perception::detail {

inline cv::Mat color_view(const RgbdFrame& f) {
  return cv::Mat(f.height(), f.width(), CV_8UC3, const_cast<std::uint8_t*>(f.color.data()));
}
inline cv::Mat depth_view(const RgbdFrame& f) {
  return cv::Mat(f.height(), f.width(), CV_32FC1, const_cast<float*>(f.depth.data()));
}
/// The stored rectangle of a mask (its pixels outside are 0), zero-copy.
inline cv::Mat mask_view(const Mask& m) {
  return cv::Mat(m.roi_height, m.roi_width, CV_8UC1, const_cast<std::uint8_t*>(m.data.data()));
}
/// Where a mask's stored rectangle lies in the frame.
inline cv::Rect mask_rect(const Mask& m) { return {m.roi_x, m.roi_y, m.roi_width, m.roi_height}; }
/// The pixels of `m` over the frame rectangle `r` into `out` (0 outside the stored rectangle).
inline void mask_crop(const Mask& m, const cv::Rect& r, cv::Mat& out) {
  out.create(r.size(), CV_8UC1);
  const cv::Rect inside = r & mask_rect(m);
  if (inside != r) out.setTo(0);
  if (inside.empty()) return;
  mask_view(m)(inside - cv::Point(m.roi_x, m.roi_y)).copyTo(out(inside - r.tl()));
}
inline cv::Mat label_view(const LabelImage& l) {
  return cv::Mat(l.height, l.width, CV_32SC1, const_cast<std::int32_t*>(l.data.data()));
}
/// A frame_width x frame_height mask storing `m8` at `offset`.
inline Mask to_mask(const cv::Mat& m8, int frame_width, int frame_height, cv::Point offset = {0, 0}) {
  Mask m = Mask::region(frame_width, frame_height, offset.x, offset.y, m8.cols, m8.rows);
  cv::Mat dst = mask_view(m);
  m8.copyTo(dst);
  return m;
}
/// Makes `l` a width x height image of zeros. A reused image of the same size only clears the
/// rectangle its last use wrote (`bounds`): no frame-sized memset per frame.
inline void reset_labels(LabelImage& l, int width, int height) {
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  l.count = 0;
  if (l.width == width && l.height == height && l.data.size() == n && l.bounds[2] >= 0 && l.bounds[3] >= 0) {
    for (int v = l.bounds[1]; v < l.bounds[1] + l.bounds[3]; ++v)
      std::fill_n(l.data.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(v) * width + l.bounds[0]),
                  l.bounds[2], 0);
  } else {
    l.data.assign(n, 0);
  }
  l.width = width;
  l.height = height;
  l.bounds = {0, 0, 0, 0};  // nothing written yet
}
inline cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

}  // namespace pilegrasp::perception::detail
