# Perception as in the paper (Sauvet et al. 2019, §4.1): an overhead camera, table removal by
# height (and optionally colour), watershed tuned towards slight over-segmentation.
#   pilegrasp segment --config configs/segment_paper.yaml --color X.png --depth Y.png --camera K.yaml --out DIR
pipeline:
  segmenter:
    plugin: table_watershed
    params:
      table: auto                  # camera_to_table from the camera file, else a RANSAC fit
      min_height: 0.008            # m above the table
      max_height: 0.4
      table_color: none            # 'hsv' + table_*_range to drop table-coloured pixels
      marker_distance_ratio: 0.6   # the over-segmentation knob (higher = more segments)
      color_edge_threshold: 40     # colour step between objects (0..255)
      depth_edge_threshold: 0.01   # m height step between objects
      merge_edgeless_fraction: 0.3 # undo splits with no edge under them (0 = keep, more ghosts)
      wall_slope_deg: 60
      footprint: projected_points
  change_detector:
    plugin: frame_difference
