"""scenes._transform.build_transform against mitsuba 3's own matrices and closed forms."""

import math

import numpy as np
import pytest

from scenes._transform import build_transform

DEG = math.pi / 180.0

# mitsuba 3's mi.cornell_box() to_world matrices, as printed by mitsuba itself (float32).
CORNELL = {
    "light": (
        [
            {"translate": [0, 0.99, 0.01]},
            {"rotate": {"axis": [1, 0, 0], "angle": 90 * DEG}},
            {"scale": [0.23, 0.19, 0.19]},
        ],
        [
            [0.23, 0, 0, 0],
            [0, -8.30516e-09, -0.19, 0.99],
            [0, 0.19, -8.30516e-09, 0.01],
            [0, 0, 0, 1],
        ],
    ),
    "floor": (
        [{"translate": [0, -1, 0]}, {"rotate": {"axis": [1, 0, 0], "angle": -90 * DEG}}],
        [[1, 0, 0, 0], [0, -4.37114e-08, 1, -1], [0, -1, -4.37114e-08, 0], [0, 0, 0, 1]],
    ),
    "green-wall": (
        [{"translate": [1, 0, 0]}, {"rotate": {"axis": [0, 1, 0], "angle": -90 * DEG}}],
        [[-4.37114e-08, 0, -1, 1], [0, 1, 0, 0], [1, 0, -4.37114e-08, 0], [0, 0, 0, 1]],
    ),
    "large-box": (
        [
            {"translate": [-0.33, -0.4, -0.28]},
            {"rotate": {"axis": [0, 1, 0], "angle": 18.25 * DEG}},
            {"scale": [0.3, 0.61, 0.3]},
        ],
        [
            [0.28491, 0, 0.0939491, -0.33],
            [0, 0.61, 0, -0.4],
            [-0.0939491, 0, 0.28491, -0.28],
            [0, 0, 0, 1],
        ],
    ),
    "small-box": (
        [
            {"translate": [0.335, -0.7, 0.38]},
            {"rotate": {"axis": [0, 1, 0], "angle": -17 * DEG}},
            {"scale": 0.3},
        ],
        [
            [0.286891, 0, -0.0877115, 0.335],
            [0, 0.3, 0, -0.7],
            [0.0877115, 0, 0.286891, 0.38],
            [0, 0, 0, 1],
        ],
    ),
}


@pytest.mark.parametrize("name", sorted(CORNELL))
def test_mitsuba_cornell_box_matrices(name):
    ops, expected = CORNELL[name]
    m = build_transform(ops)
    assert m.shape == (4, 4) and m.dtype == np.float64
    # mitsuba printed float32 values with 6 significant digits: 1e-6 absolute covers both
    np.testing.assert_allclose(m, np.array(expected), rtol=0, atol=1e-6)


def test_rotation_right_hand_rule_and_orthogonality():
    # +90 deg about +z maps x -> y and y -> -x (right-hand rule); axis length must not matter
    m = build_transform([{"rotate": {"axis": [0, 0, 5.0], "angle": math.pi / 2}}])
    np.testing.assert_allclose(m[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(m[:3, :3] @ [0, 1, 0], [-1, 0, 0], atol=1e-15)
    # a generic rotation is orthogonal with det 1 and keeps its axis fixed (rounding: 1e-15)
    axis = np.array([1.0, -2.0, 0.5])
    r = build_transform([{"rotate": {"axis": axis.tolist(), "angle": 0.7}}])[:3, :3]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
    assert abs(np.linalg.det(r) - 1.0) < 1e-15
    np.testing.assert_allclose(r @ axis, axis, atol=1e-15)
    # the rotation angle from the trace: 1 + 2 cos(a)
    assert abs(math.acos((np.trace(r) - 1) / 2) - 0.7) < 1e-14


def test_first_operation_is_outermost():
    # translate then scale: the point is scaled first, then translated: (1,1,1) -> (2*1+5, ...)
    m = build_transform([{"translate": [5, 0, 0]}, {"scale": 2}])
    np.testing.assert_array_equal(m @ [1, 1, 1, 1], [7, 2, 2, 1])
    m = build_transform([{"scale": 2}, {"translate": [5, 0, 0]}])
    np.testing.assert_array_equal(m @ [1, 1, 1, 1], [12, 2, 2, 1])
    assert np.array_equal(build_transform([]), np.eye(4))


def test_matrix_and_look_at():
    given = [[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 2, 3], [0, 0, 0, 1]]
    np.testing.assert_array_equal(build_transform([{"matrix": given}]), np.array(given, float))
    # mitsuba look_at: +z towards the target, +y in the plane of up, +x = up x dir ("left")
    m = build_transform([{"look_at": {"origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0]}}])
    expected = [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 5], [0, 0, 0, 1]]
    np.testing.assert_allclose(m, expected, atol=1e-15)
    m = build_transform([{"look_at": {"origin": [1, 2, 3], "target": [4, -2, 3], "up": [0, 0, 1]}}])
    np.testing.assert_allclose(m[:3, 2], [0.6, -0.8, 0], atol=1e-15)  # (3, -4, 0) / 5
    np.testing.assert_allclose(m[:3, :3].T @ m[:3, :3], np.eye(3), atol=1e-15)
    assert abs(np.linalg.det(m[:3, :3]) - 1.0) < 1e-15


@pytest.mark.parametrize(
    "ops, fragment",
    [
        ({"translate": [1, 2, 3]}, "expected a list of operations"),
        ([{"translate": [1, 2]}], "operation 0 ('translate'): expected the offset"),
        ([{"scale": 2}, {"shear": 1}], "operation 1: unknown key 'shear'"),
        ([{"translate": [0, 0, 0], "scale": 2}], "exactly one of the keys"),
        ([{"rotate": {"axis": [0, 1, 0], "angle": "90 deg"}}], "number in radians"),
        ([{"rotate": {"axis": [0, 1, 0]}}], "missing 'angle'"),
        ([{"rotate": {"axis": [0, 0, 0], "angle": 1.0}}], "axis must be non-zero"),
        ([{"scale": [1, 0, 1]}], "non-zero"),
        ([{"scale": True}], "scale factors"),
        ([{"matrix": [[1, 0, 0, 0]] * 3}], "4x4 matrix"),
        ([{"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]}], "last row"),
        ([{"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]]}], "singular"),
        ([{"look_at": {"origin": [0, 0, 0], "target": [0, 1, 0], "up": [0, 2, 0]}}], "parallel"),
        ([{"look_at": {"origin": [1, 1, 1], "target": [1, 1, 1], "up": [0, 1, 0]}}], "coincide"),
        ([{"translate": [float("nan"), 0, 0]}], "finite"),
    ],
)
def test_malformed_operations_raise_clear_errors(ops, fragment):
    with pytest.raises(ValueError) as info:
        build_transform(ops)
    assert fragment in str(info.value)
