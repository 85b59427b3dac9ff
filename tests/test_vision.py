"""The localizer's eye: RGB image -> grey -> Canny edges -> 60 x 20 area averages in [0, 1]."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from actionwords.vision import IMAGE_HEIGHT, IMAGE_WIDTH, VisionConfig, edges, grey, retina_image, shrink


def square_image(height: int = 120, width: int = 240, value: int = 255) -> np.ndarray:
    """A grey square on black, rows 30..89 and columns 60..119."""
    rgb = np.zeros((height, width, 3), dtype=np.uint8)
    rgb[30:90, 60:120] = value
    return rgb


def test_grey_weighs_the_channels_as_opencv_does():
    rgb = np.zeros((1, 3, 3), dtype=np.uint8)
    rgb[0, 0, 0] = rgb[0, 1, 1] = rgb[0, 2, 2] = 255  # pure red, green, blue
    assert grey(rgb).tolist() == [[76, 150, 29]]  # 0.299, 0.587, 0.114 of 255
    as_floats = np.repeat(rgb.astype(float), 2, axis=1)[:, ::2]  # floats, and not contiguous: the same grey
    assert not as_floats.flags.c_contiguous
    assert grey(as_floats).dtype == np.uint8 and grey(as_floats).tolist() == [[76, 150, 29]]


def test_edges_outline_the_square_and_nothing_else():
    e = edges(square_image(), VisionConfig(blur=0))
    assert e.dtype == np.uint8 and set(np.unique(e).tolist()) == {0, 255}
    rows, cols = np.nonzero(e)
    assert rows.min() >= 28 and rows.max() <= 91 and cols.min() >= 58 and cols.max() <= 121
    assert not e[40:80, 70:110].any()  # the inside of the square is flat
    assert e[30:90, 60].any() and e[30, 60:120].any()  # the left and top sides are found


def test_blur_and_thresholds_are_the_configs():
    rgb = square_image(value=200)
    g = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    for blur in (0, 1):  # no blur
        assert np.array_equal(edges(rgb, VisionConfig(blur=blur)), cv2.Canny(g, 50.0, 150.0))
    for blur in (3, 5):
        want = cv2.Canny(cv2.GaussianBlur(g, (blur, blur), 0), 50.0, 150.0)
        assert np.array_equal(edges(rgb, VisionConfig(blur=blur)), want)
    assert not np.array_equal(edges(rgb, VisionConfig(blur=5)), edges(rgb, VisionConfig(blur=0)))
    faint = square_image(value=40)  # a step of 40 grey levels: an edge for thresholds below it, none above
    assert edges(faint, VisionConfig(canny_low=10, canny_high=30, blur=0)).any()
    assert not edges(faint, VisionConfig(canny_low=100, canny_high=300, blur=0)).any()
    assert np.array_equal(edges(faint, VisionConfig(canny_low=10, canny_high=30, blur=0)),
                          cv2.Canny(cv2.cvtColor(faint, cv2.COLOR_RGB2GRAY), 10, 30))


def test_shrink_is_an_area_average_scaled_by_its_peak():
    edge_map = np.zeros((40, 120), dtype=np.uint8)
    edge_map[:, :60] = 255  # the left half on
    edge_map[0:2, 60:62] = 255  # and one 2 x 2 cell of the right half
    plain = shrink(edge_map, "none")
    assert plain.shape == (IMAGE_HEIGHT, IMAGE_WIDTH) == (20, 60) and plain.dtype == np.float64
    assert np.all(plain[:, :30] == 1.0) and plain[0, 30] == 1.0 and plain[1:, 31:].max() == 0.0
    half = edge_map.copy()
    half[:, :60] = 0
    half[0:2, 60:62] = 0
    half[0, 60] = 255  # one pixel of a 2 x 2 cell: its average is a quarter
    assert shrink(half, "none")[0, 30] == 0.25 and shrink(half, "none").sum() == 0.25
    assert shrink(half, "max")[0, 30] == 1.0 and shrink(half, "max").sum() == 1.0  # divided by the peak
    assert shrink(half)[0, 30] == 1.0  # "max" by default
    empty = shrink(np.zeros((40, 120), dtype=np.uint8))
    assert empty.shape == (20, 60) and not empty.any() and not np.isnan(empty).any()


def test_retina_image_is_edges_then_shrink():
    rgb = square_image()
    for config in (VisionConfig(), VisionConfig(normalize="none", blur=0)):
        img = retina_image(rgb, config)
        assert np.array_equal(img, shrink(edges(rgb, config), config.normalize))
        assert img.shape == (20, 60) and img.min() >= 0.0 and img.max() <= 1.0
    assert retina_image(rgb).max() == 1.0
    assert retina_image(rgb, VisionConfig(normalize="none")).max() < 1.0


@pytest.mark.parametrize("values", [{}, {"canny_low": 0.0}, {"canny_low": 80.0, "canny_high": 80.0},
                                    {"blur": 0}, {"blur": 1}, {"blur": 7}, {"normalize": "none"}])
def test_vision_config_accepts_its_ranges_edges(values):
    VisionConfig(**values).validate()


@pytest.mark.parametrize("values,message", [
    ({"normalize": "peak"}, "vision.normalize must be 'max' or 'none'"),
    ({"canny_low": -1.0}, "vision.canny_low must be >= 0 and <= vision.canny_high"),
    ({"canny_low": 151.0}, "vision.canny_low must be >= 0 and <= vision.canny_high"),
    ({"blur": 2}, "vision.blur must be 0, 1 or an odd kernel size"),
    ({"blur": -1}, "vision.blur must be 0, 1 or an odd kernel size"),
])
def test_vision_config_refuses_word_for_word(values, message):
    with pytest.raises(ValueError) as err:
        VisionConfig(**values).validate()
    assert str(err.value) == message


def test_a_textured_image_shows_the_blur_and_the_low_threshold():
    rgb = np.random.default_rng(0).integers(0, 256, (60, 90, 3)).astype(np.uint8)
    g = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    for blur in (3, 5):  # the kernel's own sigma (0: from its size)
        want = cv2.Canny(cv2.GaussianBlur(g, (blur, blur), 0), 50.0, 150.0)
        assert np.array_equal(edges(rgb, VisionConfig(blur=blur)), want)
        assert not np.array_equal(want, cv2.Canny(cv2.GaussianBlur(g, (blur, blur), 1.0), 50.0, 150.0))
    assert not np.array_equal(edges(rgb), cv2.Canny(cv2.GaussianBlur(g, (3, 3), 0), 0.0, 150.0))


def test_shrink_averages_in_single_precision():
    # OpenCV's area resize of a float32 map (the localizer's inputs, bit for bit), not of a float64 one; they part
    # by about 1e-8 where the scale is not a whole number
    edge_map = (np.random.default_rng(0).random((47, 133)) < 0.1).astype(np.uint8) * 255
    single = cv2.resize(edge_map.astype(np.float32) / 255.0, (60, 20), interpolation=cv2.INTER_AREA)
    double = cv2.resize(edge_map / 255.0, (60, 20), interpolation=cv2.INTER_AREA)
    got = shrink(edge_map, "none")
    assert np.array_equal(got, single.astype(np.float64)) and not np.array_equal(got, double)
