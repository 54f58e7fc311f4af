# Task 5 (paper): a compound of a given height (here 25 cm, within 1 cm).
task: height
description: A tower 25 cm tall (+- 1 cm) from a cube, a cup, a ring and a ball.
mode: linear
objects: [cube, cup_10_5, ring_9, ball_1]
objective: {target: height, value: 0.25, tolerance: 0.01}
