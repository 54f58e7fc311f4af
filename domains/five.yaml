# "Exactly 5 of these objects": use_all false and a bound on the number placed.
task: five
description: The tallest tower of exactly five of these seven objects.
mode: linear
objects: [pole, ring_12, ring_9, cube, cup_10_5, cup_6_5, ball_1]
use_all: false
objective: {maximize: height}
constraints:
  - {quantity: placed, min: 5, max: 5}
