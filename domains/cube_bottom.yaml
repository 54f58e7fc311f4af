# "The cube at the bottom, as close to 30 cm as possible": a position constraint and a closest objective.
task: cube_bottom
description: A tower with the cube at the bottom, as close to 30 cm tall as possible.
mode: linear
objects: [cube, cup_10_5, ring_12, cup_6_5, ball_1]
objective: {closest: height, value: 0.30}
constraints:
  - {first: cube}
