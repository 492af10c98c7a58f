#pragma once
// Small helpers shared by the segmenters (internal).
#include <pilegrasp_perception/perception.hpp>

#include <opencv2/core.hpp>

#include <map>
#include <numeric>
#include <vector>

namespace pilegrasp::perception::detail {

/// Bounding box of the non-zero pixels, grown by `margin` and clipped; empty if none.
cv::Rect nonzero_bounds(const cv::Mat& mask8, int margin);

/// Merges neighbouring segments whose common border is mostly not an edge (fewer than
/// `min_edge_fraction` of the border pixel pairs touch `edges`): splits the distance transform
/// made inside one uniform surface.
void merge_edgeless(cv::Mat& labels32, const cv::Mat& edges, double min_edge_fraction);

/// Merges segments smaller than `min_area` into the neighbour sharing the longest border
/// (4-neighbourhood), then renumbers labels 1..N. Isolated small segments are kept.
int merge_small_and_renumber(cv::Mat& labels32, int min_area);

}  // namespace pilegrasp::perception::detail
