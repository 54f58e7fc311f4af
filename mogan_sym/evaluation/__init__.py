"""The evaluation side, on the floor under ``scripts/evaluate.py``: prediction error on the fixed
test sets, the plan-success protocol (its runs and reports), and the speed benchmarks."""
