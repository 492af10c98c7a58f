# The four robustness indices with the paper's parameters (Sauvet et al. 2019, §4.4):
# fbar = 200 N, mu_f = 0.6, E = +-10 N, +-0.25 N m in the world (table) frame.
# mu_n = 0.012 m, not the printed 0.12 m (spec §3.3; golden case G12 covers 0.12):
#   pilegrasp quality --config configs/quality_paper.yaml --grasps G.json \
#     --set quality.indices.robustness.params.moment_friction_coefficient=0.12
quality:
  indices:
    robustness:
      plugin: equilibrium_robustness
      params:
        max_grip_force: 200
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
        max_grip_force: 200
        friction_coefficient: 0.6
        moment_friction_coefficient: 0.012
        gravity: 9.81
    scaling:
      plugin: scaling_factor
      params:
        max_grip_force: 200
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
