"""A film of a scene: colour frames from a fixed camera beside the table, every few simulation steps
(the report's animation of the arm building the compound).

The camera is the report's, not the robot's: it films whatever happens, sealed scene or not, and
nothing on the execution path reads it. Rendering does not step or change the simulation.
"""

from __future__ import annotations

import numpy as np

from mogan_sym.world.client import BulletClient, pybullet

EYE = (-0.55, 0.95, 0.80)  # m: beyond the table's +y edge, across from the arm, above the table ...
TARGET = (0.20, -0.20, 0.15)  # ... looking at the build site, the waiting objects and the arm's base


class Film:
    """Frames of ``client`` (``size`` pixels, from ``EYE`` towards ``TARGET``) every ``every`` steps."""

    def __init__(self, client: BulletClient, every: int = 48, size: tuple[int, int] = (320, 240),
                 fov_deg: float = 45.0) -> None:
        self.client, self.every, self.size = client, every, size
        w, h = size
        self._view = client.computeViewMatrix(EYE, TARGET, (0.0, 0.0, 1.0))
        self._proj = client.computeProjectionMatrixFOV(fov_deg, w / h, 0.05, 5.0)
        self.frames: list[np.ndarray] = []
        self._steps = 0

    def tick(self) -> None:
        """One simulation step went by: a frame every ``every`` of them."""
        self._steps += 1
        if self._steps % self.every == 0:
            self.shoot()

    def shoot(self) -> None:
        w, h = self.size
        _, _, rgb, _, _ = self.client.getCameraImage(w, h, self._view, self._proj, renderer=pybullet.ER_TINY_RENDERER,
                                                     lightDirection=(-0.4, -1.0, 1.0))
        self.frames.append(np.reshape(np.asarray(rgb, dtype=np.uint8), (h, w, 4))[..., :3].copy())
