# Task 1 (paper): build the tallest compound from all five objects.
task: tallest
description: The tallest tower of a pole, a ring, two cups and a ball (balls roll off flat tops).
mode: linear
objects: [pole, ring_12, cup_10_5, cup_6_5, ball_1]
objective: {maximize: height}
