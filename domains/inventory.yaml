# mogan_sym object inventory. Units: metres, kilograms, seconds.
# The paper's Table I gives (height, width, depth) in cm; here the same numbers are in metres.
# Widths of round objects are the diameter of the inscribed circle of their 12-sided polygon
# (the outer wall faces are flat box segments; with 10 segments their corners stand out by 5 %).

physics:
  timestep: 0.004166666666666667      # 1/240 s; 1/120 broke cup nesting here and was no faster
  solver_iterations: 20
  gravity: 9.81
  release_height: 0.15                # the magic gripper releases 15 cm above the compound's top
  placement_noise: 0.003              # std (m) of the seeded x/y release noise, clipped at 2 std;
                                      # perfectly centred drops balance forever
  settle_linear_speed: 0.005          # settled: every speed below 5 mm/s ...
  settle_angular_speed: 0.05          # ... and 0.05 rad/s ...
  settle_steps: 5                     # ... for 5 consecutive steps,
  settle_max_seconds: 2.0             # or at most 2 s of simulated time
  min_wall: 0.006                     # thinnest wall that held a dropped ball here
  min_base: 0.010                     # thinner cup bases let nested cups fall through at 240 Hz
  clearance: 0.001                    # least gap, each side, for a rod in a hole or a ball in a cup
  segments: 10                        # box segments per ring / cup wall (<= 15: 16 pieces per shape);
                                      # 12 was 25 % slower and gave the same outcomes
  lateral_friction: 0.6
  rolling_friction: 0.0               # only balls roll (their own value below); rolling and spinning
  spinning_friction: 0.0              # friction on every object cost 30 % of the step time here
  table_lateral_friction: 0.6

effects:
  collapse_drift: 0.20                # E3 = 1 when an object moves >= 20 cm in x-y ...
  collapse_tilt_deg: 60.0             # ... or tilts >= 60 degrees from its commanded orientation

camera:                               # top-down depth camera, 1 m above the table
  height: 1.0
  target: [0.37, 0.0]                 # looks straight down at this table point
  fov_deg: 60.0                       # vertical = horizontal field of view (square image)
  image_size: [480, 480]
  near: 0.05
  far: 2.0
  crop_window: 0.18                   # metric side of every object crop (fits the 14 cm pole)
  crop_size: 32

arm:                                  # the robot that executes plans by arm (world/ur10.py: the UR10's DH parameters)
  base: [0.30, -0.68, 0.15]           # beside the table's -y edge on a 15 cm pedestal, out of the camera's view
  base_yaw_deg: -90.0                 # joint 1 at 0 points across the table
  park: [0.0, -1.88, 1.68, -2.42, -1.5708, -1.7]   # folded over the base: 2 cm out of the top camera's view
  joint_speed: 2.0                    # rad/s (the UR10's limit on its big joints: 2.09)
  joint_accel: 8.0                    # rad/s^2 ...
  carry_accel: 4.0                    # ... and while holding (a cup held between two pads swings)
  gripper: {stroke: 0.17, force: 10.0, speed: 0.25, pad: [0.012, 0.006, 0.04], pad_friction: 1.0,
            pad_clearance: 0.003}     # pad half extents (m); pads stay 3 mm over the table
  approach: 0.06                      # m: straight down to the grasp from this far over the object
  clearance: 0.05                     # m: the held object's bottom clears everything in the way by this much
  retreat: 0.06                       # m: straight up after the release
  attach: false                       # true: a fixed constraint holds the object once the pads closed
  orientations: [up]                  # no regrasp: down only for the kinds that look the same upside-down
  grasps:                             # at: grasp height / object height; margin: opening each side (m);
                                      # symmetry_deg: pad lines turn by this; polygon: by the wall's segments
    cube: {at: 0.5, margin: 0.02, symmetry_deg: 90, flip_symmetric: true}
    ball: {at: 0.5, margin: 0.02, symmetry_deg: 0, flip_symmetric: true}
    ring: {at: 0.5, margin: 0.02, polygon: true, flip_symmetric: true}
    cup: {at: 0.65, margin: 0.02, polygon: true}   # pads up to the rim: lower, the tapered wall pivots between them
    pole: {at: 0.9, margin: 0.02, symmetry_deg: 90}  # on the rod near its top; the base is square

scene:
  table_size: [1.5, 1.0]              # table top at z = 0, centred at x = 0.35
  inventory_area: {x: [0.20, 0.88], y: [-0.34, 0.34]}   # objects wait here, away from the build site
  spawn_cell: 0.17                    # one object per grid cell of this side, jittered

slots:                                # x positions (m) relative to the build site at the origin
  linear:
    - {name: center, x: 0.0}
  nonlinear:                          # legs at the outer slots, a 10 cm object across them
    - {name: left, x: -0.06}
    - {name: center, x: 0.0}
    - {name: right, x: 0.06}

modes:
  linear: {set: linear, slots: linear, orientations: [up]}
  nonlinear: {set: bridge, slots: nonlinear, orientations: [up, down]}

