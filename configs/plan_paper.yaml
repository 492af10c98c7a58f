# The paper's pipeline for one frame (Sauvet et al. 2019, Fig. 2 inner steps):
#   pilegrasp plan --config configs/plan_paper.yaml --color X.png --depth Y.png --camera K.yaml --out DIR
# Segmentation: table removal + watershed (§4.1). Hypotheses: parallel lines over the top-view
# contour (§4.2). Filters: the 85 mm stroke, fingers landing on neighbours, arm reach (§4.3).
# Ranking: interference matrix and global score (§4.3, Fig. 4), then the equilibrium
# robustness index (§4.4) with the wrench box expressed in the grasp frame.
pipeline:
  segmenter:
    plugin: table_watershed
  sampler:
    plugin: parallel_lines
    params:
      line_spacing: 0.005      # m (the paper gives no value)
      angle_step_deg: 10       # directions 0, 10, ..., 170 deg
      grasp_depth: 0.02        # m below the object's top
      min_finger_clearance: 0.005
      object_density: 500      # kg/m^3
  filters:
    - plugin: stroke
    - plugin: finger_collision
    - plugin: reachability
  ranker:
    plugin: interference
    params:
      max_clearance_score: 0.1 # m
  index:
    plugin: equilibrium_robustness
    params:
      wrench_box_frame: grasp
gripper: grippers/robotiq_2f85.yaml
