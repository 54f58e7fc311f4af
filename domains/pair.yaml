# Task 6 (paper): a condition on two chosen objects -- keep the ball as far from the pole as
# the compound allows.
task: pair
description: Keep the ball as far from the pole as the compound allows.
mode: linear
objects: [pole, ring_12, cup_10_5, ball_1]
objective: {maximize: distance, between: [ball_1, pole]}
