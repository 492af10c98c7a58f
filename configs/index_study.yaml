# Index validity study (issue 9): which robustness index predicts the physical robustness of a
# grasp in the simulated cell?
#   pilegrasp index-study --config configs/index_study.yaml --grasps 500 --seed 1 --out DIR --jobs 2
# The perceived source runs the paper's pipeline (sim_paper.yaml: simulated Kinect ->
# table_watershed -> parallel_lines -> filters); the true source runs the same sampler on the
# cell's ground-truth footprint. The indices use the paper's parameters (quality_paper.yaml:
# mu = 0.6, mu_n = 0.012 m, wrench box +-10 N / +-0.25 N m in the table frame, so
# rho = 0.25 / 10 = 0.025 m is the torque length of the probe's directions) except the grip
# force: index and physics must describe the same grasp (index-study checks it), and the
# simulated pads squeeze 40 N (sim_paper.yaml's sim_2f85 force_limit). At the paper's 200 N
# MuJoCo's soft pad contacts squeeze light convex parts out: in a check on the first random
# object 0 of 8 grasps lifted at 200 N and 8 of 8 at 40 N.
extends: sim_paper.yaml
pipeline:
  change_detector: null
quality:
  indices:
    robustness:
      plugin: equilibrium_robustness
      params:
        max_grip_force: 40
        friction_coefficient: 0.6
        moment_friction_coefficient: 0.012
        wrench_box_center: weight
        wrench_box_half_widths: [10, 10, 10, 0.25, 0.25, 0.25]
        wrench_box_frame: world
        gravity: 9.81
        method: fast
    net_force:
      plugin: net_force
      params:
        max_grip_force: 40
        friction_coefficient: 0.6
        moment_friction_coefficient: 0.012
        gravity: 9.81
    scaling:
      plugin: scaling_factor
      params:
        max_grip_force: 40
        friction_coefficient: 0.6
        moment_friction_coefficient: 0.012
        wrench_box_center: weight
        wrench_box_half_widths: [10, 10, 10, 0.25, 0.25, 0.25]
        wrench_box_frame: world
        gravity: 9.81
        method: fast
    ferrari_canny:
      plugin: ferrari_canny
      params:
        friction_coefficient: 0.6
        moment_friction_coefficient: 0.012
        method: fast
study:
  objects: [paper11, random]
  grasps_per_object: 8
  primary_index: robustness
  random_directions: 6
  torque_length: 0.025      # m, rho of the wrench box above
  ramp_rate: 75             # N/s: past the limit a 0.1 kg object needs ~25 ms (1.9 N, 4 % of 2 mu F) to slip 2 mm
  max_magnitude: 200        # N, > 4 x the 48 N friction limit 2 mu F
  slip_distance: 0.002      # m, relative to the pads
  slip_angle: 0.035         # rad (2 deg: 2 mm at 6 cm from the pads' centre)
  grip_force: 40            # N per finger, = the indices' max_grip_force (0 = the gripper description's 200 N)
  lift_height: 0.10
  match_distance: 0.005
  match_yaw_deg: 6
  bootstrap: 1000
