# Robotiq 2F-85 with its standard silicone fingertip pads (the paper's gripper).
# SI units. Stroke and force from Robotiq's 2F-85 datasheet; friction values are the paper's
# (Fig. 8: mu = 0.6; the moment coefficient is the framework default, see docs).
name: robotiq_2f85
max_stroke: 0.085            # m, fully open (the paper's 85 mm stroke filter)
min_stroke: 0.0              # m, closes fully
finger_width: 0.022          # m, pad extent across the closing direction
finger_thickness: 0.010      # m, pad extent along the closing direction
finger_depth: 0.038          # m, pad length along the approach
max_grip_force: 200.0        # N per finger (paper Fig. 8; datasheet 20-235 N)
friction_coefficient: 0.6    # pad Coulomb friction (paper Fig. 8)
moment_friction_coefficient: 0.012  # m, soft-finger torsional friction per newton
approach_clearance: 0.005    # m, pads are placed this far outside their contacts
opening_margin: 0.005        # m per side, the fingers open this much wider (contour error)
interference_distance: 0.015 # m, the paper's "gripper width": finger thickness + clearance
