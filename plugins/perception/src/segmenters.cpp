// The two complete segmenters: table removal + watershed, table removal + depth clusters.
#include <pilegrasp_perception/perception.hpp>

namespace pilegrasp::perception {

std::vector<DetectedObject> segment_table_watershed(const RgbdFrame& frame, const TableWatershedOptions& options,
                                                    Eigen::Matrix4d* camera_to_table_used) {
  // Scratch buffers reused between frames: no page faults or large allocations per call.
  thread_local TableView view;
  thread_local Mask mask;
  thread_local LabelImage labels;
  fill_table_view(frame, options.table, options.plane_fit, view);
  if (camera_to_table_used) *camera_to_table_used = view.camera_to_table;
  extract_object_mask(frame, view, options.extraction, mask);
  watershed_segments(frame, view, mask, options.watershed, labels);
  return objects_from_labels(frame, view, labels, options.footprint);
}

std::vector<DetectedObject> segment_depth_clusters(const RgbdFrame& frame, const DepthClusterOptions& options,
                                                   Eigen::Matrix4d* camera_to_table_used) {
  thread_local TableView view;  // scratch buffers reused between frames
  thread_local Mask mask;
  thread_local LabelImage labels;
  fill_table_view(frame, options.table, options.plane_fit, view);
  if (camera_to_table_used) *camera_to_table_used = view.camera_to_table;
  extract_object_mask(frame, view, options.extraction, mask);
  depth_clusters(frame, view, mask, options.clusters, labels);
  return objects_from_labels(frame, view, labels, options.footprint);
}

}  // namespace pilegrasp::perception
