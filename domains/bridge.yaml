# The nonlinear task: legs of similar height at the left and right slots, an object resting
# across both, nothing collapsing, all six objects used. No objective: the plan the model finds
# least likely to collapse. The budget is counted in states, so every run on every machine gives
# the same plan: 8 states per oracle call, deepest and safest first, stopping at the first plan
# (predicted risk 0.25; a longer search, 64 states per call and 1,300 more after the first plan,
# finds one predicted at 0.21 that holds under fewer noise draws: 56 of 60 against this one's 59,
# python scripts/budget_curve.py domains/bridge.yaml --budgets 8:1,64:1300 --seeds 2000-2059).
# (A set the shipped MOGAN ensemble bridges under all five verification seeds 1000-1004: the
# third of random six-object sets drawn with seed "pick-main-bridge-2"; the first two fail. Over
# the evaluation's ten random sets it manages far fewer -- docs/results.md, "Bridges".)
task: bridge
description: A bridge over the centre slot from four cubes and two cups (3 slots x 2 orientations).
mode: nonlinear
objects: [cube_6_1, cube_6_2, cube_8_1, cube_8_2, cup_6_5, cup_7_5]
constraints:
  - {bridge: {legs: [left, right], top: center, tolerance: 0.01}}
budget: {width: 8, improve_expansions: 1}
