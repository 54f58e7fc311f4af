# "Exactly 5 of these objects": use_all false and a bound on the number placed.
task: five
description: The tallest tower of exactly five of these six objects.
mode: linear
objects: [cube, cup_10_5, cup_7_5, ring_12, ball_1, ball_2]
use_all: false
objective: {maximize: height}
constraints:
  - {quantity: placed, min: 5, max: 5}
