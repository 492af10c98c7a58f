# The paper's real testbed (§3): UR5 + Robotiq 2F-85 + Kinect v1.
#   pilegrasp run --config configs/cell_ur5_2f85_kinect.yaml
#   pilegrasp run --dry-run --frames DIR --config configs/cell_ur5_2f85_kinect.yaml   (no arm connection)
# Set-up, calibration and first run: docs/hardware.md. Every deadline below is in seconds.
extends: plan_paper.yaml
pipeline:
  change_detector:
    plugin: frame_difference
devices:
  cell:
    plugin: ur5_cell
    params:
      table_to_base: [0.0, -0.55, 0.0, 0.0, 0.0, 0.0]   # m, rad: from the calibration (docs/hardware.md)
      bin_position: [0.40, 0.0, 0.25]                   # m, table frame: beside the 0.5 m workspace, inside the safety box
  camera:
    plugin: kinect
    params:
      device_index: 0
      depth_intrinsics: [580.0, 580.0, 319.5, 239.5]    # px; per-device values from the calibration
      color_intrinsics: [525.0, 525.0, 319.5, 239.5]    # px; frames are registered to this camera
      depth_to_color: [0.025, 0.0, 0.0, 0.0, 0.0, 0.0]  # m, rad
      min_depth: 0.5
      max_depth: 3.0
  arm:
    plugin: ur5
    params:
      host: 192.168.1.10
      dashboard_port: 29999
      rtde_port: 30004
      script_port: 30003
      rtde_frequency: 125          # CB3 maximum; e-Series allows 500
      register_offset: 24
      power_on_at_start: true
      connect_timeout: 2.0
      dashboard_timeout: 2.0
      rtde_silence_timeout: 0.5
      power_on_timeout: 30
      script_start_timeout: 5
      ready_timeout: 3
      move_timeout: 30
  gripper:
    plugin: robotiq_2f85
    params:
      device: /dev/ttyUSB0         # RS-485 USB adapter; 115200 8N1, slave 9
      slave: 9
      read_function: input         # FC04; 'holding' (FC03) for older firmware
      response_timeout: 0.5
      retries: 1
      activation_timeout: 6.0
      move_timeout: 4.0
      open_position: 3             # calibrated endpoints (docs/hardware.md)
      closed_position: 227
      stroke: 0.085
# Robot base frame. The box excludes the robot's own column and the table surface.
safety:
  workspace_min: [-0.60, -0.90, 0.005]
  workspace_max: [0.60, -0.20, 0.60]
  max_tool_speed: 0.5
  max_tool_acceleration: 1.5
  joint_min: [-6.2832, -3.1416, -3.1416, -6.2832, -6.2832, -6.2832]
  joint_max: [6.2832, 0.0, 3.1416, 6.2832, 6.2832, 6.2832]
loop:
  max_attempts: 40
  wait_for_objects_s: 2.0
  max_empty_frames: 3
  speed: 0.25
  acceleration: 1.0
