"""The shapes' level-set interface (what a numerically integrated ray needs to stop on them):
``bounding_sphere``, and the refusing defaults of :class:`geodesic._base.AbstractShape`."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from geodesic._base import AbstractShape
from scenes._transform import build_transform
from scenes.shapes import Box, Disk, Plane, Rectangle, Sphere

# rotation + non-uniform scale + translation (the shapes that take a to_world)
GENERIC = build_transform([{"translate": [0.1, 0.2, -0.3]},
                           {"rotate": {"axis": [1, 2, 3], "angle": 0.6}},
                           {"scale": [0.5, 1.5, 0.8]}])
SHAPES = {
    "sphere": Sphere(center=(0.3, -0.2, 0.5), radius=0.7),
    "rectangle": Rectangle(to_world=GENERIC),
    "box": Box(to_world=GENERIC),
    "disk": Disk(inner_radius=0.4, to_world=GENERIC),
    "plane": Plane(point=(0.0, -1.0, 0.2), normal=(0.3, 2.0, -0.1)),
}
BOUNDED = ("sphere", "rectangle", "box", "disk")

_sample_area = jax.jit(lambda shape, u: shape.sample_area(u))


def surface_points(shape, n, seed=0):
    u = np.random.default_rng(seed).random((n, 2))
    return np.asarray(_sample_area(shape, jnp.asarray(u))[0])


@pytest.mark.parametrize("name", BOUNDED)
def test_bounding_sphere_contains_the_shape_and_is_not_loose(name):
    shape = SHAPES[name]
    center, radius = shape.bounding_sphere()
    assert jnp.shape(center) == (3,) and jnp.shape(radius) == ()
    assert center.dtype == jnp.float64 and jnp.asarray(radius).dtype == jnp.float64
    r = np.linalg.norm(surface_points(shape, 4000) - np.asarray(center), axis=-1)
    # contains: 1e-12 relative slack for the rounding of the sampled points; not loose: the
    # farthest of 4000 samples is well within a factor 2 of the radius (these bounds are the
    # exact smallest spheres, and the samples come within a few percent of their rims)
    assert r.max() <= float(radius) * (1.0 + 1e-12)
    assert r.max() >= 0.5 * float(radius)


def test_plane_bounding_sphere_is_unbounded():
    center, radius = SHAPES["plane"].bounding_sphere()
    np.testing.assert_array_equal(np.asarray(center), [0.0, -1.0, 0.2])
    assert np.isinf(float(radius))


def test_bounding_sphere_traces_under_jit():
    c, r = jax.jit(lambda s: s.bounding_sphere())(SHAPES["box"])
    c0, r0 = SHAPES["box"].bounding_sphere()
    np.testing.assert_allclose(np.asarray(c), np.asarray(c0), rtol=0, atol=1e-15)
    np.testing.assert_allclose(float(r), float(r0), rtol=1e-15)


class _Minimal(AbstractShape):
    """A plugin shape that implements only the abstract methods."""

    def intersect(self, origin, direction, t_min):
        raise NotImplementedError

    def sample_area(self, u):
        raise NotImplementedError

    def area(self):
        return 1.0


@pytest.mark.parametrize("method, args", [("bounding_sphere", ())])
def test_defaults_refuse_with_type_error(method, args):
    with pytest.raises(TypeError, match="shape _Minimal has no level function: it cannot be "
                                        "placed in a curved spacetime"):
        getattr(_Minimal(), method)(*args)
