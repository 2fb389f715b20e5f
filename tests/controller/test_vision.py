"""docs/model.md §3: frame → 1089 PN rates in [0, 1]; distinct views → distinct KC codes."""

import cv2
import numpy as np
import pytest

from controller.mushroom_body import MushroomBody
from controller.settings import AgentSettings
from controller.vision import Vision
from tests.controller.images import structured_image


SQUARED = AgentSettings(pn_mapping="squared")  # docs/model-choices.md: the mapping of the mbcx profile


@pytest.fixture(scope="module")
def setup():
    return Vision(SQUARED), MushroomBody(SQUARED)


@pytest.mark.parametrize("shape", [(64, 64, 3), (32, 32, 3), (96, 128, 3), (64, 64), (1, 1, 3)])
def test_output_shape_range_and_sizes(setup, shape):
    vision, _ = setup
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, shape, dtype=np.uint8)
    x = vision(img)
    assert x.shape == (1089,) and x.dtype == np.float32
    assert x.min() >= 0.0 and x.max() <= 1.0


def test_pipeline_by_hand():
    # a vertical step edge: grey → DoG → energy → area resize → / max
    img = np.zeros((66, 66), np.uint8)
    img[:, 33:] = 200
    g = img.astype(np.float32) / 255.0
    d = (cv2.GaussianBlur(g, (0, 0), 1.0, borderType=cv2.BORDER_REFLECT)
         - cv2.GaussianBlur(g, (0, 0), 2.0, borderType=cv2.BORDER_REFLECT))
    e = cv2.resize(d * d, (33, 33), interpolation=cv2.INTER_AREA)
    expected = (e / e.max()).reshape(-1)
    got = Vision(SQUARED)(img)
    assert np.allclose(got, expected, atol=1e-5)
    grid = got.reshape(33, 33)
    assert grid[:, 16:18].max() == pytest.approx(1.0, abs=1e-5)  # edge at column 16.5
    assert got.max() == 1.0
    assert grid[:, :10].max() < 1e-3 and grid[:, 24:].max() < 1e-3  # flat regions ~ 0


def test_rgb_and_mono_agree_on_grey_frames(setup):
    vision, _ = setup
    rng = np.random.default_rng(1)
    mono = rng.integers(0, 256, (64, 64), dtype=np.uint8)
    x_mono = vision(mono).copy()
    x_rgb = vision(np.repeat(mono[..., None], 3, axis=2)).copy()
    assert np.allclose(x_mono, x_rgb, atol=1e-5)


def test_flat_frame_is_all_zero(setup):
    vision, _ = setup
    assert not vision(np.full((64, 64, 3), 128, np.uint8)).any()


def test_contrast_normalisation_removes_gain(setup):
    vision, _ = setup
    rng = np.random.default_rng(2)
    img = structured_image(rng) // 2
    assert np.allclose(vision(img).copy(), vision(img * 2).copy(), atol=1e-5)


def test_returns_a_view_into_one_buffer(setup):
    vision, _ = setup
    rng = np.random.default_rng(3)
    a = vision(structured_image(rng))
    b = vision(structured_image(rng))
    assert np.shares_memory(a, b)


def test_rejects_wrong_images(setup):
    vision, _ = setup
    with pytest.raises(ValueError,
                       match=r"image: expected uint8 \(H, W, 3\) or \(H, W\), got float32"):
        vision(np.zeros((64, 64, 3), np.float32))
    with pytest.raises(ValueError, match="got uint8 \\(64, 64, 4\\)"):
        vision(np.zeros((64, 64, 4), np.uint8))


def test_distinct_views_give_distinct_codes_same_view_same_code(setup):
    vision, mb = setup
    rng = np.random.default_rng(4)
    imgs = [structured_image(rng) for _ in range(12)]
    out = np.empty(mb.k, np.int32)
    codes = [set(mb.code(vision(im), out).tolist()) for im in imgs]
    for i in range(len(imgs)):
        assert set(mb.code(vision(imgs[i].copy()), out).tolist()) == codes[i]
        for j in range(i + 1, len(imgs)):
            overlap = len(codes[i] & codes[j]) / mb.k
            assert overlap < 0.3, (i, j, overlap)
    mean_overlap = np.mean([len(codes[i] & codes[j]) / mb.k
                            for i in range(12) for j in range(i + 1, 12)])
    assert mean_overlap < 0.1


def test_textured_frames_are_distinct_too(setup):
    vision, mb = setup
    rng = np.random.default_rng(6)
    out = np.empty(mb.k, np.int32)
    codes = [set(mb.code(vision(rng.integers(0, 256, (64, 64, 3), dtype=np.uint8)), out).tolist())
             for _ in range(6)]
    overlaps = [len(codes[i] & codes[j]) / mb.k for i in range(6) for j in range(i + 1, 6)]
    assert max(overlaps) < 0.3