objects:
  - {name: pole, kind: pole, height: 0.17, width: 0.14, depth: 0.14, count: 1, mass: 0.30,
     colour: [0.55, 0.35, 0.20, 1.0], rod_diameter: 0.025, base_height: 0.02}
  - {name: ball, kind: ball, height: 0.05, width: 0.05, depth: 0.05, count: 5, mass: 0.06,
     colour: [0.90, 0.15, 0.15, 1.0], rolling_friction: 0.002, spinning_friction: 0.002}
  - {name: cube, kind: cube, height: 0.10, width: 0.10, depth: 0.10, count: 1, mass: 0.25,
     colour: [0.20, 0.40, 0.90, 1.0]}
  - {name: ring_12, kind: ring, height: 0.03, width: 0.12, depth: 0.12, count: 1, mass: 0.06,
     colour: [0.95, 0.80, 0.10, 1.0], hole_diameter: 0.084}
  - {name: ring_10_5, kind: ring, height: 0.025, width: 0.105, depth: 0.105, count: 1, mass: 0.05,
     colour: [0.20, 0.75, 0.30, 1.0], hole_diameter: 0.069}
  - {name: ring_9_7, kind: ring, height: 0.024, width: 0.097, depth: 0.097, count: 1, mass: 0.045,
     colour: [0.95, 0.45, 0.70, 1.0], hole_diameter: 0.061}
  - {name: ring_9, kind: ring, height: 0.02, width: 0.09, depth: 0.09, count: 1, mass: 0.035,
     colour: [0.60, 0.30, 0.80, 1.0], hole_diameter: 0.054}
  - {name: ring_8, kind: ring, height: 0.015, width: 0.08, depth: 0.08, count: 1, mass: 0.025,
     colour: [0.10, 0.70, 0.80, 1.0], hole_diameter: 0.044}
  - {name: cup_10_5, kind: cup, height: 0.10, width: 0.105, depth: 0.105, count: 1, mass: 0.10,
     colour: [0.95, 0.55, 0.15, 1.0], wall: 0.006, base: 0.010, taper: 0.05}
  - {name: cup_7_5, kind: cup, height: 0.085, width: 0.075, depth: 0.075, count: 1, mass: 0.07,
     colour: [0.85, 0.30, 0.55, 1.0], wall: 0.006, base: 0.010, taper: 0.05}
  - {name: cup_6_5, kind: cup, height: 0.075, width: 0.065, depth: 0.065, count: 1, mass: 0.055,
     colour: [0.15, 0.45, 0.25, 1.0], wall: 0.006, base: 0.010, taper: 0.05}
  # the bridge set adds cubes in two more sizes (the nonlinear setup used cubes and cups)
  - {name: cube_6, kind: cube, height: 0.06, width: 0.06, depth: 0.06, count: 2, mass: 0.12,
     colour: [0.30, 0.55, 0.95, 1.0]}
  - {name: cube_8, kind: cube, height: 0.08, width: 0.08, depth: 0.08, count: 2, mass: 0.18,
     colour: [0.25, 0.30, 0.70, 1.0]}

sets:
  linear: [pole, ball, cube, ring_12, ring_10_5, ring_9_7, ring_9, ring_8, cup_10_5, cup_7_5, cup_6_5]
  bridge: [cube_6, cube_8, cube, cup_10_5, cup_7_5, cup_6_5]

# Procedural objects: per kind, the range [low, high] of each parameter the builder takes (a number: every
# member has it). The objects above are members of their kind's family; a drawn object is buildable beside
# every one of them and every other member (a ring's hole passes the widest family rod, a cup takes the widest
# family ball), fits a spawn cell and the 18 cm crop. Exploration can draw objects from here
# (scripts/collect.py --inventory-share), and a model's card records the ranges it was trained on.
families:
  pole: {height: [0.12, 0.20], width: [0.10, 0.14], rod_diameter: [0.020, 0.030], base_height: [0.015, 0.025],
         mass: [0.20, 0.40], colour: [0.55, 0.35, 0.20, 1.0]}
  ring: {height: [0.012, 0.035], width: [0.07, 0.13], hole_diameter: [0.040, 0.100], mass: [0.02, 0.08],
         colour: [0.95, 0.80, 0.10, 1.0]}
  cup: {height: [0.06, 0.12], width: [0.065, 0.12], wall: [0.006, 0.008], base: [0.010, 0.014],
        taper: [0.03, 0.07], mass: [0.04, 0.12], colour: [0.95, 0.55, 0.15, 1.0]}
  ball: {width: [0.03, 0.05], mass: [0.02, 0.08], rolling_friction: 0.002, spinning_friction: 0.002,
         colour: [0.90, 0.15, 0.15, 1.0]}
  cube: {height: [0.04, 0.15], width: [0.04, 0.12], mass: [0.05, 0.40],   # square footprints (depth = width)
         colour: [0.20, 0.40, 0.90, 1.0]}
