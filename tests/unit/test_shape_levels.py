"""The shapes' level-set interface, what a numerically integrated (curved) ray needs to stop on
them: ``level``, ``level_where``, ``distance_bound``, ``surface_at`` and ``bounding_sphere``,
and the refusing defaults of :class:`geodesic.rendering._base.AbstractShape`.

Every shape is placed with a rotation, a non-uniform scale and a translation (the sphere and
the plane by their own parameters), plus a sheared box. Hits come from ``intersect`` with
random rays, so the level functions are checked against the ray tracer's own geometry.

Speed: everything a test looks at for one shape is computed by one compiled program
(:func:`_probe`, both ``flip_normals`` inside it), once per shape class (the two boxes share
it); compiling one program per method, batch shape and flip took most of a minute.

Tolerances, relative to the shape's size R (its bounding radius, ~1):
* 1e-9 for level, distance_bound, normal and uv at a hit: the hit point is o + t d with a
  rounded t and goes through a matrix inverse, errors of some 1e-15; 1e-9 is what the
  interface promises (and far below the 1e-6 R steps of the sign-change check).
* 1e-14 absolute where a value has a closed form (signed distances of points placed at a
  known distance, R ~ 1): tens of ulps.
* The distance bound is compared with the distance to the nearest of a dense set of surface
  samples, which can only be larger than the true distance, so ``bound <= sampled distance``
  holds without slack for a correct bound (1e-12 R allows the rounding of the two distances).
"""

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial import cKDTree

from geodesic.rendering._base import AbstractShape
from scenes._transform import build_transform
from scenes.shapes import Box, Disk, Plane, Rectangle, Sphere
from scenes.shapes._affine import as_matrix, min_singular_value

# rotation + non-uniform scale + translation: a cuboid with half-sizes 0.5, 1.5, 0.8 along
# the columns of its linear part
GENERIC = build_transform(
    [
        {"translate": [0.1, 0.2, -0.3]},
        {"rotate": {"axis": [1, 2, 3], "angle": 0.6}},
        {"scale": [0.5, 1.5, 0.8]},
    ]
)
# the same with a shear between the rotation and the scale: a box with oblique faces
SHEARED = build_transform(
    [
        {"translate": [-0.2, 0.1, 0.4]},
        {"rotate": {"axis": [-1, 0.5, 2], "angle": 1.1}},
        {"matrix": [[1, 0.6, 0, 0], [0, 1, -0.4, 0], [0, 0, 1, 0], [0, 0, 0, 1]]},
        {"scale": [0.7, 0.4, 1.2]},
    ]
)
SHAPES = {
    "sphere": Sphere(center=(0.3, -0.2, 0.5), radius=0.7),
    "rectangle": Rectangle(to_world=GENERIC),
    "box": Box(to_world=GENERIC),
    "sheared_box": Box(to_world=SHEARED),
    "disk": Disk(inner_radius=0.4, to_world=GENERIC),
    "plane": Plane(point=(0.0, -1.0, 0.2), normal=(0.3, 2.0, -0.1)),
}
BOUNDED = ("sphere", "rectangle", "box", "sheared_box", "disk")
CLOSED = ("sphere", "box", "sheared_box")
# the smallest ratio distance_bound / distance the bounds promise for these placements: the
# sphere's and the rectangle's are exact (1), the in-plane singular values of GENERIC are 0.5
# and 1.5 (disk: 1/3), a cuboid's corner gives 1/sqrt(3), the sheared box's sharpest edge
# less; 0.9 of each for the sample spacing
MIN_RATIO = {
    "sphere": 0.9,
    "rectangle": 0.9,
    "box": 0.9 / math.sqrt(3.0),
    "sheared_box": 0.2,
    "disk": 0.9 / 3.0,
}

N = 512  # rays and query points per set
SAMPLES = 40000  # surface samples for the reference distance: spacing ~0.5% of the size
STEP = 1e-6  # either side of a hit along the ray, in units of R (see the module docstring)


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _interface(shape, x):
    at = shape.surface_at(x)
    return dict(
        level=shape.level(x),
        where=shape.level_where(x),
        bound=shape.distance_bound(x),
        t=at.t,
        normal=at.normal,
        uv=at.uv,
    )


