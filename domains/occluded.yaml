# Task 3 (paper): as many objects as possible inserted inside another.
task: occluded
description: Hide as many objects as possible inside others (nesting cups, a ball in a cup).
mode: linear
objects: [cup_10_5, cup_7_5, cup_6_5, ball_1]
objective: {maximize: occluded}
