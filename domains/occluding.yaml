# Task 4 (paper): as many objects as possible enclosing the top part of the compound.
task: occluding
description: As many objects as possible around the compound's top (rings over a pole).
mode: linear
objects: [pole, ring_10_5, ring_9, ring_8]
objective: {maximize: occluding}
