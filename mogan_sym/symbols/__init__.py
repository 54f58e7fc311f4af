"""Symbols learned from the model: effect and object categories, a real PDDL domain, bilevel planning."""
