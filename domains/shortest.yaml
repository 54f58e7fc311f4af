# Task 2 (paper): the shortest compound -- rings pass over the pole instead of stacking.
task: shortest
description: The shortest compound of a pole and three rings.
mode: linear
objects: [pole, ring_12, ring_10_5, ring_9]
objective: {minimize: height}
