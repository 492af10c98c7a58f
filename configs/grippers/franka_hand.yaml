# Franka Emika Hand with its standard fingers: a second two-finger gripper, to show that a
# new parallel gripper is added by writing one of these files. SI units. Stroke (80 mm) and
# continuous force (70 N) from the Franka Hand datasheet; the pad dimensions are those of
# the standard fingertips, rounded to the millimetre; the friction values assume rubber-like
# pads like the 2F-85's, as Franka gives none.
name: franka_hand
max_stroke: 0.080
min_stroke: 0.0
finger_width: 0.018
finger_thickness: 0.008
finger_depth: 0.020
max_grip_force: 70.0
friction_coefficient: 0.5
moment_friction_coefficient: 0.010
approach_clearance: 0.005
interference_distance: 0.013  # finger thickness + clearance
