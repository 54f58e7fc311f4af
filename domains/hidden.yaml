# "The tallest tower that keeps ball_1 hidden": a quantity about a named object (of:) as a constraint.
task: hidden
description: The tallest tower that keeps ball_1 hidden from the top camera (rings do not hide; the camera sees through them).
mode: linear
objects: [pole, ring_12, cup_10_5, cup_6_5, ball_1]
objective: {maximize: height}
constraints:
  - {quantity: hidden, of: ball_1, min: 1}
