// The two complete segmenters: table removal + watershed, table removal + depth clusters.
#include <pilegrasp_perception/perception.hpp>

namespace pilegrasp::perception {

std::vector<DetectedObject> segment_table_watershed(const RgbdFrame& frame, const TableWatershedOptions& options,
                                                    Eigen::Matrix4d* camera_to_table_used) {
  thread_local TableView view;  // scratch buffers reused between frames
  fill_table_view(frame, options.table, options.plane_fit, view);
  if (camera_to_table_used) *camera_to_table_used = view.camera_to_table;
  const Mask mask = extract_object_mask(frame, view, options.extraction);
  const LabelImage labels = watershed_segments(frame, view, mask, options.watershed);
  return objects_from_labels(frame, view, labels, options.footprint);
}

std::vector<DetectedObject> segment_depth_clusters(const RgbdFrame& frame, const DepthClusterOptions& options,
                                                   Eigen::Matrix4d* camera_to_table_used) {
  thread_local TableView view;  // scratch buffers reused between frames
  fill_table_view(frame, options.table, options.plane_fit, view);
  if (camera_to_table_used) *camera_to_table_used = view.camera_to_table;
  const Mask mask = extract_object_mask(frame, view, options.extraction);
  const LabelImage labels = depth_clusters(frame, view, mask, options.clusters);
  return objects_from_labels(frame, view, labels, options.footprint);
}

}  // namespace pilegrasp::perception
