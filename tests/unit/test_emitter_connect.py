"""The two-point problem toward an area emitter (geodesic.rendering._emitter_connect): the flat limit
against the straight segment and Kajiya's geometry term, and Schwarzschild (M = 1) against
independent traces of the converged direction and finite differences of the traced map.

Conventions: G = c = M = 1; shapes in the world frame of geodesic.rays._stops.world_position.
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np

import scenes
from geodesic.ode import IntegratorSettings
from geodesic.rays._stops import SHAPE_STATUS_BASE, Stops, world_position
from geodesic.rays._trace import RENDER_TRACE_SETTINGS
from geodesic.rendering._connect import launch_beams, straight_line_to, trace_launch
from geodesic.rendering._emitter_connect import connect_to_emitter, tangent_plane_jacobian
from geodesic.rendering._next_event import side_normal
from geodesic.rendering._surfaces import observer_tetrad
from geodesic.runtime._padding import padded_call

#: tight tolerances (in this process): the flat limit is asked for to 1e-8
SETTINGS = dataclasses.replace(
    RENDER_TRACE_SETTINGS,
    threads=1,
    parallel="threads",
    integrator=IntegratorSettings(rtol=1e-11, atol=1e-13),
)


def _scene(scale):
    """A square emitter of side 2 scale facing -z at height 6 scale above a point on the
    world's x axis, x = 10 scale; a Schwarzschild hole of mass 1 at the origin."""
    return scenes.load(
        {
            "spacetime": {"type": "schwarzschild"},
            "camera": {
                "type": "pinhole",
                "position": [30.0 * scale, "80 deg", "0 deg"],
                "frame": "static",
                "look_at": "center",
                "width": 4,
                "height": 4,
            },
            "sky": {"type": "constant", "radiance": [0.0, 0.0, 0.0]},
            "render": {"spp": 1, "escape_radius": 100.0 * scale},
            "shapes": [
                {
                    "type": "rectangle",
                    "to_world": [
                        {"translate": [10.0 * scale, 0.0, 6.0 * scale]},
                        {"rotate": {"axis": [1, 0, 0], "angle": "180 deg"}},
                        {"scale": [scale, scale, scale]},
                    ],
                    "bsdf": {"type": "lambertian", "reflectance": [0.5] * 3},
                    "emitter": {"type": "area", "radiance": [1.0, 1.0, 1.0]},
                }
            ],
        }
    )


def _vertices(scene, scale, n, seed):
    """n static points in the plane z = 0 near (10 scale, 0, 0) (upward normal), in the
    chart, with their static tetrads and tetrad-frame normals (+z), and points y uniform on
    the emitter with its normal."""
    metric = scene.spacetime
    rng = np.random.default_rng(seed)
    world = np.stack([rng.uniform(7, 13, n), rng.uniform(-3, 3, n), np.zeros(n)], -1) * scale
    r = np.linalg.norm(world, axis=1)
    x_up = np.stack(
        [
            np.zeros(n),
            r,
            np.arccos(world[:, 2] / r),
            np.mod(np.arctan2(world[:, 1], world[:, 0]), 2 * np.pi),
        ],
        -1,
    )
    np.testing.assert_allclose(
        np.asarray(world_position(metric, jnp.asarray(x_up))), world, rtol=1e-12, atol=1e-12 * scale
    )
    tetrad = np.asarray(observer_tetrad(metric, jnp.asarray(x_up), jnp.zeros(n)))
    normal = np.tile([0.0, -1.0, 0.0], (n, 1))  # -theta-hat: world +z on the equator
    wo = normal.copy()
    shape = scene.objects[0].shape
    y, y_normal, _ = (np.asarray(a) for a in shape.sample_area(rng.uniform(0, 1, (n, 2))))
    return (
        metric,
        (x_up, tetrad, normal, side_normal(normal, normal, wo), np.zeros(n), np.zeros(n)),
        world,
        y,
        y_normal,
    )


def _solve(scene, vertices, y, y_normal):
    stops = Stops(
        r_escape=float(scene.settings.escape_radius), shapes=tuple(o.shape for o in scene.objects)
    )
    status = np.full(y.shape[0], SHAPE_STATUS_BASE)
    return connect_to_emitter(
        scene.spacetime, *vertices, y, y_normal, status, stops, SETTINGS, "jax"
    ), stops


