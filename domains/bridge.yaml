# The nonlinear task: legs of similar height at the left and right slots, an object resting
# across both, nothing collapsing, all six objects used. Any such plan will do (no objective).
# (A set the shipped MOGAN bridges under all five verification seeds 1000-1004, the first of
# random six-object sets drawn with seed "pick-main-bridge" that it does; over the evaluation's
# ten random sets it manages 4 -- see README, "Results".)
task: bridge
description: A bridge over the centre slot from four cubes and two cups (3 slots x 2 orientations).
mode: nonlinear
objects: [cube, cube_6_1, cube_8_1, cube_8_2, cup_10_5, cup_7_5]
constraints:
  - {bridge: {legs: [left, right], top: center, tolerance: 0.01}}
