"""Load-time rules across sections: nothing in a scene is silently dropped.

The readers (:mod:`scenes._loader`, :mod:`scenes._build`) check each table on its own;
:func:`check_scene` checks the built :class:`geodesic.Scene` as a whole, after everything is
read, and raises a :class:`scenes._errors.SceneError` naming the key path for a combination
that the renderer would crash on, render meaninglessly, or ignore:

* a black hole's ``mass`` is 1 (the camera and the renderer measure lengths in M);
* the black-hole camera is outside the horizon (r > r_+ in ``camera.position``), a "static"
  camera outside the ergoregion, a "circular-orbit" camera where that orbit exists
  (``camera.frame``);
* a [disk] needs a black hole (flat space: refused by the loader itself);
* [[shapes]] around a black hole are bounded and their surfaces lie outside r = 2 M, off the
  horizon and out of Kerr's ergoregion: the shape's ``bounding_sphere()`` lies outside
  r = 2 M, or (a shell around the hole) its ``distance_bound`` at the hole exceeds 2 M; they
  are traced on jax only; a wormhole's shapes stay outside its throat (upper universe);
* a [render] key that the spacetime's renderer never reads is left at its default;
* ``render.color = "spectral"`` is for flat scenes and black holes without a [disk].

The camera's own rules (which frames, keys and units each spacetime's camera takes; no thin
lens in curved space) are checked where the ``[camera]`` table is built for the spacetime
(``scenes/cameras/_camera.py``); the camera type no longer depends on the spacetime.

Lengths near a hole are in M (G = c = M = 1); a shape's world position is
r (sin theta cos phi, sin theta sin phi, cos theta) in the hole's Boyer-Lindquist chart.
"""

from __future__ import annotations

import math

import numpy as np

from geodesic import RenderSettings
from metrics import photon_orbit_radius

from ._toml_lines import dump_value
from .cameras._camera import spacetime_setting

#: shapes near a hole stay outside r = SHAPE_MIN_RADIUS M: off the horizon and out of the
#: ergoregion (r_ergo <= 2 M), where the static observers a surface scatters in exist
SHAPE_MIN_RADIUS = 2.0

#: [render] keys each renderer never reads: (key, what it is for). Left out on purpose:
#: ``backend`` in flat scenes (documented as having no effect there), ``max_depth`` and
#: ``rr_depth`` in curved scenes (the black-hole path loop reads them when there are shapes),
#: ``tile_size`` (the order of the work only) and ``escape_radius`` on the wormhole fast path.
_CURVED_ONLY = "curved spacetimes only (black holes, wormholes); flat space traces straight lines"
_WORMHOLES_ONLY = "wormhole spacetimes only"
_DISK_ONLY = "disk crossings around a black hole only"
_NO_BOUNCES = "path-traced scenes only: the wormhole renderer writes no bounce.k channels"
_CURVED_NEE_ONLY = (
    "black holes only (next-event estimation toward the disk and the "
    "emitting shapes); the flat path tracer always combines NEE with BSDF "
    "sampling"
)
_IGNORED_RENDER_KEYS = {
    "flat": (
        ("beams", _CURVED_ONLY),
        ("beam_radius_pixels", _CURVED_ONLY),
        ("escape_radius", _CURVED_ONLY),
        ("max_crossings", _DISK_ONLY),
        ("wormhole_fast_path", _WORMHOLES_ONLY),
        ("light_sampling", _CURVED_NEE_ONLY),
    ),
    "black_hole": (("wormhole_fast_path", _WORMHOLES_ONLY),),
    "wormhole": (
        ("max_crossings", _DISK_ONLY + ": a wormhole has no disk"),
        ("bounce_channels", _NO_BOUNCES),
        ("light_sampling", _CURVED_NEE_ONLY + ": a wormhole has no disk"),
    ),
}


def _g(x) -> str:
    return f"{float(x):.6g}"


def _kind(spacetime) -> str:
    """ "flat", "black_hole", "wormhole" or "curved" (the camera's classification)."""
    setting = spacetime_setting(spacetime)
    return "curved" if setting == "other" else setting


def _spacetime_name(scene) -> str:
    return str(scene.source.get("spacetime", {}).get("type", "minkowski"))


def _differs(value, default) -> bool:
    """Whether a (concrete) parameter value is not its default."""
    if isinstance(value, str) or isinstance(default, str) or value is None or default is None:
        return value != default
    try:
        return not np.array_equal(
            np.asarray(value, dtype=np.float64), np.asarray(default, dtype=np.float64)
        )
    except (TypeError, ValueError):
        return value != default


