# The mOSD Kinect scenes (../shared/data/rgbd/mosd): an angled camera over a real table, not the
# paper's overhead set-up. The PCD carries its own points (intrinsics are fitted to them) and no
# camera_to_table, so the table plane is fitted (RANSAC). Measured in docs/results.md:
# geometric clustering with concave-crease edges scores best here (object F1 0.97 on 5 scenes);
# without the creases objects in contact (stacked boxes, a box on a tin) merge (F1 0.65).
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
      # Where two objects touch, their surfaces meet in a concave crease (about 90 deg for a box
      # standing on another); the corners of one box are convex and never split. F1 stays at
      # 0.92-0.97 for crease angles 30-60 deg and normal supports 6-12 mm on these scenes.
      crease_angle_deg: 40          # deg
      normal_radius: 0.008          # m; 4 px at 1 m (Kinect, f = 525 px), above the depth noise
# The watershed variant for comparison (F1 0.55 on the same scenes):
#   --set pipeline.segmenter.plugin=table_watershed is not enough (other keys); use
#   pipeline: {segmenter: {plugin: table_watershed, params: {table: fit, wall_slope_deg: 90, color_edge_threshold: 0}}}
