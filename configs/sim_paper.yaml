# The main job: the paper's pipeline (configs/plan_paper.yaml) on the simulated work cell.
#   pilegrasp run --config configs/sim_paper.yaml [--seed N] [--objects paper11|random:N|DIR] [--out DIR]
# The planner sees only the simulated Kinect's noisy frames; the cell's ground truth is used
# for the attempt outcomes in run.json only.
extends: plan_paper.yaml
pipeline:
  # Segmentation: the geometric segmenter (depth clusters cut at concave creases, where objects
  # touch or stack) instead of the paper's colour watershed. The simulated objects are painted
  # in several colours, as real ones are, and the watershed cuts them into pieces: on 12 seeded
  # piles it gave 11 ghost attempts and 64 failed grasps against 1 and 11 (docs/results.md).
  # The paper's segmentation is the bench variant `paper_watershed`.
  segmenter:
    plugin: depth_clusters
    params:
      crease_angle_deg: 40
  # Coarse-to-fine: when the segments leave no feasible grasp (an egg tray split into tray and
  # eggs, each piece's fingers landing on the next), plan once more on the connected regions of
  # the foreground (the paper's Fig. 3 without watershed).
  fallback_segmenter:
    plugin: table_watershed
    params:
      watershed: false
  change_detector:
    plugin: frame_difference
  # 3 cm below the top (plan_paper.yaml: 2 cm): the pads then close at or below the equator of
  # any round object up to 6 cm across lying on the table (a 54 mm bottle on its side: 2 cm put
  # the pads above its axis and it was squeezed out upwards).
  sampler:
    plugin: parallel_lines
    params:
      line_spacing: 0.005
      angle_step_deg: 10
      grasp_depth: 0.03
      min_finger_clearance: 0.005
      object_density: 500
  # The paper's three filters, with two physical checks the flat 22 mm pads need on a real
  # (simulated) object: a pad must not land on the grasped object's own bulge (off-centre chords
  # across a disc or a ring's outer wall: the pads came down on the tape roll every time), and
  # its push must stay inside the contact's friction cone (diagonal chords of a long object).
  # The cheap checks first (a hypothesis keeps the reason of the first filter that drops it),
  # then the pad collisions and the inverse kinematics. field_of_view: a pad must descend where
  # the camera has looked (objects cut by the image border failed every grasp, docs/results.md).
  filters:
    - plugin: stroke
    - plugin: friction_cone
    - plugin: field_of_view
    - plugin: finger_collision
      params:
        include_own_object: true
    - plugin: reachability
devices:
  cell:
    plugin: sim_mujoco
    params:
      objects: paper11
      # Tool pose convention (planner.hpp): the commanded TCP is the pad tips, so the planner's
      # grasp height is where the finger bottoms go.
      tcp_above_tips: 0
      # The descent onto a grasp is force guarded: it stops at first contact (a few newtons
      # along the approach, as a UR5 moveL with a tool-force stop) and the grasp closes there;
      # the 150 N protective stop is left for real collisions.
      contact_stop_force: 10
  camera:
    plugin: sim_kinect
  arm:
    plugin: sim_ur5
  gripper:
    plugin: sim_2f85
    params:
      # The index still assumes the paper's 200 N (fbar); the simulated pads squeeze at most
      # 40 N, where the physics tests validate the pinch (slip at 2 mu F = m g within 2 %):
      # MuJoCo's soft contacts let 200 N pads pass through light parts. 2 x 0.6 x 40 N = 48 N
      # of friction holds every paper11 object (<= 0.1 kg) with a margin of 50.
      force_limit: 40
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