# --- the camera ----------------------------------------------------------------------------


def _check_black_hole_mass(scene, ctx):
    mass = float(getattr(scene.spacetime, "mass", 1.0))
    if mass != 1.0:
        raise ctx.error(
            ("spacetime", "mass"),
            found=scene.source["spacetime"].get("mass", mass),
            expected="1 (lengths near a black hole are in M: G = c = M = 1)",
            reason="the camera places its beams as if M = 1, so they would not be "
            "light rays of this metric: set mass = 1 and give every length (r in "
            "camera.position, disk radii, shapes) in units of M",
        )


def _kerr_speed(r, theta, a, frame):
    """The unclipped speed of a "static" or "circular-orbit" camera relative to the ZAMO
    (DNGR A.7): |beta| >= 1 where no such observer exists."""
    sin_t, cos_t = math.sin(theta), math.cos(theta)
    delta = r * r - 2.0 * r + a * a
    rho = math.sqrt(r * r + (a * cos_t) ** 2)
    sigma = math.sqrt((r * r + a * a) ** 2 - a * a * delta * sin_t**2)
    alpha = rho * math.sqrt(max(delta, 0.0)) / sigma
    omega = 2.0 * a * r / sigma**2
    varpi = sigma * sin_t / rho
    if alpha <= 0.0:
        return math.inf
    if frame == "static":
        return abs(varpi * omega / alpha)
    return abs(varpi / alpha * (1.0 / (a + r**1.5) - omega))


def _check_black_hole_camera(scene, ctx):
    camera, metric = scene.camera, scene.spacetime
    if getattr(camera, "chart", None) != "boyer_lindquist" or not hasattr(camera, "r"):
        return
    r, theta = float(camera.r), float(camera.theta)
    spin = float(getattr(metric, "spin", 0.0))
    r_plus = float(metric.horizon_radius())
    found = scene.source.get("camera", {}).get("position", [r, theta, float(camera.phi)])
    if r <= r_plus:
        raise ctx.error(
            ("camera", "position"),
            found=found,
            expected=f"r > r_+ = {_g(r_plus)} M, outside the event horizon "
            f"(a/M = {_g(spin)}), in position = [r, theta, phi]",
            reason=f"the camera is inside the horizon of this hole, r_+ = M (1 + "
            f"sqrt(1 - a^2)) = {_g(r_plus)} M, where its ZAMO frame does not exist "
            f"(every observer falls inward), r = {_g(r)} M: place it at r > {_g(r_plus)} M",
        )
    frame = str(camera.frame)
    where = f"r = {_g(r)} M, theta = {_g(math.degrees(theta))} deg"
    if frame == "static":
        r_ergo = 1.0 + math.sqrt(max(1.0 - (spin * math.cos(theta)) ** 2, 0.0))
        if r <= r_ergo:
            raise ctx.error(
                ("camera", "frame"),
                found=frame,
                expected=f'frame "zamo" at {where}',
                reason="static observers do not exist inside the ergoregion "
                f"(r <= M (1 + sqrt(1 - a^2 cos^2 theta)) = {_g(r_ergo)} M here, "
                'where g_tt >= 0): use frame = "zamo", or move the camera out to '
                f"r > {_g(r_ergo)} M",
            )
    elif frame == "circular-orbit" and _kerr_speed(r, theta, spin, frame) >= 1.0:
        raise ctx.error(
            ("camera", "frame"),
            found=frame,
            expected=f'frame "zamo" at {where}',
            reason="no circular orbit exists here: it would move at or above the "
            "speed of light relative to the ZAMO (on the equator: inside the prograde "
            f"photon orbit, r_ph = {_g(photon_orbit_radius(spin))} M): use frame = "
            '"zamo", or move the camera out',
        )


# --- disk, shapes, render --------------------------------------------------------------------


def _check_disk(scene, ctx, kind):
    if scene.disk is not None and kind != "black_hole":
        raise ctx.error(
            ("disk",),
            reason='an accretion disk needs a black-hole spacetime '
            '([spacetime] type = "kerr" or "schwarzschild"); a '
            f'"{_spacetime_name(scene)}" spacetime has none, and the renderer would '
            "drop it: remove [disk]",
        )