def test_flat_limit_is_the_straight_segment_and_kajiyas_geometry_term():
    """With the hole 1e-9 of the scene's size (bending ~4 M / b ~ 1e-9 rad), P(x, y)
    converges to the straight segment at the first trace: its direction is the world line's
    to 1e-8 rad, the hit is y to 1e-8 of the distance (Newton's tolerance), and |det J|
    (world area per steradian at x) is D^2 / cos(theta_y) to 1e-7 relative (deviation
    vectors ride outside the step control: as good as the ray's steps at rtol 1e-11)."""
    scale = 1e9
    scene = _scene(scale)
    metric, vertices, _, y, y_normal = _vertices(scene, scale, 8, seed=1)
    found, _ = _solve(scene, vertices, y, y_normal)
    assert found.converged.all(), found.iterations
    assert found.iterations.max() == 1  # the straight line is within the tolerance
    # the ray starts 1e-7 (1 + r) off the surface (leave_surface), 3e-7 of D^2 here
    x_new = padded_call(
        lambda *a: launch_beams(metric, *a)[0], *vertices[:3], *vertices[4:], found.w
    )
    d = y - np.asarray(world_position(metric, jnp.asarray(x_new)))
    distance = np.linalg.norm(d, axis=1)
    hit = np.asarray(world_position(metric, jnp.asarray(found.x_up)))
    np.testing.assert_allclose(np.linalg.norm(hit - y, axis=1) / distance, 0.0, atol=1e-8)
    cos_y = np.abs(np.sum(d * y_normal, axis=1)) / distance
    np.testing.assert_allclose(found.det, distance**2 / cos_y, rtol=1e-7)
    # read in the frame at the launch point, as the disk's flat-limit test does
    tetrad_new = np.asarray(observer_tetrad(metric, jnp.asarray(x_new), jnp.zeros(8)))
    line = padded_call(lambda *a: straight_line_to(metric, *a), x_new, tetrad_new, y)
    angle = np.linalg.norm(np.cross(line, found.w), axis=1)
    assert angle.max() < 1e-8, angle


def test_a_point_behind_the_vertexs_surface_is_not_attempted():
    """P gives up at once (no trace) when the straight line to y leaves x's surface on the
    other side than wo: here the side normal is turned down, away from the emitter."""
    scene = _scene(1.0)
    metric, vertices, _, y, y_normal = _vertices(scene, 1.0, 4, seed=2)
    x_up, tetrad, normal, side, level, omega = vertices
    found, _ = _solve(scene, (x_up, tetrad, normal, -side, level, omega), y, y_normal)
    assert not found.converged.any()
    assert (found.iterations == 0).all()


def test_schwarzschild_connection_hits_y_and_its_jacobian_is_the_traced_maps():
    """M = 1, the emitter 6 M above points 7-13 M from the hole (bending of order 0.1 rad):
    an independent trace of the converged direction (rays, not the Newton beams) meets the
    emitter within 1e-7 M of y (Newton's tolerance: 1e-8 of the distance, ~6 M), and
    |det J| matches central finite differences of the traced map (rays at w +- h t_i,
    h = 1e-5, their hits projected on y's plane) to 1e-5 relative (truncation O(h^2) ~
    1e-10, the traces' noise ~1e-11 M / h ~ 1e-6)."""
    scene = _scene(1.0)
    metric, vertices, world, y, y_normal = _vertices(scene, 1.0, 6, seed=3)
    found, stops = _solve(scene, vertices, y, y_normal)
    assert found.converged.sum() >= 5, found.iterations
    ok = np.flatnonzero(found.converged)
    sub = tuple(np.asarray(a)[ok] for a in vertices)
    x_up, tetrad, normal, _, level, omega = sub
    rays = dataclasses.replace(SETTINGS, beams=False)
    hits = trace_launch(metric, x_up, tetrad, normal, level, omega, found.w[ok], stops, rays, "jax")
    assert (np.asarray(hits.status) == SHAPE_STATUS_BASE).all()
    hit = np.asarray(world_position(metric, jnp.asarray(hits.x_up)))
    np.testing.assert_allclose(hit, y[ok], rtol=0, atol=1e-7)
    _, _, t_1, t_2 = padded_call(
        lambda *a: tangent_plane_jacobian(metric, *a),
        hits.x_up,
        hits.p_down,
        hits.dx_up,
        y_normal[ok],
    )
    _, _, _, a_1, a_2 = padded_call(
        lambda *a: launch_beams(metric, *a), *sub[:3], level, omega, found.w[ok]
    )
    h = 1e-5
    columns = []
    for axis in (a_1, a_2):
        ends = []
        for sign in (1.0, -1.0):
            w = found.w[ok] + sign * h * axis
            w /= np.linalg.norm(w, axis=1, keepdims=True)
            end = trace_launch(metric, x_up, tetrad, normal, level, omega, w, stops, rays, "jax")
            ends.append(np.asarray(world_position(metric, jnp.asarray(end.x_up))))
        columns.append((ends[0] - ends[1]) / (2 * h))
    # the ends lie on the (flat) emitter: their differences are in its plane already
    jac = np.stack([[np.sum(c * t, axis=1) for c in columns] for t in (t_1, t_2)])
    det_fd = np.abs(jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0])
    np.testing.assert_allclose(found.det[ok], det_fd, rtol=1e-5)


def test_an_occluded_point_is_out_of_the_class():
    """A second, opaque rectangle between the vertices and the emitter blocks every
    connection: P converges for none (occlusion is part of the class)."""
    scale = 1.0
    scene = _scene(scale)
    tree = scene.source
    tree["shapes"].append(
        {
            "type": "rectangle",
            "to_world": [{"translate": [10.0, 0.0, 3.0]}, {"scale": [20.0, 20.0, 20.0]}],
            "bsdf": {"type": "lambertian", "reflectance": [0.5] * 3},
        }
    )
    blocked = scenes.load(tree)
    metric, vertices, _, y, y_normal = _vertices(blocked, scale, 4, seed=4)
    found, _ = _solve(blocked, vertices, y, y_normal)
    assert not found.converged.any()
    assert (found.iterations >= 1).all()
