"""The flat cameras that the ``[camera]`` projections build besides the pinhole: the thin lens
(depth of field) and the full-sky camera, against the geometry of their definitions.

Independent numbers: the thin-lens circle of confusion of a point at distance z when the plane
at z_f is in focus, a lens of radius R (aperture diameter A = 2R): A |z - z_f| / (z z_f) in
film units at unit distance (similar triangles through the lens rim; Cook, Porter & Carpenter
1984; PBRT 4th ed. eq. 5.5 with the film at unit distance), W / (2 tan(fov / 2)) pixels per
film unit; the equirectangular map of the full sky (4 pi sr).
"""

import math

import jax.numpy as jnp
import numpy as np
import pytest

import geodesic
import scenes
from scenes.bsdfs._sampling import square_to_concentric_disk as concentric_disc
from scenes.cameras import FlatEquirectangularCamera, PinholeCamera, ThinLensCamera
from scenes.cameras._thin_lens import LENS_DIMENSION

FOV = math.radians(50.0)
WIDTH, HEIGHT = 64, 48


def _lens(aperture=0.2, focus=4.0):
    return ThinLensCamera(
        position=jnp.asarray([0.5, -1.0, 6.0]),
        look_at=jnp.asarray([0.0, 0.5, 0.0]),
        up=jnp.asarray([0.0, 1.0, 0.0]),
        fov=FOV,
        width=WIDTH,
        height=HEIGHT,
        aperture=aperture,
        focus_distance=focus,
    )


def _forward(camera):
    position = np.asarray(camera.position, dtype=np.float64)
    forward = np.asarray(camera.look_at, dtype=np.float64) - position
    return position, forward / np.linalg.norm(forward)


def _at_depth(origin, direction, position, forward, depth):
    """Where rays (origin, direction) cross the plane at ``depth`` along ``forward``."""
    t = (depth - (origin - position) @ forward) / (direction @ forward)
    return origin + t[..., None] * direction


def _lens_samples(n, seed=3):
    return np.random.default_rng(seed).random((n, 2))


def test_concentric_map_fills_the_unit_disc_uniformly():
    u = _lens_samples(200_000, seed=1)
    p = np.asarray(concentric_disc(jnp.asarray(u)))
    radius = np.hypot(p[:, 0], p[:, 1])
    assert radius.max() <= 1.0 + 1e-15
    # uniform on the disc: P(r < s) = s^2, and the mean is the centre
    for s in (0.25, 0.5, 0.75):
        assert abs(np.mean(radius < s) - s * s) < 4e-3
    np.testing.assert_allclose(p.mean(axis=0), 0.0, atol=4e-3)
    # the square's edge is the rim; its centre the disc's
    edge = np.asarray(concentric_disc(jnp.asarray([[0.0, 0.3], [0.7, 0.0], [0.5, 0.5]])))
    np.testing.assert_allclose(np.hypot(edge[:2, 0], edge[:2, 1]), 1.0, rtol=1e-15)
    np.testing.assert_array_equal(edge[2], [0.0, 0.0])


def test_aperture_zero_is_the_pinhole_bit_for_bit():
    pinhole = PinholeCamera(
        position=jnp.asarray([0.5, -1.0, 6.0]),
        look_at=jnp.asarray([0.0, 0.5, 0.0]),
        up=jnp.asarray([0.0, 1.0, 0.0]),
        fov=FOV,
        width=WIDTH,
        height=HEIGHT,
    )
    lens = _lens(aperture=0.0)
    xy = jnp.asarray(np.random.default_rng(0).random((500, 2)) * [WIDTH, HEIGHT])
    u = jnp.asarray(_lens_samples(500))
    for got, want in zip(lens.generate_lens_rays(xy, u), pinhole.generate_rays(xy)):
        np.testing.assert_array_equal(np.asarray(got), np.asarray(want))
    for got, want in zip(_lens().generate_rays(xy), pinhole.generate_rays(xy)):  # lens centre
        np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


def test_the_plane_in_focus_is_sharp():
    camera = _lens(aperture=0.3, focus=4.0)
    position, forward = _forward(camera)
    u = jnp.asarray(_lens_samples(64))
    for film in ([32.0, 24.0], [3.5, 40.25], [61.0, 2.0]):
        xy = jnp.broadcast_to(jnp.asarray(film), (64, 2))
        origin, direction = (np.asarray(v) for v in camera.generate_lens_rays(xy, u))
        # every ray leaves the lens disc (radius 0.3, in the plane through the pinhole)
        np.testing.assert_allclose((origin - position) @ forward, 0.0, atol=1e-15)
        assert np.max(np.linalg.norm(origin - position, axis=-1)) <= 0.3 + 1e-15
        assert np.ptp(np.linalg.norm(origin - position, axis=-1)) > 0.1  # not all one point
        np.testing.assert_allclose(np.linalg.norm(direction, axis=-1), 1.0, rtol=1e-15)
        hits = _at_depth(origin, direction, position, forward, 4.0)
        assert np.max(np.abs(hits - hits[0])) < 1e-12
        # ... at the point the pinhole ray through the same film position reaches there
        o, d = (np.asarray(v) for v in camera.pinhole().generate_rays(xy[:1]))
        np.testing.assert_allclose(
            hits[0], _at_depth(o, d, position, forward, 4.0)[0], rtol=0, atol=1e-12
        )