def _bounding_sphere(obj, index, ctx):
    method = getattr(obj.shape, "bounding_sphere", None)
    type_name = getattr(type(obj.shape), "type_name", type(obj.shape).__name__)
    try:
        if method is None:
            raise NotImplementedError("no bounding_sphere()")
        center, radius = method()
        center = np.asarray(center, dtype=np.float64).reshape(3)
        radius = float(radius)
    except (NotImplementedError, TypeError, ValueError) as error:
        # AbstractShape's default bounding_sphere raises TypeError: no level-set interface
        raise ctx.error(
            ("shapes", index),
            expected="a shape with a bounding sphere",
            reason=f'a "{type_name}" shape cannot be placed in a curved spacetime '
            f"(bounding_sphere(): {error or type(error).__name__}): remove it, or "
            "use a sphere, rectangle, disk or box",
        ) from None
    return center, radius, type_name


def _distance_from_hole(shape) -> float:
    """The shape's ``distance_bound`` at the world origin (the hole): a lower bound on how
    near its surface comes to r = 0 (0 where the shape has none)."""
    method = getattr(shape, "distance_bound", None)
    if method is None:
        return 0.0
    try:
        bound = float(np.asarray(method(np.zeros((1, 3))), dtype=np.float64).reshape(-1)[0])
    except (NotImplementedError, TypeError, ValueError):
        return 0.0
    return bound if math.isfinite(bound) else 0.0


def _check_shapes(scene, ctx, kind):
    if not scene.objects or kind == "flat":
        return
    if kind == "wormhole":
        _check_wormhole_shapes(scene, ctx)
        return
    mass = float(getattr(scene.spacetime, "mass", 1.0))
    limit = SHAPE_MIN_RADIUS * mass
    for index, obj in enumerate(scene.objects):
        center, radius, type_name = _bounding_sphere(obj, index, ctx)
        expected = (
            f"a shape whose surface stays outside r = {_g(SHAPE_MIN_RADIUS)} M (its "
            f"bounding sphere outside r = {_g(SHAPE_MIN_RADIUS)} M, or, for a shell "
            f"around the hole, its distance_bound from r = 0 above "
            f"{_g(SHAPE_MIN_RADIUS)} M)"
        )
        if not math.isfinite(radius) or not np.all(np.isfinite(center)):
            raise ctx.error(
                ("shapes", index),
                expected=expected,
                reason=f'an unbounded "{type_name}" shape reaches the horizon of a '
                "curved spacetime: use a bounded shape (rectangle, disk, sphere, "
                f"box) outside r = {_g(SHAPE_MIN_RADIUS)} M",
            )
        distance = float(np.linalg.norm(center))
        # the nearest the surface may come to the hole: outside the bounding sphere, or (a
        # shell around the hole) the shape's own lower bound on its distance from r = 0
        reach = max(distance - radius, _distance_from_hole(obj.shape), 0.0)
        if reach <= limit:
            raise ctx.error(
                ("shapes", index),
                expected=expected,
                reason=f"the shape reaches r = {_g(reach / mass)} M (bounding sphere: "
                f"centre at r = {_g(distance / mass)} M, radius {_g(radius / mass)} M) "
                f"and must stay outside r = {_g(SHAPE_MIN_RADIUS)} M: off the horizon "
                "and out of the ergoregion, where the static observers whose frame a "
                "surface scatters in do not exist; move it out or make it smaller",
            )
    _check_shape_frames(scene, ctx)
    if scene.settings.backend != "jax":
        raise ctx.error(
            ("render", "backend"),
            found=scene.settings.backend,
            expected='"jax" in a curved scene with [[shapes]]',
            reason="shapes in a curved spacetime are traced on jax only for now: "
            'set render.backend = "jax", or remove the [[shapes]]',
        )


def _check_shape_frames(scene, ctx):
    """A rotating rest frame u ~ d_t + Omega d_phi must be timelike on the whole surface
    (g_tt + 2 Omega g_tphi + Omega^2 g_phiphi < 0), checked on a 32 x 32 grid of the shape's
    area samples: beyond that the surface would move faster than light."""
    grid = np.stack(
        np.meshgrid(np.linspace(0.0, 1.0, 32), np.linspace(0.0, 1.0, 32)), axis=-1
    ).reshape(-1, 2) * (1 - 1e-9)
    for index, obj in enumerate(scene.objects):
        omega = float(obj.angular_velocity)
        if omega == 0.0:
            continue
        world = np.asarray(obj.shape.sample_area(grid)[0], dtype=np.float64)
        r = np.linalg.norm(world, axis=-1)
        x_up = np.stack(
            [
                np.zeros_like(r),
                r,
                np.arccos(np.clip(world[:, 2] / r, -1, 1)),
                np.arctan2(world[:, 1], world[:, 0]),
            ],
            axis=-1,
        )
        g_dd = np.asarray(scene.spacetime.g_dd(x_up))
        norm2 = g_dd[:, 0, 0] + 2 * omega * g_dd[:, 0, 3] + omega**2 * g_dd[:, 3, 3]
        if np.any(norm2 >= 0):
            worst = int(np.argmax(norm2))
            raise ctx.error(
                ("shapes", index, "frame"),
                found=omega,
                expected="a rest frame slower than light over the whole surface",
                reason=f"rotating at d phi/dt = {_g(omega)} the surface at r = "
                f"{_g(r[worst])} M would move faster than light: use a smaller "
                "angular velocity or a smaller shape",
            )


