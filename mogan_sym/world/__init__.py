"""The PyBullet side of mogan_sym: objects, the scene, the place action and its effects.

This package is the only one that imports pybullet.
"""

from mogan_sym.world.scene import Placement, Scene, Snapshot

__all__ = ["Placement", "Scene", "Snapshot"]
