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
inline cv::Mat mask_view(const Mask& m) {
  return cv::Mat(m.height, m.width, CV_8UC1, const_cast<std::uint8_t*>(m.data.data()));
}
inline cv::Mat label_view(const LabelImage& l) {
  return cv::Mat(l.height, l.width, CV_32SC1, const_cast<std::int32_t*>(l.data.data()));
}
inline Mask to_mask(const cv::Mat& m8) {
  Mask m;
  m.width = m8.cols;
  m.height = m8.rows;
  m.data.assign(static_cast<std::size_t>(m8.total()), 0);
  cv::Mat dst = mask_view(m);
  m8.copyTo(dst);
  return m;
}
inline cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

}  // namespace pilegrasp::perception::detail
