"""Vision: the eye camera's RGB image -> edge map -> 60 x 20 grey values in [0, 1].

A pure function of the image.  The steps follow the paper: the
OpenCV edge filter extracts the objects' outlines ("hence providing the shape
information"), then the bitmap is zoomed out to 60 x 20 and rescaled to [0, 1].

    grey  = cvtColor(rgb, RGB2GRAY)
    edges = Canny(GaussianBlur(grey, 3x3), low, high)           in {0, 255}
    small = resize(edges / 255, (60, 20), INTER_AREA)           area average
    image = small / max(small)          normalize="max" (default)   in [0, 1]
          = small                       normalize="none"            in [0, 1]

The paper says only "rescaled to the interval [0, 1]"; both readings are here.
Over seeds 0-9 the localizer's test accuracy is 0.918 with "max" and 0.921
with "none" (``python benchmarks/localizer_seeds.py --config configs/localizer_unstretched.toml``).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

IMAGE_WIDTH = 60
IMAGE_HEIGHT = 20


@dataclass(frozen=True)
class VisionConfig:
    canny_low: float = 50.0
    canny_high: float = 150.0
    blur: int = 3  # Gaussian kernel size before Canny; 0 or 1 = none
    normalize: str = "max"  # "max": divide the 60x20 image by its largest value; "none": edges/255 as averaged

    def validate(self) -> None:
        if self.normalize not in ("max", "none"):
            raise ValueError("vision.normalize must be 'max' or 'none'")
        if not 0 <= self.canny_low <= self.canny_high:
            raise ValueError("vision.canny_low must be >= 0 and <= vision.canny_high")
        if self.blur < 0 or (self.blur > 1 and self.blur % 2 == 0):
            raise ValueError("vision.blur must be 0, 1 or an odd kernel size")


def grey(rgb: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)


def edges(rgb: np.ndarray, config: VisionConfig = VisionConfig()) -> np.ndarray:
    """Canny edge map (uint8, 0 or 255) of an RGB image."""
    g = grey(rgb)
    if config.blur > 1:
        g = cv2.GaussianBlur(g, (config.blur, config.blur), 0)
    return cv2.Canny(g, config.canny_low, config.canny_high)


def shrink(edge_map: np.ndarray, normalize: str = "max") -> np.ndarray:
    """Area-average an edge map down to 20 x 60 in [0, 1] (and divide by its maximum, by default)."""
    small = cv2.resize(edge_map.astype(np.float32) / 255.0, (IMAGE_WIDTH, IMAGE_HEIGHT), interpolation=cv2.INTER_AREA)
    peak = float(small.max())
    if normalize == "max" and peak > 0:
        small = small / peak
    return small.astype(np.float64)


def retina_image(rgb: np.ndarray, config: VisionConfig = VisionConfig()) -> np.ndarray:
    """RGB (H, W, 3) uint8 -> (20, 60) float64 edge image in [0, 1]."""
    return shrink(edges(rgb, config), config.normalize)