@pytest.mark.parametrize("depth", [2.0, 3.0, 7.0, 25.0])
def test_a_point_off_the_plane_in_focus_blurs_to_the_thin_lens_circle(depth):
    aperture, focus = 0.25, 4.0
    camera = _lens(aperture=aperture, focus=focus)
    position, forward = _forward(camera)
    point = position + depth * forward  # on the axis: its sharp image is the film centre
    # lens samples on the rim of the disc (the square's edge under the concentric map)
    s = np.linspace(0.0, 1.0, 41)[:-1]
    rim = np.concatenate(
        [
            np.stack([s, np.zeros_like(s)], -1),
            np.stack([s, np.ones_like(s)], -1),
            np.stack([np.zeros_like(s), s], -1),
            np.stack([np.ones_like(s), s], -1),
        ]
    )
    rim = np.minimum(rim, 1.0 - 1e-16)
    # for each lens sample the map film position -> crossing of the plane at ``depth`` is
    # affine; solve it for the film position whose ray through that lens sample meets the point
    films = []
    base = np.array([[20.0, 20.0], [21.0, 20.0], [20.0, 21.0]])
    for u in rim:
        origin, direction = (
            np.asarray(v)
            for v in camera.generate_lens_rays(
                jnp.asarray(base), jnp.broadcast_to(jnp.asarray(u), (3, 2))
            )
        )
        q = _at_depth(origin, direction, position, forward, depth)
        jacobian = np.stack([q[1] - q[0], q[2] - q[0]], axis=-1)  # (3, 2)
        step, *_ = np.linalg.lstsq(jacobian, point - q[0], rcond=None)
        film = base[0] + step
        check_o, check_d = (
            np.asarray(v)[0]
            for v in camera.generate_lens_rays(jnp.asarray(film[None]), jnp.asarray(u[None]))
        )
        miss = np.linalg.norm(np.cross(point - check_o, check_d))
        assert miss < 1e-10 * depth
        films.append(film)
    # the film positions lie on a circle about the point's sharp image (the film centre) ...
    radius = np.linalg.norm(np.asarray(films) - [WIDTH / 2, HEIGHT / 2], axis=-1)
    # ... whose diameter is the thin-lens circle of confusion
    pixels_per_film_unit = WIDTH / (2.0 * math.tan(FOV / 2))
    diameter = 2.0 * aperture * abs(depth - focus) / (depth * focus) * pixels_per_film_unit
    np.testing.assert_allclose(2.0 * radius, diameter, rtol=1e-9)


def _cornell(camera_changes, size=8):
    return scenes.load(
        "cornell_box",
        overrides=[
            f"camera.width={size}",
            f"camera.height={size}",
            "render.spp=4",
            *camera_changes,
        ],
    )


def test_thin_lens_render_with_aperture_zero_equals_the_pinhole_render():
    pinhole = geodesic.render(_cornell([]))
    lens = _cornell(['camera.type="thin_lens"', "camera.aperture=0.0", "camera.focus_distance=3.9"])
    assert type(lens.camera) is ThinLensCamera
    zero = geodesic.render(lens)
    for name, channel in pinhole.channels.items():
        np.testing.assert_array_equal(zero.channels[name], channel, err_msg=name)
    wide = geodesic.render(
        _cornell(['camera.type="thin_lens"', "camera.aperture=0.3", "camera.focus_distance=1.0"])
    )
    assert np.all(np.isfinite(wide.rgb)) and not np.array_equal(wide.rgb, pinhole.rgb)
    assert LENS_DIMENSION > 2 + 8 * 1000  # far above the dimensions of any path


def test_full_sky_camera_looks_forward_at_the_centre_and_covers_the_sphere():
    camera = FlatEquirectangularCamera(
        position=jnp.asarray([1.0, 2.0, 3.0]),
        look_at=jnp.asarray([1.0, 2.0, 0.0]),
        up=jnp.asarray([0.0, 1.0, 0.0]),
        width=64,
        height=32,
    )
    xy = jnp.asarray([[32.0, 16.0], [32.0, 0.0], [48.0, 16.0], [0.0, 16.0], [16.0, 16.0]])
    origin, direction = (np.asarray(v) for v in camera.generate_rays(xy))
    np.testing.assert_array_equal(origin, np.tile([1.0, 2.0, 3.0], (5, 1)))
    # centre forward (-z), top row up (+y), three quarters across right (forward x up = +x),
    # the left edge behind (+z), a quarter across left (-x)
    np.testing.assert_allclose(
        direction, [[0, 0, -1], [0, 1, 0], [1, 0, 0], [0, 0, 1], [-1, 0, 0]], atol=1e-15
    )
    ys, xs = np.mgrid[0:32, 0:64]
    centres = jnp.asarray(np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], -1))
    assert float(jnp.sum(camera.pixel_solid_angle(centres))) == pytest.approx(
        4 * math.pi, rel=1e-12
    )
