# The main job: the paper's pipeline (configs/plan_paper.yaml) on the simulated work cell.
#   pilegrasp run --config configs/sim_paper.yaml [--seed N] [--objects paper11|random:N|DIR] [--out DIR]
# The planner sees only the simulated Kinect's noisy frames; the cell's ground truth is used
# for the attempt outcomes in run.json only.
extends: plan_paper.yaml
pipeline:
  change_detector:
    plugin: frame_difference
devices:
  cell:
    plugin: sim_mujoco
    params:
      objects: paper11
  camera:
    plugin: sim_kinect
  arm:
    plugin: sim_ur5
  gripper:
    plugin: sim_2f85
# Robot base frame (the sim cell puts the UR5 base beside the table).
safety:
  workspace_min: [-1.0, -1.0, -0.1]
  workspace_max: [1.0, 1.0, 1.0]
  max_tool_speed: 1.0
  max_tool_acceleration: 3.0
loop:
  max_attempts: 40
  wait_for_objects_s: 1.0
  max_empty_frames: 2
  speed: 0.5
  acceleration: 2.0
