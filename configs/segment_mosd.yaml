# The mOSD Kinect scenes (../shared/data/rgbd/mosd): an angled camera over a real table, not the
# paper's overhead set-up. The PCD carries its own points (intrinsics are fitted to them) and no
# camera_to_table, so the table plane is fitted (RANSAC). Measured in docs/results.md:
# geometric clustering scores best here (object F1 0.65); the watershed needs wall merging off
# (walls are most of what an angled camera sees) and over-splits textured boxes.
#   pilegrasp segment --config configs/segment_mosd.yaml --pcd test44.pcd --out DIR
#   pilegrasp eval-segmentation --labels DIR/labels.png --truth test44.pcd
pipeline:
  segmenter:
    plugin: depth_clusters
    params:
      table: fit
      plane_inlier_distance: 0.01   # m
      min_height: 0.01              # m; Kinect noise at 1 m is a few mm
      cluster_tolerance: 0.01       # m between neighbouring pixels
      cluster_tolerance_per_metre: 0.005
      min_cluster_points: 150
# The watershed variant for comparison (F1 0.55 on the same scenes):
#   --set pipeline.segmenter.plugin=table_watershed is not enough (other keys); use
#   pipeline: {segmenter: {plugin: table_watershed, params: {table: fit, wall_slope_deg: 90, color_edge_threshold: 0}}}
