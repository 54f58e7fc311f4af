"""The PyBullet side of mogan_sym: objects, the scene, the place action (the drop, or the UR10 arm)
and its effects.

This package is the only one that imports pybullet.
"""

from mogan_sym.world.pick_place import ArmRecord, PickPlace
from mogan_sym.world.scene import Placement, Scene, SealedError, Snapshot

__all__ = ["ArmRecord", "PickPlace", "Placement", "Scene", "SealedError", "Snapshot"]
