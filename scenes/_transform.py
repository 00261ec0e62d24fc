"""Affine transforms of scene content, built from the operations a scene file lists.

A ``to_world`` (param kind ``"transform"``) is a list of operations, each a one-key table::

    to_world = [{translate = [0, 0.99, 0.01]},
                {rotate = {axis = [1, 0, 0], angle = 1.5707963}},   # radians here
                {scale = [0.23, 0.19, 0.19]}]

The list composes like mitsuba 3's ``T.translate(a) @ T.rotate(b) @ T.scale(c)``: the first
operation is the outermost factor, so it is applied *last* to points. The result is the 4x4
``world_from_object`` matrix acting on homogeneous column vectors ``(x, y, z, 1)``.

Operations:

| key | value | matrix |
|---|---|---|
| ``translate`` | ``[x, y, z]`` | identity with the last column ``(x, y, z, 1)`` |
| ``rotate`` | ``{axis = [x, y, z], angle = a}`` (radians; "90 deg" converted) | Rodrigues, right-handed |
| ``scale`` | ``[sx, sy, sz]`` or ``s`` (non-zero) | ``diag(sx, sy, sz, 1)`` |
| ``matrix`` | ``[[4 floats] x 4]``, row-major, last row ``[0, 0, 0, 1]`` | itself |
| ``look_at`` | ``{origin = [..], target = [..], up = [..]}`` | +z from origin to target, +y up, +x = up x z |

``rotate`` is mitsuba's ``Transform4f.rotate`` (about the normalised axis), ``look_at`` its
``Transform4f.look_at`` (+x = up x z is the image's left).

The shapes need an invertible affine map, so a zero scale, a singular or projective matrix, and
non-finite numbers are errors (``ValueError`` naming the element, the key and what was expected).
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence

import numpy as np

_KEYS = ("translate", "rotate", "scale", "matrix", "look_at")


def _where(index: int, key: str) -> str:
    return f"transform operation {index} ({key!r})"


def _is_number(x) -> bool:
    # bool is an int subclass; True as a coordinate is a typo, not a number
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def _number(value, index: int, key: str, what: str) -> float:
    if not _is_number(value):
        raise ValueError(f"{_where(index, key)}: expected {what} as a number, found {value!r}")
    x = float(value)
    if not np.isfinite(x):
        raise ValueError(f"{_where(index, key)}: expected a finite {what}, found {value!r}")
    return x


def _vec3(value, index: int, key: str, what: str) -> np.ndarray:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ValueError(
            f"{_where(index, key)}: expected {what} as a list of 3 numbers, found {value!r}"
        )
    items = list(value)
    if len(items) != 3 or not all(_is_number(v) for v in items):
        raise ValueError(
            f"{_where(index, key)}: expected {what} as a list of 3 numbers, found {value!r}"
        )
    v = np.array(items, dtype=np.float64)
    if not np.all(np.isfinite(v)):
        raise ValueError(
            f"{_where(index, key)}: expected finite numbers for {what}, found {value!r}"
        )
    return v


def _table(value, index: int, key: str, required: tuple[str, ...]) -> Mapping:
    if not isinstance(value, Mapping):
        raise ValueError(
            f"{_where(index, key)}: expected a table with keys "
            f"{', '.join(required)}, found {value!r}"
        )
    missing = [k for k in required if k not in value]
    unknown = [k for k in value if k not in required]
    if missing or unknown:
        parts = []
        if missing:
            parts.append(f"missing {', '.join(map(repr, missing))}")
        if unknown:
            parts.append(f"unknown {', '.join(map(repr, unknown))}")
        raise ValueError(
            f"{_where(index, key)}: expected a table with keys "
            f"{', '.join(required)} ({'; '.join(parts)}), found {dict(value)!r}"
        )
    return value


def translate(offset) -> np.ndarray:
    """4x4 translation by ``offset`` (3,)."""
    m = np.eye(4)
    m[:3, 3] = offset
    return m


def rotate(axis, angle: float) -> np.ndarray:
    """4x4 rotation by ``angle`` radians about ``axis`` (right-hand rule).

    Rodrigues' formula R = cos(a) I + sin(a) [k]_x + (1 - cos(a)) k k^T with k = axis / |axis|
    (the matrix of mitsuba 3's ``Transform4f.rotate``; Rodrigues, J. Math. Pures Appl. 5, 1840).
    """
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    cos_a, sin_a = np.cos(angle), np.sin(angle)
    k_cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    m = np.eye(4)
    m[:3, :3] = cos_a * np.eye(3) + sin_a * k_cross + (1.0 - cos_a) * np.outer(k, k)
    return m


def scale(factors) -> np.ndarray:
    """4x4 scale ``diag(sx, sy, sz, 1)``."""
    return np.diag([*np.broadcast_to(np.asarray(factors, dtype=np.float64), (3,)), 1.0])


def look_at(origin, target, up) -> np.ndarray:
    """4x4 camera-style frame at ``origin`` whose +z points at ``target`` (mitsuba's look_at).

    Columns: left = normalize(up x dir), new_up = dir x left, dir = normalize(target - origin),
    origin. Raises ``ValueError`` if origin == target or up is parallel to the view direction.
    """
    origin = np.asarray(origin, dtype=np.float64)
    view = np.asarray(target, dtype=np.float64) - origin
    view_norm = np.linalg.norm(view)
    if not view_norm > 0.0:
        raise ValueError("look_at: origin and target coincide")
    direction = view / view_norm
    left = np.cross(np.asarray(up, dtype=np.float64), direction)
    left_norm = np.linalg.norm(left)
    # relative test: |up x dir| = |up| sin(angle); refuse angles below ~1e-12 rad
    if not left_norm > 1e-12 * np.linalg.norm(up):
        raise ValueError("look_at: up is zero or parallel to the view direction target - origin")
    left = left / left_norm
    new_up = np.cross(direction, left)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = left, new_up, direction, origin
    return m


def _op_matrix(op, index: int) -> np.ndarray:
    if not isinstance(op, Mapping) or len(op) != 1:
        raise ValueError(
            f"transform operation {index}: expected a table with exactly one of the "
            f"keys {', '.join(_KEYS)}, found {op!r}"
        )
    ((key, value),) = op.items()
    if key not in _KEYS:
        raise ValueError(
            f"transform operation {index}: unknown key {key!r}; expected one of {', '.join(_KEYS)}"
        )
    if key == "translate":
        return translate(_vec3(value, index, key, "the offset [x, y, z]"))
    if key == "rotate":
        table = _table(value, index, key, ("axis", "angle"))
        axis = _vec3(table["axis"], index, key, "axis")
        if not np.linalg.norm(axis) > 0.0:
            raise ValueError(
                f"{_where(index, key)}: the rotation axis must be non-zero, found {table['axis']!r}"
            )
        if isinstance(table["angle"], str):
            raise ValueError(
                f"{_where(index, key)}: expected the angle as a number in radians "
                f"(units are converted by the scene loader), found {table['angle']!r}"
            )
        return rotate(axis, _number(table["angle"], index, key, "angle in radians"))
    if key == "scale":
        if _is_number(value):
            factors = np.full(3, _number(value, index, key, "scale factor"))
        else:
            factors = _vec3(value, index, key, "the scale factors [sx, sy, sz] (or one number)")
        if np.any(factors == 0.0):
            raise ValueError(
                f"{_where(index, key)}: scale factors must be non-zero (a shape "
                f"needs an invertible transform), found {value!r}"
            )
        return scale(factors)
    if key == "matrix":
        shape_msg = "a 4x4 matrix as a list of 4 rows of 4 numbers"
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(
            value, (Sequence, np.ndarray)
        ):
            raise ValueError(f"{_where(index, key)}: expected {shape_msg}, found {value!r}")
        rows = list(value)
        if len(rows) != 4 or not all(
            isinstance(r, (Sequence, np.ndarray))
            and not isinstance(r, (str, bytes))
            and len(r) == 4
            and all(_is_number(x) for x in r)
            for r in rows
        ):
            raise ValueError(f"{_where(index, key)}: expected {shape_msg}, found {value!r}")
        m = np.array([[float(x) for x in r] for r in rows], dtype=np.float64)
        if not np.all(np.isfinite(m)):
            raise ValueError(f"{_where(index, key)}: expected finite numbers, found {value!r}")
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise ValueError(
                f"{_where(index, key)}: expected an affine matrix whose last row is "
                f"[0, 0, 0, 1], found last row {rows[3]!r}"
            )
        return m
    table = _table(value, index, key, ("origin", "target", "up"))
    points = [_vec3(table[k], index, key, k) for k in ("origin", "target", "up")]
    try:
        return look_at(*points)
    except ValueError as err:
        raise ValueError(f"{_where(index, key)}: {err}") from None


def build_transform(ops) -> np.ndarray:
    """The 4x4 float64 ``world_from_object`` matrix of a list of transform operations.

    **Arguments:** ``ops``, a list (or tuple) of one-key tables as described in the module
    docstring; the first is outermost (applied last to points); angles in radians. An empty
    list is the identity.

    **Returns:** a numpy (4, 4) float64 array acting on homogeneous column vectors.

    **Raises:** ``ValueError`` naming the operation's index and key and what was expected.
    """
    if isinstance(ops, (str, bytes, Mapping)) or not isinstance(ops, (Sequence, np.ndarray)):
        raise ValueError(
            f"transform: expected a list of operations such as "
            f"[{{translate = [x, y, z]}}, {{scale = s}}], found {ops!r}"
        )
    world_from_object = np.eye(4)
    for index, op in enumerate(ops):
        world_from_object = world_from_object @ _op_matrix(op, index)
    linear = world_from_object[:3, :3]
    # relative determinant: a volume ratio below ~1e-14 of the column lengths' product is singular
    column_lengths = np.prod(np.linalg.norm(linear, axis=0))
    if not (
        np.all(np.isfinite(world_from_object))
        and abs(np.linalg.det(linear)) > 1e-14 * column_lengths
    ):
        raise ValueError(
            "transform: the composed matrix is singular or not finite; shapes need an "
            "invertible affine transform"
        )
    return world_from_object
