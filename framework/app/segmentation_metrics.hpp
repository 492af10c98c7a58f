#pragma once
// Segmentation scores against ground-truth labels (used by `pilegrasp eval-segmentation`).
#include <cstdint>
#include <vector>

namespace pilegrasp::app {

struct SegmentationScores {
  int true_objects = 0;
  int predicted_objects = 0;
  int matched = 0;               ///< one-to-one pairs with IoU >= the threshold
  double precision = 0, recall = 0, f1 = 0;
  double mean_matched_iou = 0;
  int over_segmented = 0;        ///< true objects split over >= 2 predictions
  int under_segmented = 0;       ///< predictions covering >= 2 true objects
};

/// `predicted`: 0 = none, else an id. `truth_objects`: 0 = not an object, else an object id;
/// pixels where `ignore` is set are left out everywhere. A prediction "covers" a true object
/// (and a true object "holds" a prediction) when more than half of the smaller one's pixels
/// lie in their intersection; over/under-segmentation count those relations.
SegmentationScores score_segmentation(const std::vector<std::uint32_t>& predicted, const std::vector<std::uint32_t>& truth_objects,
                                      const std::vector<std::uint8_t>& ignore, double iou_threshold = 0.5);

/// OSD / mOSD PCD labels: 0 invalid (ignored), 1-9 table, 10 k + j part j of object k (k >= 2):
/// object = label / 10.
void osd_truth(const std::vector<std::uint32_t>& pcd_labels, std::vector<std::uint32_t>& objects, std::vector<std::uint8_t>& ignore);

/// IoU of the foregrounds (any non-zero label) of two label images.
double foreground_iou(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b);

}  // namespace pilegrasp::app
