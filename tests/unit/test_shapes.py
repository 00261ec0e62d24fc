"""Shapes: intersections against closed forms, areas, area sampling, and solid angles.

Statistical checks use fixed seeds (so they are deterministic) and tolerances of 5 standard
errors or a chi-square p-value above 1e-4: a correct sampler fails either with probability
below about 1e-4 for a random seed, while a wrong density (a missing sqrt, a face picked
uniformly instead of by area) is off by tens of standard errors at these sample sizes.
Closed-form intersections are checked to 1e-14 (relative for t, absolute for unit normals):
tens of ulps, as each ray goes through a matrix inverse and back.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

from scenes import _registry
from scenes._transform import build_transform
from scenes.shapes import Box, Disk, Plane, Rectangle, Sphere

DEG = math.pi / 180.0

LIGHT = build_transform(
    [
        {"translate": [0, 0.99, 0.01]},
        {"rotate": {"axis": [1, 0, 0], "angle": 90 * DEG}},
        {"scale": [0.23, 0.19, 0.19]},
    ]
)
GENERIC = build_transform(
    [
        {"translate": [0.1, 0.2, -0.3]},
        {"rotate": {"axis": [1, 2, 3], "angle": 0.6}},
        {"scale": [0.5, 1.5, 0.8]},
    ]
)
LARGE_BOX = build_transform(
    [
        {"translate": [-0.33, -0.4, -0.28]},
        {"rotate": {"axis": [0, 1, 0], "angle": 18.25 * DEG}},
        {"scale": [0.3, 0.61, 0.3]},
    ]
)

# one instance per shape with a non-trivial placement, and a viewpoint on the front side of it
SHAPES = {
    "sphere": (Sphere(center=(0.3, -0.2, 0.5), radius=0.7), (2.0, 1.0, -0.5)),
    "rectangle": (Rectangle(to_world=GENERIC), None),
    "box": (Box(to_world=LARGE_BOX), (0.6, 0.5, 1.4)),
    "disk": (Disk(inner_radius=0.4, to_world=GENERIC), None),
    "plane": (Plane(point=(0.0, -1.0, 0.2), normal=(0.3, 2.0, -0.1)), (0.1, 0.4, 0.0)),
}
for _name in ("rectangle", "disk"):
    # 2 units along the world normal (object +z) from the centre: on the front side
    _m = GENERIC
    _n = np.linalg.inv(_m[:3, :3]).T @ [0, 0, 1]
    SHAPES[_name] = (SHAPES[_name][0], tuple(_m[:3, 3] + 2.0 * _n / np.linalg.norm(_n)))


# jit once per shape class and batch shape: eager dispatch of every primitive is far slower
_intersect = jax.jit(
    lambda shape, origin, direction, t_min: shape.intersect(origin, direction, t_min)
)
_sample_area = jax.jit(lambda shape, u: shape.sample_area(u))


def hit(shape, origin, direction, t_min=0.0):
    h = _intersect(
        shape, jnp.asarray(origin, float), jnp.asarray(direction, float), jnp.asarray(t_min, float)
    )
    return np.asarray(h.t), np.asarray(h.normal), np.asarray(h.uv)


def sample(shape, u):
    return tuple(np.asarray(x) for x in _sample_area(shape, jnp.asarray(u, float)))


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_directions(rng, n):
    return unit(rng.normal(size=(n, 3)))


# ---------------------------------------------------------------- closed-form intersections


def test_sphere_hits_closed_form():
    s = Sphere(center=(1.0, 2.0, 3.0), radius=2.0)
    origins = [[1, 2, -5], [1, 2, 3], [1, 2, 3], [1, 3, 3], [4, 2, -5], [1, 2, -5]]
    dirs = [[0, 0, 1], [0, 0, 1], [-1, 0, 0], [0, 0, 1], [0, 0, 1], [0, 0, -1]]
    t, n, uv = hit(s, origins, dirs)
    # outside: 8 - 2; from the centre: r; off-centre inside: sqrt(r^2 - 1); miss; behind
    np.testing.assert_allclose(t, [6, 2, 2, math.sqrt(3), np.inf, np.inf], rtol=1e-14)
    np.testing.assert_allclose(
        n[:4], [[0, 0, -1], [0, 0, 1], [-1, 0, 0], [0, 0.5, math.sqrt(3) / 2]], atol=1e-14
    )
    # uv = (phi / 2 pi, theta / pi): -x is phi = pi, theta = pi/2; -z is theta = pi
    np.testing.assert_allclose(uv[2], [0.5, 0.5], atol=1e-14)
    np.testing.assert_allclose(uv[0, 1], 1.0, atol=1e-14)
    # t_min past the near root gives the far root, with the outward normal there
    t, n, _ = hit(s, [1, 2, -5], [0, 0, 1], t_min=7.0)
    np.testing.assert_allclose(t, 10.0, rtol=1e-14)
    np.testing.assert_allclose(n, [0, 0, 1], atol=1e-14)
    t, n, _ = hit(
        Sphere(center=(1.0, 2.0, 3.0), radius=2.0, flip_normals=True), [1, 2, -5], [0, 0, 1]
    )
    np.testing.assert_allclose(n, [0, 0, 1], atol=1e-14)


def test_sphere_small_and_far_is_precise():
    # r = 1e-2 at distance 1e6: the textbook discriminant b^2 - c cancels 1e12 against 1e12
    # (ulp 1.2e-4 > r^2 = 1e-4) and gets the chord wrong; RTG ch. 7's form keeps it.
    s = Sphere(center=(0.0, 0.0, 0.0), radius=1e-2)
    offsets = np.array([0.005, 0.0099, 0.0101])
    origins = np.stack([offsets, np.zeros(3), np.full(3, -1e6)], axis=-1)
    t, n, _ = hit(s, origins, np.broadcast_to([0.0, 0, 1], (3, 3)))
    expected = 1e6 - math.sqrt(1e-4 - 0.005**2)
    # 1e-9: a few ulps of 1e6 (ulp = 1.2e-10)
    assert abs(t[0] - expected) < 1e-9
    assert abs(t[1] - (1e6 - math.sqrt(1e-4 - 0.0099**2))) < 1e-9
    assert t[2] == np.inf
    np.testing.assert_allclose(n[0], [0.5, 0, -math.sqrt(0.75)], atol=1e-6)


def test_rectangle_hits_closed_form():
    # mitsuba's cornell light: the plane y = 0.99, |x| <= 0.23, |z - 0.01| <= 0.19, normal -y
    r = Rectangle(to_world=LIGHT)
    origins = [
        [0.1, 0, 0.1],
        [0.1, 2, 0.1],
        [0.3, 0, 0.1],
        [0, 0.99, 0],
        [0, 0.5, 0],
        [0.1, 0, 0.1],
    ]
    dirs = [[0, 1, 0], [0, -1, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1], [0, -1, 0]]
    t, n, uv = hit(r, origins, dirs)
    # from below, from above (two-sided), outside in x, in-plane parallel, parallel, behind
    np.testing.assert_allclose(t, [0.99, 1.01, np.inf, np.inf, np.inf, np.inf], rtol=1e-14)
    np.testing.assert_allclose(n[:2], [[0, -1, 0], [0, -1, 0]], atol=1e-14)
    np.testing.assert_allclose(
        uv[0], [(0.1 / 0.23 + 1) / 2, ((0.1 - 0.01) / 0.19 + 1) / 2], atol=1e-14
    )
    assert hit(r, [0.1, 0, 0.1], [0, 1, 0], t_min=0.995)[0] == np.inf
    assert np.isfinite(hit(r, [0.1, 0, 0.1], [0, 1, 0], t_min=0.985)[0])
    flipped = Rectangle(to_world=LIGHT, flip_normals=True)
    np.testing.assert_allclose(hit(flipped, [0.1, 0, 0.1], [0, 1, 0])[1], [0, 1, 0], atol=1e-14)


def test_box_hits_closed_form():
    # scale (2, 3, 0.5) then translate (1, 0, 0): x in [-1, 3], y in [-3, 3], |z| <= 0.5
    b = Box(to_world=build_transform([{"translate": [1, 0, 0]}, {"scale": [2, 3, 0.5]}]))
    origins = [[-5, 0, 0], [1, 0, 0], [1, 0, 0], [-5, 4, 0], [-5, 0, 0.6], [5, 0, 0]]
    dirs = [[1, 0, 0], [0, 1, 0], unit([0, 3, 0.5]), [1, 0, 0], [1, 0, 0], [1, 0, 0]]
    t, n, uv = hit(b, origins, dirs)
    # outside; inside (exit face); inside towards an edge; misses (one parallel); behind
    np.testing.assert_allclose(t, [4, 3, math.hypot(3, 0.5), np.inf, np.inf, np.inf], rtol=1e-14)
    np.testing.assert_allclose(n[:2], [[-1, 0, 0], [0, 1, 0]], atol=1e-14)
    np.testing.assert_allclose(uv[0], [0.5, 0.5], atol=1e-14)  # centre of the -x face
    t, n, _ = hit(b, [-5, 0, 0], [1, 0, 0], t_min=5.0)  # past the entry: the exit at x = 3
    np.testing.assert_allclose(t, 8.0, rtol=1e-14)
    np.testing.assert_allclose(n, [1, 0, 0], atol=1e-14)
    flipped = Box(to_world=b.to_world, flip_normals=True)
    np.testing.assert_allclose(hit(flipped, [-5, 0, 0], [1, 0, 0])[1], [1, 0, 0], atol=1e-14)
    # a box rotated 45 deg about z: faces n.x = 1 with n = (+-1, +-1, 0)/sqrt 2; the ray y = 0.3
    # enters through n = (-1, 1, 0)/sqrt 2 at x = 0.3 - sqrt 2
    rotated = Box(to_world=build_transform([{"rotate": {"axis": [0, 0, 1], "angle": 45 * DEG}}]))
    t, n, _ = hit(rotated, [-5, 0.3, 0], [1, 0, 0])
    np.testing.assert_allclose(t, 5.3 - math.sqrt(2), rtol=1e-14)
    np.testing.assert_allclose(n, unit([-1, 1, 0]), atol=1e-14)
    # a shear x_w = x_o + y_o maps the face x_o = 1 to the plane x - y = 1: the normal is the
    # inverse transpose (1, -1, 0)/sqrt 2, not A e_x = (1, 0, 0)
    sheared = Box(
        to_world=build_transform(
            [{"matrix": [[1, 1, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}]
        )
    )
    t, n, _ = hit(sheared, [5, 0, 0], [-1, 0, 0])
    np.testing.assert_allclose(t, 4.0, rtol=1e-14)
    np.testing.assert_allclose(n, unit([1, -1, 0]), atol=1e-14)


def test_disk_hits_closed_form():
    # annulus 0.5 <= r <= 1 scaled by 2 in the plane z = 1: world radii 1 .. 2
    d = Disk(inner_radius=0.5, to_world=build_transform([{"translate": [0, 0, 1]}, {"scale": 2}]))
    origins = [[1.5, 0, -1], [0, 1.5, 3], [0.5, 0, -1], [2.1, 0, -1], [0, 0, 1]]
    dirs = [[0, 0, 1], [0, 0, -1], [0, 0, 1], [0, 0, 1], [1, 0, 0]]
    t, n, uv = hit(d, origins, dirs)
    # on the ring (from below and above), through the hole, outside, in-plane parallel
    np.testing.assert_allclose(t, [2, 2, np.inf, np.inf, np.inf], rtol=1e-14)
    np.testing.assert_allclose(n[:2], [[0, 0, 1], [0, 0, 1]], atol=1e-14)
    # uv = (object r, phi / 2 pi): (0.75, 0) on +x, (0.75, 0.25) on +y
    np.testing.assert_allclose(uv[:2], [[0.75, 0], [0.75, 0.25]], atol=1e-14)
    flipped = Disk(inner_radius=0.5, flip_normals=True)
    np.testing.assert_allclose(hit(flipped, [0.7, 0, -1], [0, 0, 1])[1], [0, 0, -1], atol=1e-14)


def test_plane_hits_closed_form():
    p = Plane(point=(0.0, -1.0, 0.0), normal=(0.0, 2.0, 0.0))
    origins = [[0, 1, 0], [0, -3, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0]]
    dirs = [[0, -1, 0], [0, 1, 0], unit([1, -1, 0]), [1, 0, 0], [0, 1, 0]]
    t, n, uv = hit(p, origins, dirs)
    # from above, from below, at 45 deg, parallel, away from the plane
    np.testing.assert_allclose(t, [2, 2, 2 * math.sqrt(2), np.inf, np.inf], rtol=1e-14)
    np.testing.assert_allclose(n[:3], [[0, 1, 0]] * 3, atol=1e-14)  # normalised, both sides
    assert np.all((uv >= 0) & (uv < 1))
    assert hit(p, [0, 1, 0], [0, -1, 0], t_min=2.5)[0] == np.inf
    p_flip = Plane(point=(0.0, -1.0, 0.0), normal=(0.0, 2.0, 0.0), flip_normals=True)
    np.testing.assert_allclose(hit(p_flip, [0, 1, 0], [0, -1, 0])[1], [0, -1, 0], atol=1e-14)


# ---------------------------------------------------------------- every shape


def test_registry_names():
    assert _registry.lookup("shape", "box") is Box
    assert _registry.lookup("shape", "cube") is Box
    for name, cls in [
        ("sphere", Sphere),
        ("rectangle", Rectangle),
        ("disk", Disk),
        ("plane", Plane),
    ]:
        assert _registry.lookup("shape", name) is cls
        fields = {f.name: f for f in _registry.parameters(cls)}
        assert fields["flip_normals"].metadata["static"] is True
    assert {f.name for f in _registry.parameters(Box)} == {"to_world", "flip_normals"}


def _centre(shape):
    if isinstance(shape, Sphere):
        return np.array(shape.center)
    if isinstance(shape, Plane):
        return np.array(shape.point)
    return np.asarray(shape.to_world)[:3, 3]


def _awkward_rays(rng, shape):
    """Random rays from inside and outside, half aimed near the shape's centre, plus rays along
    the world axes (parallel to axis-aligned faces), from the origin, and degenerate ones:
    shape (6, 50, 3)."""
    origins = rng.uniform(-2, 2, size=(6, 50, 3))
    dirs = random_directions(rng, 300).reshape(6, 50, 3)
    aim = _centre(shape) + rng.normal(scale=0.3, size=(3, 50, 3))
    dirs[3:] = unit(aim - origins[3:])
    # degenerate rays must miss cleanly: zero and subnormal directions, a huge origin
    origins[2, :4] = [[0, 0, 0], _centre(shape), [1e300, 0, 0], [0, 0, 0]]
    dirs[2, :4] = [[0, 0, 0], [0, 0, 0], [1, 0, 0], [1e-320, 0, 0]]
    dirs[0, :25] = np.eye(3)[rng.integers(0, 3, 25)] * rng.choice([-1, 1], (25, 1))
    origins[1, :10] = 0.0
    return origins, dirs


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_batched_jit_and_nan_free(name):
    shape, _ = SHAPES[name]
    rng = np.random.default_rng(1)
    origins, dirs = _awkward_rays(rng, shape)
    eager = shape.intersect(jnp.asarray(origins), jnp.asarray(dirs), 0.0)
    # inside an outer jit, with the shape a pytree argument (its flip flag static)
    jitted = _intersect(shape, jnp.asarray(origins), jnp.asarray(dirs), jnp.zeros((6, 50)))
    for a, b in zip(jax.tree_util.tree_leaves(eager), jax.tree_util.tree_leaves(jitted)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-12, atol=1e-12)
    t, n, uv = (np.asarray(x) for x in (eager.t, eager.normal, eager.uv))
    assert t.shape == (6, 50) and n.shape == (6, 50, 3) and uv.shape == (6, 50, 2)
    assert not (np.isnan(t).any() or np.isnan(n).any() or np.isnan(uv).any())
    assert np.all((t > 0) | (t == np.inf))
    assert np.all(t[2, :4] == np.inf)
    assert 0.05 < np.mean(np.isfinite(t)) < 0.999  # both hits and misses were exercised
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-14)
    assert np.all((uv >= 0) & (uv <= 1))
    # hits lie on the surface: hitting again from just before the hit finds the same t
    finite = np.isfinite(t)
    again = hit(shape, origins, dirs, t_min=np.where(finite, t * (1 - 1e-9), 0.0))[0]
    np.testing.assert_allclose(again[finite], t[finite], rtol=1e-8)
    # an unbatched single ray works too
    single = _intersect(shape, jnp.asarray(origins[0, 0]), jnp.asarray(dirs[0, 0]), 0.0)
    assert single.t.shape == () and single.normal.shape == (3,)
    np.testing.assert_allclose(single.t, t[0, 0], rtol=1e-14)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_t_min_is_respected(name):
    shape, _ = SHAPES[name]
    rng = np.random.default_rng(2)
    origins, dirs = _awkward_rays(rng, shape)
    t0 = hit(shape, origins, dirs)[0]
    t_min = rng.uniform(0, 3, size=t0.shape)
    t1 = hit(shape, origins, dirs, t_min=t_min)[0]
    assert np.all(t1 > t_min)
    # where the first hit was beyond t_min, it is still the answer (to rounding: the two calls
    # are separate compilations, which may contract multiply-adds differently)
    np.testing.assert_allclose(t1[t0 > t_min], t0[t0 > t_min], rtol=1e-14)
    # a second hit beyond the first exists only for closed shapes, and from outside
    t2 = hit(shape, origins, dirs, t_min=np.where(np.isfinite(t0), t0, 0.0) * (1 + 1e-9))[0]
    assert np.all((t2 > t0) | ~np.isfinite(t0))


# ---------------------------------------------------------------- areas


def test_areas_closed_form():
    rot = [{"rotate": {"axis": [1, 1, 0], "angle": 0.9}}]
    sx, sy, sz = 0.5, 1.5, 0.8
    scaled = build_transform([{"translate": [1, 2, 3]}, *rot, {"scale": [sx, sy, sz]}])
    assert float(Sphere(radius=0.7).area()) == pytest.approx(4 * math.pi * 0.49, rel=1e-15)
    # rotation and translation do not change area; rounding of the rotation: 1e-14
    assert float(Rectangle(to_world=scaled).area()) == pytest.approx(4 * sx * sy, rel=1e-14)
    assert float(Box(to_world=scaled).area()) == pytest.approx(
        8 * (sx * sy + sy * sz + sz * sx), rel=1e-14
    )
    # an annulus under a uniform scale s: pi (1 - r_i^2) s^2; non-uniform: ellipse pi sx sy
    uniform = build_transform([*rot, {"scale": 1.7}])
    assert float(Disk(inner_radius=0.4, to_world=uniform).area()) == pytest.approx(
        math.pi * (1 - 0.16) * 1.7**2, rel=1e-14
    )
    assert float(Disk(inner_radius=0.4, to_world=scaled).area()) == pytest.approx(
        math.pi * (1 - 0.16) * sx * sy, rel=1e-14
    )
    # a shear keeps the face x-y area (base x height) and so the rectangle's area
    shear = build_transform([{"matrix": [[1, 1, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}])
    assert float(Rectangle(to_world=shear).area()) == pytest.approx(4.0, rel=1e-15)
    assert float(Plane().area()) == np.inf


# ---------------------------------------------------------------- area sampling


def _on_surface_residual(name, shape, position):
    """Distance-like residual of points from the surface, by closed forms (numpy)."""
    if name == "sphere":
        return np.abs(np.linalg.norm(position - np.array(shape.center), axis=-1) - shape.radius)
    if name == "plane":
        return np.abs((position - np.array(shape.point)) @ unit(shape.normal))
    p = (position - np.asarray(shape.to_world)[:3, 3]) @ np.linalg.inv(
        np.asarray(shape.to_world)[:3, :3]
    ).T
    if name == "rectangle":
        return np.abs(p[:, 2]) + np.maximum(np.abs(p[:, :2]).max(-1) - 1, 0)
    if name == "disk":
        r = np.hypot(p[:, 0], p[:, 1])
        return np.abs(p[:, 2]) + np.maximum(r - 1, 0) + np.maximum(shape.inner_radius - r, 0)
    return np.abs(np.abs(p).max(-1) - 1)  # box


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_samples_lie_on_surface_and_match_intersect(name):
    shape, _ = SHAPES[name]
    u = np.random.default_rng(3).uniform(size=(2000, 2))
    position, normal, pdf = (np.asarray(x) for x in shape.sample_area(jnp.asarray(u)))  # eager
    assert position.shape == (2000, 3) and normal.shape == (2000, 3) and pdf.shape == (2000,)
    # 1e-12: the points are made by one affine map of exact object points (rounding ~1e-16)
    assert _on_surface_residual(name, shape, position).max() < 1e-12
    np.testing.assert_allclose(np.linalg.norm(normal, axis=-1), 1.0, atol=1e-14)
    area = float(shape.area())
    np.testing.assert_allclose(pdf, 0.0 if name == "plane" else 1.0 / area, rtol=1e-14)
    # shoot back along -n from eps above each sample: intersect finds it, with the same normal
    eps = 1e-3
    t, n_hit, _ = hit(shape, position + eps * normal, -normal)
    np.testing.assert_allclose(t, eps, rtol=1e-9)  # 1e-12 absolute / eps
    np.testing.assert_allclose(n_hit, normal, atol=1e-12)
    np.testing.assert_allclose(sample(shape, u)[0], position, atol=1e-14)


def _chi2_pvalue(counts, expected):
    counts, expected = np.ravel(counts), np.ravel(expected)
    chi2 = np.sum((counts - expected) ** 2 / expected)
    return stats.chi2.sf(chi2, counts.size - 1)


def test_sphere_sampling_uniform():
    s = Sphere(center=(0.3, -0.2, 0.5), radius=0.7)
    n = 64000
    position = sample(s, np.random.default_rng(4).uniform(size=(n, 2)))[0]
    d = (position - np.array(s.center)) / s.radius
    # Archimedes: 8 equal z-bands x 8 equal phi-sectors have equal area
    z_band = np.minimum(((d[:, 2] + 1) / 2 * 8).astype(int), 7)
    phi = np.arctan2(d[:, 1], d[:, 0]) + math.pi
    sector = np.minimum((phi / (2 * math.pi) * 8).astype(int), 7)
    counts = np.bincount(z_band * 8 + sector, minlength=64)
    assert _chi2_pvalue(counts, np.full(64, n / 64)) > 1e-4
    # moments: E[x] = center, E[d_i^2] = 1/3 (std errors sqrt(1/3n) and sqrt(4/45n))
    assert np.all(np.abs(d.mean(0)) < 5 * math.sqrt(1 / (3 * n)))
    assert np.all(np.abs((d**2).mean(0) - 1 / 3) < 5 * math.sqrt(4 / (45 * n)))


def test_rectangle_sampling_uniform():
    r = Rectangle(to_world=GENERIC)
    n = 64000
    position = sample(r, np.random.default_rng(5).uniform(size=(n, 2)))[0]
    # world mean = the image of the centre; covariance = A diag(1/3, 1/3, 0) A^T
    a = GENERIC[:3, :3]
    cov = a @ np.diag([1 / 3, 1 / 3, 0]) @ a.T
    assert np.all(np.abs(position.mean(0) - GENERIC[:3, 3]) < 5 * np.sqrt(np.diag(cov) / n))
    # 8 x 8 equal cells of the object square (numpy's own inverse map)
    p = (position - GENERIC[:3, 3]) @ np.linalg.inv(a).T
    cell = np.clip(((p[:, :2] + 1) / 2 * 8).astype(int), 0, 7)
    counts = np.bincount(cell[:, 0] * 8 + cell[:, 1], minlength=64)
    assert _chi2_pvalue(counts, np.full(64, n / 64)) > 1e-4


def test_box_sampling_by_face_area():
    sx, sy, sz = 0.3, 0.61, 0.45
    m = build_transform(
        [
            {"translate": [1, 2, 3]},
            {"rotate": {"axis": [0, 1, 1], "angle": 0.4}},
            {"scale": [sx, sy, sz]},
        ]
    )
    b = Box(to_world=m)
    n = 60000
    position = sample(b, np.random.default_rng(6).uniform(size=(n, 2)))[0]
    p = (position - m[:3, 3]) @ np.linalg.inv(m[:3, :3]).T
    axis = np.argmax(np.abs(p), axis=-1)
    face = 2 * axis + (p[np.arange(n), axis] < 0)
    face_area = np.repeat([4 * sy * sz, 4 * sz * sx, 4 * sx * sy], 2)
    counts = np.bincount(face, minlength=6)
    assert _chi2_pvalue(counts, n * face_area / face_area.sum()) > 1e-4
    # within faces, the other two object coordinates are uniform on [-1, 1]: mean 0, var 1/3
    for k in range(3):
        others = p[axis == k][:, [i for i in range(3) if i != k]]
        m_k = len(others)
        assert np.all(np.abs(others.mean(0)) < 5 * math.sqrt(1 / (3 * m_k)))
        assert np.all(np.abs((others**2).mean(0) - 1 / 3) < 5 * math.sqrt(4 / (45 * m_k)))


def test_disk_sampling_uniform_on_annulus():
    inner = 0.4
    m = build_transform([{"rotate": {"axis": [1, 0, 0], "angle": 0.3}}, {"scale": [1.2, 0.7, 1]}])
    d = Disk(inner_radius=inner, to_world=m)
    n = 64000
    position = sample(d, np.random.default_rng(7).uniform(size=(n, 2)))[0]
    p = position @ np.linalg.inv(m[:3, :3]).T
    r2 = p[:, 0] ** 2 + p[:, 1] ** 2
    # 8 rings of equal area (r^2 equally spaced in [r_i^2, 1]) x 8 sectors
    ring = np.clip(((r2 - inner**2) / (1 - inner**2) * 8).astype(int), 0, 7)
    phi = np.arctan2(p[:, 1], p[:, 0]) + math.pi
    sector = np.minimum((phi / (2 * math.pi) * 8).astype(int), 7)
    counts = np.bincount(ring * 8 + sector, minlength=64)
    assert _chi2_pvalue(counts, np.full(64, n / 64)) > 1e-4
    # E[r^2] = (1 + r_i^2) / 2 on a uniform annulus; std of r^2 is (1 - r_i^2) / sqrt 12
    assert abs(r2.mean() - (1 + inner**2) / 2) < 5 * (1 - inner**2) / math.sqrt(12 * n)


# ---------------------------------------------------------------- solid angles


def _solid_angles(shape, viewpoint, planar, n=200000, seed=8):
    """(estimate, std error) of the solid angle of ``shape`` from ``viewpoint`` two ways:
    direction sampling (4 pi * hit fraction) and area sampling (mean of cos_y / d^2 / pdf,
    one-sided for closed shapes: the front-facing points are each direction's first hit)."""
    rng = np.random.default_rng(seed)
    x = np.asarray(viewpoint, float)
    dirs = random_directions(rng, n)
    t = hit(shape, np.broadcast_to(x, dirs.shape), dirs)[0]
    p = np.mean(np.isfinite(t))
    by_directions = (4 * math.pi * p, 4 * math.pi * math.sqrt(p * (1 - p) / n))
    if planar is None:  # an infinite plane: no area sampling
        return by_directions, None
    position, normal, pdf = sample(shape, rng.uniform(size=(n, 2)))
    to_x = x - position
    dist = np.linalg.norm(to_x, axis=-1)
    cos = np.sum(normal * to_x, axis=-1) / dist
    cos = np.abs(cos) if planar else np.maximum(cos, 0.0)
    w = cos / dist**2 / pdf
    by_area = (w.mean(), w.std() / math.sqrt(n))
    return by_directions, by_area


def _assert_agree(estimates, closed_form=None):
    (a, sa), (b, sb) = estimates
    assert abs(a - b) < 5 * math.hypot(sa, sb)
    if closed_form is not None:
        assert abs(a - closed_form) < 5 * sa
        assert abs(b - closed_form) < 5 * sb


@pytest.mark.parametrize("name", ["sphere", "rectangle", "box", "disk"])
def test_solid_angle_directions_vs_area_sampling(name):
    shape, viewpoint = SHAPES[name]
    _assert_agree(_solid_angles(shape, viewpoint, planar=name in ("rectangle", "disk")))


def test_solid_angles_closed_forms():
    # sphere from distance D: 2 pi (1 - sqrt(1 - r^2 / D^2))
    s = Sphere(center=(0.3, -0.2, 0.5), radius=0.7)
    view = np.array(s.center) + [1.0, 2.0, -0.5]
    big_d = np.linalg.norm([1.0, 2.0, -0.5])
    _assert_agree(
        _solid_angles(s, view, planar=False), 2 * math.pi * (1 - math.sqrt(1 - 0.49 / big_d**2))
    )

    # rectangle 2a x 2b seen from distance h on its axis: 4 asin(ab / sqrt((a^2+h^2)(b^2+h^2)))
    def rect_omega(a, b, h):
        return 4 * math.asin(a * b / math.sqrt((a * a + h * h) * (b * b + h * h)))

    _assert_agree(
        _solid_angles(Rectangle(to_world=LIGHT), (0, 0.49, 0.01), planar=True),
        rect_omega(0.23, 0.19, 0.5),
    )
    # a box seen on the axis of its +z face sees only that face
    b = Box(to_world=build_transform([{"scale": [0.3, 0.6, 0.2]}]))
    _assert_agree(_solid_angles(b, (0, 0, 0.7), planar=False), rect_omega(0.3, 0.6, 0.5))
    # annulus R_i .. R on its axis at height h: 2 pi (h / sqrt(h^2 + R_i^2) - h / sqrt(h^2 + R^2))
    d = Disk(inner_radius=0.4, to_world=build_transform([{"scale": 1.5}]))
    h, r_in, r_out = 0.8, 0.6, 1.5
    _assert_agree(
        _solid_angles(d, (0, 0, h), planar=True),
        2 * math.pi * (h / math.hypot(h, r_in) - h / math.hypot(h, r_out)),
    )


def test_plane_subtends_a_hemisphere():
    # from any point off an infinite plane, half of all directions hit it (2 pi sr)
    shape, viewpoint = SHAPES["plane"]
    (omega, sigma), _ = _solid_angles(shape, viewpoint, planar=None, n=100000)
    assert abs(omega - 2 * math.pi) < 5 * sigma