@jax.jit
def _probe(shape, inputs):
    """Surface samples; then for both ``flip_normals`` the hits of rays aimed at jittered
    samples (from near the centre for the rows marked ``inside``), and the level interface
    at the hits, ``STEP`` R before and after them, the rays' origins, and the query points:
    random and special ``points``, points ``near`` the surface, points ``above`` the samples
    along their normals. All point sets go through one evaluation (one copy of each method
    in the program), as a batch of two axes; ``points`` also one by one under ``vmap``."""
    center, radius = shape.bounding_sphere()
    size = jnp.where(jnp.isfinite(radius), radius, 1.0)
    samples, normals, _ = shape.sample_area(inputs["u"])
    n = inputs["jitter"].shape[0]
    targets = samples[:n] + size * inputs["jitter"]
    origins = jnp.where(
        inputs["inside"][:, None],
        jnp.broadcast_to(center, targets.shape) + size * inputs["offset"],
        targets + size * inputs["offset"],
    )
    directions = targets - origins
    directions = directions / jnp.linalg.norm(directions, axis=-1, keepdims=True)
    # random points in the cube of side 3 R about the centre, then the special points
    points = jnp.broadcast_to(center, inputs["cube"].shape) + size * inputs["cube"]
    points = jnp.concatenate([points, inputs["special"]])
    near = samples[: inputs["near"].shape[0]] + size * inputs["near"]
    by_flip = []
    for flip in (False, True):
        s = dataclasses.replace(shape, flip_normals=flip)
        hit = s.intersect(origins, directions, 0.0)
        t = jnp.where(jnp.isfinite(hit.t), hit.t, 0.0)
        sets = dict(
            at_hit=origins + t[:, None] * directions,
            before=origins + (t - STEP * size)[:, None] * directions,
            after=origins + (t + STEP * size)[:, None] * directions,
            origins=origins,
            points=points,
            near=near,
            above=samples[:N] + inputs["height"][:, None] * normals[:N],
        )
        # evaluated as a (2, K / 2) batch: a batch of two axes is the general case
        x = jnp.concatenate(list(sets.values()))
        x = jnp.reshape(x, (2, x.shape[0] // 2, 3))
        if flip:  # where and bound are left out (they cannot see flip_normals: half the
            at = s.surface_at(x)  # compile time); the level is compared
            values = dict(level=s.level(x), t=at.t, normal=at.normal, uv=at.uv)
        else:
            values = _interface(s, x)
        values = {k: jnp.reshape(v, (-1,) + v.shape[2:]) for k, v in values.items()}
        ends = np.cumsum([len(p) for p in sets.values()])
        results = {
            name: {k: v[end - len(p) : end] for k, v in values.items()}
            for (name, p), end in zip(sets.items(), ends)
        }
        results["hit"] = dict(t=hit.t, normal=hit.normal, uv=hit.uv)
        if not flip:  # single points, mapped
            results["vmapped_level"] = jax.vmap(s.level)(sets["points"])
        by_flip.append(results)
    # ["flip"][f]: the results with flip_normals = f
    return dict(
        center=center, radius=radius, samples=samples, points=points, near=near, flip=tuple(by_flip)
    )


def special_points(name, shape):
    """Shape-specific query points (world), at most N // 2."""
    m, t = GENERIC[:3, :3], GENERIC[:3, 3]
    if name == "rectangle":
        # object points: inside, 1e-12 past an edge (counts: the 1e-9 tolerance), 1e-6 past
        # (does not), outside; then points in the plane 1.5 to 3 radii out (outside the square)
        p = [
            [0.3, -0.9, 0],
            [1 - 1e-12, 0, 0],
            [1 + 1e-12, 0.5, 0],
            [1 + 1e-6, 0, 0],
            [0, -1.01, 0],
            [2, 2, 0],
        ]
    elif name == "disk":  # radius 1, hole 0.4: the same about both rims
        r = np.array([0.7, 1 + 1e-12, 1 + 1e-6, 0.4 - 1e-12, 0.4 - 1e-6, 0.0])
        p = np.stack([r * np.cos(1.0), r * np.sin(1.0), 0 * r], axis=-1)
    elif name == "sphere":
        return np.asarray(shape.center) + np.array(
            [[0, 0, 0], [0.7, 0, 0], [0, 2.0, 0], [0, 0, -0.35]]
        )
    elif name == "box":  # along the cuboid's axes: inside, on two faces, outside a face
        axes = m / np.linalg.norm(m, axis=0)
        return t + np.array(
            [
                0 * axes[:, 0],
                0.2 * axes[:, 0],
                0.5 * axes[:, 0] + 0.3 * axes[:, 1],
                0.75 * axes[:, 0],
                1.5 * axes[:, 1] + 0.1 * axes[:, 2],
            ]
        )
    else:
        return np.zeros((0, 3))
    rng = np.random.default_rng(8)
    phi, rho = rng.uniform(0, 2 * math.pi, 200), rng.uniform(1.5, 3.0, 200)
    in_plane = np.stack([rho * np.cos(phi), rho * np.sin(phi), 0 * rho], axis=-1)
    return np.concatenate([np.asarray(p, float), in_plane]) @ m.T + t


@functools.lru_cache(maxsize=None)
def probe(name):
    """:func:`_probe` of ``SHAPES[name]`` on fixed random inputs, as numpy arrays."""
    shape = SHAPES[name]
    rng = np.random.default_rng(1)
    half = N // 2
    special = special_points(name, shape)
    inputs = dict(
        u=rng.random((SAMPLES, 2)),
        # rays: at samples jittered by 5% of R, so that some miss an edge (the plane: spread
        # over some 4 x 4 units), from 1.5 to 3 R away; for closed shapes a quarter of them
        # from 0.1 to 0.2 R off the centre (hits from inside)
        jitter=(2.0 if name == "plane" else 0.05) * rng.normal(size=(half, 3)),
        offset=rng.uniform(1.5, 3.0, (half, 1)) * unit(rng.normal(size=(half, 3))),
        inside=np.arange(half) < (half // 4 if name in CLOSED else 0),
        # 0.3% to 30% of R from the surface
        near=10 ** rng.uniform(-2.5, -0.5, (half, 1)) * unit(rng.normal(size=(half, 3))),
        height=rng.uniform(-1.0, 1.0, N),
        cube=rng.uniform(-1.5, 1.5, (half, 3)),
        special=np.concatenate([special, np.zeros((half - len(special), 3))]),
    )
    inputs["offset"][inputs["inside"]] *= 0.2 / 3.0
    out = jax.tree.map(np.asarray, _probe(shape, jax.tree.map(jnp.asarray, inputs)))
    out["inputs"], out["special"] = inputs, slice(half, half + len(special))
    out["size"] = float(out["radius"]) if np.isfinite(out["radius"]) else 1.0
    return out


def hits_of(out):
    ok = np.isfinite(out["flip"][False]["hit"]["t"])
    np.testing.assert_array_equal(np.isfinite(out["flip"][True]["hit"]["t"]), ok)
    assert ok.sum() > 100  # enough hits for the checks to mean something
    return ok


# ------------------------------------------------------------------------------------ hits


@pytest.mark.parametrize("name", list(SHAPES))
def test_hits_are_zeros_of_level_with_intersects_normal_and_uv(name):
    out = probe(name)
    ok, r = hits_of(out), out["size"]
    for results in out["flip"]:
        hit, at = results["hit"], results["at_hit"]
        np.testing.assert_allclose(at["level"][ok], 0.0, rtol=0, atol=1e-9 * r)
        np.testing.assert_array_equal(at["t"], 0.0)
        np.testing.assert_allclose(at["normal"][ok], hit["normal"][ok], rtol=0, atol=1e-9)
        np.testing.assert_allclose(at["uv"][ok], hit["uv"][ok], rtol=0, atol=1e-9)
    at = out["flip"][False]["at_hit"]
    assert np.all(at["where"][ok])
    np.testing.assert_allclose(at["bound"][ok], 0.0, rtol=0, atol=1e-9 * r)
    # flip_normals turns the normal over and changes nothing else
    plain, flipped = out["flip"]
    np.testing.assert_allclose(
        flipped["hit"]["normal"][ok], -plain["hit"]["normal"][ok], rtol=0, atol=1e-15
    )
    for key in ("level", "uv"):
        np.testing.assert_array_equal(flipped["at_hit"][key], plain["at_hit"][key])


@pytest.mark.parametrize("name", list(SHAPES))
def test_level_changes_sign_across_a_hit(name):
    out = probe(name)
    ok, results = hits_of(out), out["flip"][False]
    g_before, g_after = results["before"]["level"][ok], results["after"]["level"][ok]
    assert np.all(g_before * g_after < 0)
    # off the surface, if only by 1e-6 R, the bound is positive
    assert np.all(results["before"]["bound"][ok] > 0)
    assert np.all(results["after"]["bound"][ok] > 0)
    if name in CLOSED:  # rays starting inside leave (- to +), the others enter (+ to -)
        from_inside = results["origins"]["level"][ok] < 0
        assert from_inside.sum() > 20 and (~from_inside).sum() > 20
        np.testing.assert_array_equal(g_before < 0, from_inside)


# ------------------------------------------------------------------------------ conventions


@pytest.mark.parametrize("name", ["rectangle", "disk"])
def test_open_shapes_level_is_signed_world_distance_along_the_unflipped_normal(name):
    out = probe(name)
    plain, flipped = (results["above"] for results in out["flip"])
    h = out["inputs"]["height"]
    # points at height h above samples along the unflipped normal: level = h in world lengths,
    # whatever flip_normals, and (straight above the shape) the distance bound is |h|
    np.testing.assert_allclose(plain["level"], h, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(flipped["level"], plain["level"])
    np.testing.assert_allclose(plain["bound"], np.abs(h), rtol=0, atol=1e-14)
    np.testing.assert_allclose(flipped["normal"], -plain["normal"], rtol=0, atol=1e-15)


def test_plane_level_is_signed_world_distance_along_the_unflipped_normal():
    out, plane = probe("plane"), SHAPES["plane"]
    plain, flipped = (results["points"] for results in out["flip"])
    n = unit(np.asarray(plane.normal))
    h = (out["points"] - plane.point) @ n
    np.testing.assert_allclose(plain["level"], h, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(flipped["level"], plain["level"])
    np.testing.assert_allclose(
        plain["normal"], np.broadcast_to(n, plain["normal"].shape), rtol=0, atol=1e-15
    )
    np.testing.assert_allclose(flipped["normal"], -plain["normal"], rtol=0, atol=1e-15)
    # no samples on an infinite plane: the distance is the closed form
    np.testing.assert_allclose(plain["bound"], np.abs(h), rtol=0, atol=1e-14)


def test_level_where_marks_the_extent_of_bounded_open_shapes():
    for name, expected in [
        ("rectangle", [True, True, True, False, False, False]),
        ("disk", [True, True, False, True, False, False]),
    ]:
        out = probe(name)
        where = out["flip"][False]["points"]["where"][out["special"]]
        np.testing.assert_array_equal(where[:6], expected)
        assert not np.any(where[6:])  # the points in the plane outside the shape
    for name in ("sphere", "box", "sheared_box", "plane"):
        assert np.all(probe(name)["flip"][False]["points"]["where"])


def test_closed_shapes_level_sign_and_scale():
    out = probe("sphere")
    points = out["flip"][False]["points"]
    np.testing.assert_allclose(
        points["level"][out["special"]], [-0.7, 0.0, 1.3, -0.35], rtol=0, atol=1e-15
    )
    assert np.all(np.isfinite(points["normal"]))  # the centre too
    out = probe("box")
    points = out["flip"][False]["points"]
    # inside: minus the distance to the nearest face (0.5 at the centre); outside: the face
    # distance; the distance bound is exact at all these points
    np.testing.assert_allclose(
        points["level"][out["special"]], [-0.5, -0.3, 0.0, 0.25, 0.0], rtol=0, atol=1e-14
    )
    np.testing.assert_allclose(
        points["bound"][out["special"]], [0.5, 0.3, 0.0, 0.25, 0.0], rtol=0, atol=1e-14
    )


@pytest.mark.parametrize("name", list(SHAPES))
def test_batched_shapes_and_dtypes(name):
    # shapes and dtypes by abstract evaluation (no compilation); the probe has evaluated all
    # its points as one (2, K / 2) batch
    for batch in [(), (7,), (2, 3), (1, 2, 3)]:
        x = jax.ShapeDtypeStruct(batch + (3,), jnp.float64)
        got = jax.eval_shape(_interface, SHAPES[name], x)
        for key, tail, dtype in [
            ("level", (), jnp.float64),
            ("bound", (), jnp.float64),
            ("where", (), jnp.bool_),
            ("t", (), jnp.float64),
            ("normal", (3,), jnp.float64),
            ("uv", (2,), jnp.float64),
        ]:
            assert got[key].shape == batch + tail and got[key].dtype == dtype
    # single points (under vmap) give the same values as the batch
    results = probe(name)["flip"][False]
    np.testing.assert_allclose(
        results["vmapped_level"], results["points"]["level"], rtol=0, atol=1e-15
    )


# -------------------------------------------------------------------------- distance bound


def test_min_singular_value_closed_form():
    sigma = jax.jit(lambda m: min_singular_value(as_matrix(m)))
    for m in (GENERIC, SHEARED, np.diag([3.0, 3.0, 3.0, 1.0]), np.diag([1.0, 1e-3, 1e3, 1.0])):
        expected = np.linalg.svd(m[:3, :3], compute_uv=False)[-1]
        np.testing.assert_allclose(float(sigma(jnp.asarray(m))), expected, rtol=1e-12)


@pytest.mark.parametrize("name", BOUNDED)
def test_distance_bound_never_exceeds_the_distance(name):
    out = probe(name)
    results = out["flip"][False]
    # random points around the shape (the first half of ``points``; the rest are the special
    # points: for the rectangle and disk in the plane but outside the shape, where the plane's
    # distance is 0), and points 0.3% to 30% of R from the surface
    x = np.concatenate([out["points"], out["near"]])
    bound = np.concatenate([results["points"]["bound"], results["near"]["bound"]])
    sampled, _ = cKDTree(out["samples"]).query(x)
    assert np.all(bound >= 0)
    assert np.all(bound <= sampled + 1e-12 * out["size"])
    off = (np.arange(len(x)) < N // 2) | (np.arange(len(x)) >= N)  # the random and near ones
    assert np.all(bound[off] > 0)
    # and not uselessly small (the sampled distance overestimates by up to the spacing)
    spacing = math.sqrt(float(SHAPES[name].area()) / SAMPLES)
    far = sampled > 20 * spacing
    assert far.sum() > 150
    assert np.all(bound[far] >= MIN_RATIO[name] * sampled[far])
    if name in ("rectangle", "disk"):  # in the plane, off the shape: level 0, distance not
        in_plane = np.arange(len(x))[out["special"]][6:]
        np.testing.assert_allclose(results["points"]["level"][in_plane], 0.0, rtol=0, atol=1e-14)
        assert np.all(bound[in_plane] >= MIN_RATIO[name] * sampled[in_plane])


# ------------------------------------------------------------------------- bounding sphere


@pytest.mark.parametrize("name", BOUNDED)
def test_bounding_sphere_contains_the_shape_and_is_not_loose(name):
    out = probe(name)
    center, radius = SHAPES[name].bounding_sphere()
    assert jnp.shape(center) == (3,) and jnp.shape(radius) == ()
    assert center.dtype == jnp.float64 and jnp.asarray(radius).dtype == jnp.float64
    # the same traced under jit (in the probe)
    np.testing.assert_allclose(out["center"], np.asarray(center), rtol=0, atol=1e-15)
    np.testing.assert_allclose(out["radius"], float(radius), rtol=1e-15)
    r = np.linalg.norm(out["samples"] - np.asarray(center), axis=-1)
    # contains: 1e-12 relative slack for the rounding of the sampled points; not loose: the
    # farthest sample is well within a factor 2 of the radius (these bounds are the exact
    # smallest spheres, and the samples come within a fraction of a percent of their rims)
    assert r.max() <= float(radius) * (1.0 + 1e-12)
    assert r.max() >= 0.5 * float(radius)


def test_plane_bounding_sphere_is_unbounded():
    center, radius = SHAPES["plane"].bounding_sphere()
    np.testing.assert_array_equal(np.asarray(center), [0.0, -1.0, 0.2])
    assert np.isinf(float(radius))


# -------------------------------------------------------------------------------- defaults


class _Minimal(AbstractShape):
    """A plugin shape that implements only the abstract methods."""

    def intersect(self, origin, direction, t_min):
        raise NotImplementedError

    def sample_area(self, u):
        raise NotImplementedError

    def area(self):
        return 1.0


@pytest.mark.parametrize(
    "method, args",
    [
        ("bounding_sphere", ()),
        ("level", (jnp.zeros(3),)),
        ("level_where", (jnp.zeros(3),)),
        ("distance_bound", (jnp.zeros(3),)),
        ("surface_at", (jnp.zeros(3),)),
    ],
)
def test_defaults_refuse_with_type_error(method, args):
    with pytest.raises(
        TypeError,
        match="shape _Minimal has no level function: it cannot be placed in a curved spacetime",
    ):
        getattr(_Minimal(), method)(*args)
