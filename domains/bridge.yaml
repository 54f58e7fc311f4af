# The nonlinear task: legs of similar height at the left and right slots, an object resting
# across both, nothing collapsing. Any such plan will do (no objective).
task: bridge
description: A bridge over the centre slot from six cubes and cups (3 slots x 2 orientations).
mode: nonlinear
objects: [cube_6_1, cube_6_2, cube_8_1, cube_8_2, cube, cup_7_5]
constraints:
  - {bridge: {legs: [left, right], top: center, tolerance: 0.01}}
