"""The unified-planning bridge: a spec as a UP ``Problem`` with the oracle as a simulated effect,
and our best-first search as the UP engine ``mogan-bfs``."""