def _check_wormhole_shapes(scene, ctx):
    """A wormhole's shapes live in its upper universe (l > 0), placed at areal radius r(l)
    (geodesic.rays._stops.world_position): each surface must stay outside the throat, r > r(0)."""
    throat = float(np.asarray(scene.spacetime.radius(np.zeros((1, 4)))).reshape(-1)[0])
    for index, obj in enumerate(scene.objects):
        center, radius, type_name = _bounding_sphere(obj, index, ctx)
        reach = max(float(np.linalg.norm(center)) - radius, _distance_from_hole(obj.shape), 0.0)
        if not math.isfinite(radius) or reach <= throat:
            raise ctx.error(
                ("shapes", index),
                expected=f"a bounded shape whose surface stays outside the throat "
                f"(areal radius r > {_g(throat)}, in the upper universe l > 0)",
                reason=f'the "{type_name}" shape reaches r = {_g(reach)} (the throat '
                f"is at r = {_g(throat)}): move it out or make it smaller",
            )
    if scene.settings.backend != "jax":
        raise ctx.error(
            ("render", "backend"),
            found=scene.settings.backend,
            expected='"jax" in a curved scene with [[shapes]]',
            reason="shapes in a curved spacetime are traced on jax only for now: "
            'set render.backend = "jax", or remove the [[shapes]]',
        )


def _check_render(scene, ctx, kind):
    defaults = RenderSettings()
    if kind == "black_hole" and scene.settings.light_sampling == "nee":
        emitters = any(obj.emitter is not None for obj in scene.objects)
        if scene.disk is None and not emitters:
            raise ctx.error(
                ("render", "light_sampling"),
                found="nee",
                expected='"bsdf" in a scene without a [disk] or an emitting shape',
                reason="next-event estimation samples the accretion disk and the "
                "shapes' emitters: add one, or set "
                'render.light_sampling = "bsdf"',
            )
        if scene.settings.color == "spectral":
            raise ctx.error(
                ("render", "light_sampling"),
                found="nee",
                expected='"bsdf" with render.color = "spectral"',
                reason="next-event estimation in curved space is RGB only for "
                'now: set render.light_sampling = "bsdf", or render.color = '
                '"rgb"',
            )
    for key, applies in _IGNORED_RENDER_KEYS.get(kind, ()):
        if kind == "wormhole" and scene.objects and key == "bounce_channels":
            continue  # with shapes a wormhole scene is path traced: it has bounces
        value = getattr(scene.settings, key, None)
        default = getattr(defaults, key, None)
        if _differs(value, default):
            raise ctx.error(
                ("render", key),
                found=value,
                expected=f"its default {dump_value(default)} for [spacetime] "
                f'type = "{_spacetime_name(scene)}"',
                reason=f"render.{key} applies to {applies}: this value would be "
                f"ignored; remove render.{key}",
            )


def _check_spectral(scene, ctx, kind):
    """Spectral transport (scenes/_spectral_scene.py) is built for flat scenes and black holes:
    a wormhole's two skies and the disk have no spectra."""
    if scene.settings.color == "spectral":
        if kind == "wormhole":
            raise ctx.error(
                ("render", "color"),
                found="spectral",
                expected='"rgb" in a wormhole spacetime',
                reason="spectral transport is built for flat scenes and black holes "
                "(two skies are not upsampled)",
            )
        if scene.disk is not None:
            raise ctx.error(
                ("render", "color"),
                found="spectral",
                expected='"rgb" in a scene with a [disk]',
                reason="the accretion disk has no spectral shading yet",
            )


def check_scene(scene, ctx) -> None:
    """Raise a :class:`SceneError` (through ``ctx.error``) for the first rule ``scene``
    breaks (module docstring); return None when it keeps them all."""
    kind = _kind(scene.spacetime)
    if kind == "black_hole":
        _check_black_hole_mass(scene, ctx)
        _check_black_hole_camera(scene, ctx)
    _check_disk(scene, ctx, kind)
    _check_shapes(scene, ctx, kind)
    _check_render(scene, ctx, kind)
    _check_spectral(scene, ctx, kind)
