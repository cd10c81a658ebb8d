import itertools

import numpy as np
import pytest

from contactnet import Box, ValidationError


def brute_minimum_image(box: Box, d: np.ndarray) -> np.ndarray:
    """Shortest image by trying every shift of -2..2 box vectors along periodic axes."""
    h = box.matrix
    ranges = [range(-2, 3) if p else [0] for p in box.periodic]
    shifts = np.array([h @ np.array(k, float) for k in itertools.product(*ranges)])
    cand = d[:, None, :] + shifts[None, :, :]
    best = np.argmin(np.linalg.norm(cand, axis=2), axis=1)
    return cand[np.arange(len(d)), best]


@pytest.mark.parametrize(
    "lo, hi, periodic",
    [
        ([0, 0], [10, 4], [True, True]),
        ([0, 0], [10, 4], [True, False]),
        ([-3, 1, 2], [7, 6, 5], [True, False, True]),
        ([0, 0, 0], [3, 5, 7], [True, True, True]),
    ],
)
def test_minimum_image_matches_brute_force_orthogonal(lo, hi, periodic):
    box = Box(lo, hi, periodic)
    rng = np.random.default_rng(1)
    L = box.lengths
    d = rng.uniform(-1.5, 1.5, size=(500, box.dim)) * L
    got = box.minimum_image(d)
    want = brute_minimum_image(box, d)
    np.testing.assert_allclose(got, want, atol=1e-12)
    # non-periodic components untouched
    np.testing.assert_array_equal(got[:, ~box.periodic], d[:, ~box.periodic])


def test_minimum_image_triclinic_short_vectors():
    box = Box([0, 0, 0], [10, 8, 9], [True, True, True], tilt=[2.0, -1.5, 1.0])
    rng = np.random.default_rng(2)
    # separations up to a third of the smallest width: the shortest image is unique
    short = rng.uniform(-2.5, 2.5, size=(400, 3))
    shifts = rng.integers(-2, 3, size=(400, 3)).astype(float)
    d = short + shifts @ box.matrix.T
    np.testing.assert_allclose(box.minimum_image(d), short, atol=1e-9)
    np.testing.assert_allclose(box.minimum_image(d), brute_minimum_image(box, d), atol=1e-9)


def test_wrap_into_box_and_lengths():
    box = Box([0, -1], [4, 1], [True, False])
    x = np.array([[4.5, 3.0], [-0.25, -2.0]])
    np.testing.assert_allclose(box.wrap(x), [[0.5, 3.0], [3.75, -2.0]])
    assert box.dim == 2
    np.testing.assert_array_equal(box.lengths, [4, 2])
    assert box.volume == 8


def test_box_roundtrip_dict_and_errors():
    box = Box([0, 0, 0], [1, 2, 3], [True, False, True], tilt=[0.1, 0, 0.2])
    assert Box.from_dict(box.to_dict(), 3) == box
    with pytest.raises(ValidationError, match="2 or 3 entries"):
        Box([0], [1])
    with pytest.raises(ValidationError, match="hi > lo"):
        Box([0, 0], [1, 0])
    with pytest.raises(ValidationError, match="2 components"):
        Box([0, 0], [1, 1]).minimum_image(np.zeros((2, 3)))


def test_wrap_keeps_inside_positions_bit_for_bit():
    box = Box([0.1, -3.3], [7.7, 2.9], [True, True])
    rng = np.random.default_rng(5)
    inside = rng.uniform([0.1, -3.3], [7.7, 2.9], size=(200, 2))
    out = box.wrap(inside)
    assert np.array_equal(out, inside)
    moved = box.wrap(inside + [7.6, 0.0])
    np.testing.assert_allclose(moved, inside, atol=1e-12)
