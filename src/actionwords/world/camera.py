"""Offscreen rendering of the table world (the eye camera and the viewpoints for videos)."""

from __future__ import annotations

import mujoco
import numpy as np

#: rendered size of the eye image; 3:1 like the 60 x 20 retina it is shrunk to
EYE_WIDTH, EYE_HEIGHT = 360, 120


class Camera:
    """A reusable offscreen renderer for one model."""

    def __init__(self, model: mujoco.MjModel, width: int = EYE_WIDTH, height: int = EYE_HEIGHT):
        self.renderer = mujoco.Renderer(model, height=height, width=width)

    def render(self, data: mujoco.MjData, camera: str = "eye") -> np.ndarray:
        """RGB uint8 image (height, width, 3) from the named camera."""
        self.renderer.update_scene(data, camera=camera)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()
