# The main job with the MuJoCo Menagerie Robotiq 2F-85 in place of the primitive two-pad hand:
#   pilegrasp run --config configs/sim_paper_menagerie.yaml [--seed N] [--objects SPEC] [--out DIR]
# The model (BSD-2, third-party) is read at run time from the shared data folder, never copied
# into the repository: <shared data>/meshes/robotiq_2f85/robotiq_2f85/2f85.xml by default (the
# PILEGRASP_SHARED_DATA_DIR the build was configured with); set
# devices.gripper.params.menagerie_path to use another copy. Everything else is sim_paper.yaml:
# the gripper description (grippers/robotiq_2f85.yaml) still sets the stroke limits, the
# squeeze cap and the pad friction; the linkage and pad geometry are the model's.
extends: sim_paper.yaml
devices:
  gripper:
    plugin: sim_2f85
    params:
      model: menagerie
      force_limit: 40
