"""Oracles: where the planner's protocol meets a learned model (``learned``) or the simulator (``sim``)."""
