"""Offscreen rendering of the table world (the eye camera and the viewpoints for videos).

``project`` maps world points into a named camera's image, so that a video can
write labels where the objects stand.
"""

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


def project(model: mujoco.MjModel, data: mujoco.MjData, camera: str, points, width: int,
            height: int) -> np.ndarray:
    """Pixel coordinates (column, row) of world points in the image of ``camera`` at ``width`` x ``height``.

    ``points``: (N, 3) or (3,).  A point behind the camera gets NaN.  ``data`` must hold the camera's
    current pose (after ``mj_forward`` or a step).
    """
    cam = model.camera(camera)
    pos = data.cam_xpos[cam.id]
    axes = data.cam_xmat[cam.id].reshape(3, 3)  # columns: the camera's x (right), y (up), z (backwards)
    p = np.atleast_2d(np.asarray(points, dtype=float))
    c = (p - pos) @ axes
    depth = -c[:, 2]
    f = 0.5 * height / np.tan(np.radians(float(model.cam_fovy[cam.id])) / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = 0.5 * width + f * c[:, 0] / depth
        v = 0.5 * height - f * c[:, 1] / depth
    uv = np.stack([u, v], axis=1)
    uv[depth <= 0] = np.nan
    return uv if np.ndim(points) > 1 else uv[0]
