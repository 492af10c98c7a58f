#pragma once
// Small helpers shared by the segmenters (internal).
#include <pilegrasp_perception/perception.hpp>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <unordered_map>
#include <utility>
#include <vector>

namespace pilegrasp::perception::detail {

/// Counters per label pair (a, b), for the segment-merging passes: a dense slot table for the
/// usual few hundred labels (a std::map lookup per border pixel cost more than the watershed),
/// a hash map beyond. `sorted()` visits the pairs in (a, b) order, as a std::map would, so
/// merge decisions do not depend on the pixel visiting order.
template <class V>
class PairTable {
 public:
  explicit PairTable(int labels) : n_(labels), dense_(labels <= kDenseMax) {
    if (dense_) slot_.assign(static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_), -1);
  }
  V& operator[](std::pair<int, int> key) {
    std::int32_t* slot = nullptr;
    if (dense_) slot = &slot_[static_cast<std::size_t>(key.first) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(key.second)];
    else slot = &sparse_.try_emplace(static_cast<std::int64_t>(key.first) * n_ + key.second, -1).first->second;
    if (*slot < 0) {
      *slot = static_cast<std::int32_t>(entries_.size());
      entries_.emplace_back(key, V{});
    }
    return entries_[static_cast<std::size_t>(*slot)].second;
  }
  /// All pairs in (a, b) order; no more insertions after this.
  const std::vector<std::pair<std::pair<int, int>, V>>& sorted() {
    std::sort(entries_.begin(), entries_.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    slot_.clear();
    sparse_.clear();
    return entries_;
  }

 private:
  static constexpr int kDenseMax = 256;  // 256 KB of slots
  int n_;
  bool dense_;
  std::vector<std::int32_t> slot_;
  std::unordered_map<std::int64_t, std::int32_t> sparse_;
  std::vector<std::pair<std::pair<int, int>, V>> entries_;
};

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
