#include "segmentation_metrics.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <tuple>
#include <vector>
#include <stdexcept>

namespace pilegrasp::app {

SegmentationScores score_segmentation(const std::vector<std::uint32_t>& predicted, const std::vector<std::uint32_t>& truth,
                                      const std::vector<std::uint8_t>& ignore, double iou_threshold) {
  if (predicted.size() != truth.size() || (!ignore.empty() && ignore.size() != truth.size()))
    throw std::invalid_argument("score_segmentation: the label images differ in size");
  std::map<std::uint32_t, std::size_t> pred_area, true_area;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> inter;  // (pred, truth)
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!ignore.empty() && ignore[i]) continue;
    if (predicted[i]) ++pred_area[predicted[i]];
    if (truth[i]) ++true_area[truth[i]];
    if (predicted[i] && truth[i]) ++inter[{predicted[i], truth[i]}];
  }
  SegmentationScores s;
  s.true_objects = static_cast<int>(true_area.size());
  s.predicted_objects = static_cast<int>(pred_area.size());
  std::map<std::uint32_t, int> pieces_of_truth, objects_in_pred;
  std::vector<std::tuple<double, std::uint32_t, std::uint32_t>> candidates;  // (IoU, pred, truth)
  for (const auto& [key, n] : inter) {
    const double a = static_cast<double>(pred_area[key.first]), b = static_cast<double>(true_area[key.second]);
    const double iou = static_cast<double>(n) / (a + b - static_cast<double>(n));
    if (iou >= iou_threshold) candidates.emplace_back(iou, key.first, key.second);
    if (static_cast<double>(n) > 0.5 * a) ++pieces_of_truth[key.second];  // most of the prediction lies in this object
    if (static_cast<double>(n) > 0.5 * b) ++objects_in_pred[key.first];   // most of the object lies in this prediction
  }
  // One-to-one: pairs above 0.5 are unique on both sides, but two halves of an object can both
  // reach exactly 0.5 (and lower thresholds allow more): take the best pairs first, each side once.
  std::sort(candidates.begin(), candidates.end(), [](const auto& x, const auto& y) { return std::get<0>(x) > std::get<0>(y); });
  std::set<std::uint32_t> used_pred, used_truth;
  double iou_sum = 0;
  for (const auto& [iou, p, t] : candidates) {
    if (used_pred.count(p) || used_truth.count(t)) continue;
    used_pred.insert(p);
    used_truth.insert(t);
    ++s.matched;
    iou_sum += iou;
  }
  for (const auto& [t, k] : pieces_of_truth) s.over_segmented += k >= 2;
  for (const auto& [p, k] : objects_in_pred) s.under_segmented += k >= 2;
  s.precision = s.predicted_objects ? static_cast<double>(s.matched) / s.predicted_objects : (s.true_objects ? 0.0 : 1.0);
  s.recall = s.true_objects ? static_cast<double>(s.matched) / s.true_objects : 1.0;
  s.f1 = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0.0;
  s.mean_matched_iou = s.matched ? iou_sum / s.matched : 0.0;
  return s;
}

void osd_truth(const std::vector<std::uint32_t>& pcd_labels, std::vector<std::uint32_t>& objects, std::vector<std::uint8_t>& ignore) {
  objects.assign(pcd_labels.size(), 0);
  ignore.assign(pcd_labels.size(), 0);
  for (std::size_t i = 0; i < pcd_labels.size(); ++i) {
    const auto l = pcd_labels[i];
    if (l == 0) ignore[i] = 1;
    else if (l >= 20) objects[i] = l / 10;
  }
}

double foreground_iou(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("foreground_iou: the label images differ in size");
  std::size_t inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    inter += a[i] && b[i];
    uni += a[i] || b[i];
  }
  return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 1.0;
}

}  // namespace pilegrasp::app
