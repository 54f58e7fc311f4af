# A goal type from user code: the quantity `resting` is registered by the plugin beside this file.
task: resting
description: As many objects as possible resting directly on the one placed before them (a plugin's quantity).
mode: linear
plugins: [plugins/resting.py]
objects: [cube, ring_12, cup_10_5, ball_1]
objective: {maximize: resting}
