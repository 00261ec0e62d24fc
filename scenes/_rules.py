"""Load-time rules across sections: nothing in a scene is silently dropped.

The readers of :mod:`scenes._loader` check each table on its own; :func:`check_scene` checks
the built :class:`geodesic.Scene` as a whole, after everything is read, and raises a
:class:`scenes._errors.SceneError` naming the key path for a combination that the renderer
would crash on, render meaninglessly, or ignore:

* the camera must be the spacetime's kind: a flat camera ("pinhole") in flat space, the
  black-hole camera ("kerr") around a Kerr or Schwarzschild hole, the wormhole camera
  ("wormhole") at a wormhole (``camera.type``);
* a black hole's ``mass`` is 1 (the camera and the renderer measure lengths in M);
  ``camera.spin`` is [spacetime]'s spin (or left out: it is copied from there);
* the black-hole camera is outside the horizon (``camera.r`` > r_+), a "static" camera
  outside the ergoregion, a "circular-orbit" camera where that orbit exists (``camera.frame``);
* a camera key that its other settings ignore is left at its default (``speed`` and
  ``direction`` need frame = "zamo", ``fov`` the pinhole projection, ``look_direction``
  look_at = "direction");
* a [disk] needs a black hole (flat space: refused by the loader itself);
* [[shapes]] around a black hole are bounded and their surfaces lie outside r = 2 M, off the
  horizon and out of Kerr's ergoregion: the shape's ``bounding_sphere()`` lies outside
  r = 2 M, or (a shell around the hole) its ``distance_bound`` at the hole exceeds 2 M; they
  are traced on jax only; a wormhole scene has no shapes yet;
* a [render] key that the spacetime's renderer never reads is left at its default.

Lengths near a hole are in M (G = c = M = 1); a shape's world position is
r (sin theta cos phi, sin theta sin phi, cos theta) in the hole's Boyer-Lindquist chart.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from geodesic._base import AbstractBeamCamera, AbstractCamera
from geodesic._scene import RenderSettings
from metrics import AbstractSphericalWormhole, Minkowski, photon_orbit_radius

from ._registry import lookup, names
from ._toml_lines import dump_value

#: the chart a camera must produce beams in, for each metric chart (the Kerr camera's
#: Boyer-Lindquist coordinates are Schwarzschild's at spin 0)
CAMERA_CHART = {"boyer_lindquist": "boyer_lindquist", "schwarzschild": "boyer_lindquist",
                "wormhole": "wormhole"}
#: the metric charts of black holes (a horizon, an equatorial disk)
BLACK_HOLE_CHARTS = ("boyer_lindquist", "schwarzschild")
#: what each camera chart is for, in messages
_CAMERA_FOR = {
    "boyer_lindquist": 'a black-hole spacetime ([spacetime] type = "kerr" or "schwarzschild")',
    "wormhole": 'a wormhole spacetime ([spacetime] type = "dneg_wormhole" or "ellis_wormhole")',
}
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
_IGNORED_RENDER_KEYS = {
    "flat": (("beams", _CURVED_ONLY), ("beam_radius_pixels", _CURVED_ONLY),
             ("escape_radius", _CURVED_ONLY), ("max_crossings", _DISK_ONLY),
             ("wormhole_fast_path", _WORMHOLES_ONLY)),
    "black_hole": (("wormhole_fast_path", _WORMHOLES_ONLY),),
    "wormhole": (("max_crossings", _DISK_ONLY + ": a wormhole has no disk"),
                 ("bounce_channels", _NO_BOUNCES)),
}


def _g(x) -> str:
    return f"{float(x):.6g}"


def _kind(spacetime) -> str:
    if spacetime is None or isinstance(spacetime, Minkowski):
        return "flat"
    if isinstance(spacetime, AbstractSphericalWormhole):
        return "wormhole"
    if getattr(spacetime, "chart", None) in BLACK_HOLE_CHARTS:
        return "black_hole"
    return "curved"


def _spacetime_name(scene) -> str:
    return str(scene.source.get("spacetime", {}).get("type", "minkowski"))


def _camera_names(flat: bool, chart: str | None = None) -> list[str]:
    """The registered camera types for flat space, or for beams in ``chart`` (names starting
    with "_", test-only plugins, last)."""
    out = []
    for name in sorted(names("camera"), key=lambda n: (n.startswith("_"), n)):
        cls = lookup("camera", name)
        beam = issubclass(cls, AbstractBeamCamera)
        if flat:
            fits = issubclass(cls, AbstractCamera) and not beam
        else:
            fits = beam and (chart is None or getattr(cls, "chart", None) == chart)
        if fits:
            out.append(name)
    return out


def _quoted(items) -> str:
    return " or ".join(f'"{item}"' for item in items) or "(none registered)"


def _default_of(cls, name):
    for field in dataclasses.fields(cls):
        if field.name == name:
            if field.default is not dataclasses.MISSING:
                return field.default
            if field.default_factory is not dataclasses.MISSING:
                return field.default_factory()
    return None


def _differs(value, default) -> bool:
    """Whether a (concrete) parameter value is not its default."""
    if isinstance(value, str) or isinstance(default, str) or value is None or default is None:
        return value != default
    try:
        return not np.array_equal(np.asarray(value, dtype=np.float64),
                                  np.asarray(default, dtype=np.float64))
    except (TypeError, ValueError):
        return value != default


# --- the camera ----------------------------------------------------------------------------

def _check_camera_type(scene, ctx, kind):
    camera, spacetime = scene.camera, scene.spacetime
    type_name = getattr(type(camera), "type_name", type(camera).__name__)
    st_name = _spacetime_name(scene)
    if kind == "flat":
        if isinstance(camera, AbstractBeamCamera):
            wanted = _camera_names(flat=True)
            used_for = _CAMERA_FOR.get(getattr(camera, "chart", None), "a curved spacetime")
            raise ctx.error(("camera", "type"), found=type_name,
                            expected=f"a flat-space camera type ({_quoted(wanted)}) for "
                            f'[spacetime] type = "{st_name}"',
                            reason=f'the "{type_name}" camera is for {used_for}; in flat space '
                            f"set [camera] type = {_quoted(wanted[:1])}, or change [spacetime]")
        return
    chart = CAMERA_CHART.get(getattr(spacetime, "chart", None))
    wanted = _camera_names(flat=False, chart=chart)
    fits = isinstance(camera, AbstractBeamCamera) and (
        chart is None or getattr(camera, "chart", None) == chart)
    if fits:
        return
    if isinstance(camera, AbstractBeamCamera):
        why = (f'the "{type_name}" camera is for '
               f'{_CAMERA_FOR.get(getattr(camera, "chart", None), "another spacetime")}')
    else:
        why = f'"{type_name}" is a flat-space camera, which cannot place beams in curved space'
    what = "black-hole" if kind == "black_hole" else "wormhole" if kind == "wormhole" else "beam"
    raise ctx.error(("camera", "type"), found=type_name,
                    expected=f"the {what} camera type {_quoted(wanted)} for [spacetime] "
                    f'type = "{st_name}"',
                    reason=f"{why}: set [camera] type = {_quoted(wanted[:1])}")


def _check_black_hole_mass(scene, ctx):
    mass = float(getattr(scene.spacetime, "mass", 1.0))
    if mass != 1.0:
        raise ctx.error(("spacetime", "mass"), found=scene.source["spacetime"].get("mass", mass),
                        expected="1 (lengths near a black hole are in M: G = c = M = 1)",
                        reason="the camera places its beams as if M = 1, so they would not be "
                        "light rays of this metric: set mass = 1 and give every length (camera.r, "
                        "disk radii, shapes) in units of M")


def _check_camera_spin(scene, ctx):
    given = scene.source.get("camera", {}).get("spin")
    spin = float(getattr(scene.spacetime, "spin", 0.0))
    if given is None or not isinstance(given, (int, float)) or isinstance(given, bool):
        return
    if float(given) not in (0.0, spin):  # 0: the default, written back by dump_scene
        raise ctx.error(("camera", "spin"), found=given,
                        expected=f"[spacetime]'s spin {_g(spin)} (or no camera.spin at all)",
                        reason="the camera takes the hole's spin from [spacetime], so this "
                        "value would be ignored: remove camera.spin or set [spacetime] spin")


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
    found_r = scene.source.get("camera", {}).get("r", r)
    if r <= r_plus:
        raise ctx.error(("camera", "r"), found=found_r,
                        expected=f"r > r_+ = {_g(r_plus)} M, outside the event horizon "
                        f"(a/M = {_g(spin)})",
                        reason=f"the camera is inside the horizon of this hole, r_+ = M (1 + "
                        f"sqrt(1 - a^2)) = {_g(r_plus)} M, where its ZAMO frame does not exist "
                        f"(every observer falls inward): place it at r > {_g(r_plus)} M")
    frame = str(camera.frame)
    where = f"r = {_g(r)} M, theta = {_g(math.degrees(theta))} deg"
    if frame == "static":
        r_ergo = 1.0 + math.sqrt(max(1.0 - (spin * math.cos(theta)) ** 2, 0.0))
        if r <= r_ergo:
            raise ctx.error(("camera", "frame"), found=frame,
                            expected=f'frame "zamo" at {where}',
                            reason="static observers do not exist inside the ergoregion "
                            f"(r <= M (1 + sqrt(1 - a^2 cos^2 theta)) = {_g(r_ergo)} M here, "
                            'where g_tt >= 0): use frame = "zamo", or move the camera out to '
                            f"r > {_g(r_ergo)} M")
    elif frame == "circular-orbit" and _kerr_speed(r, theta, spin, frame) >= 1.0:
        raise ctx.error(("camera", "frame"), found=frame,
                        expected=f'frame "zamo" at {where}',
                        reason="no circular orbit exists here: it would move at or above the "
                        "speed of light relative to the ZAMO (on the equator: inside the prograde "
                        f"photon orbit, r_ph = {_g(photon_orbit_radius(spin))} M): use frame = "
                        '"zamo", or move the camera out')


def _check_camera_keys(scene, ctx):
    """Camera parameters that the camera's other settings make it ignore: left at defaults."""
    camera = scene.camera
    if not isinstance(camera, AbstractBeamCamera) or not dataclasses.is_dataclass(camera):
        return
    cls = type(camera)
    field_names = {field.name for field in dataclasses.fields(cls)}
    frame, projection, look_at = (getattr(camera, key, None)
                                  for key in ("frame", "projection", "look_at"))
    rules = []
    if isinstance(frame, str) and frame != "zamo":
        applies = f'frame = "zamo" only (frame "{frame}" fixes the camera\'s velocity)'
        rules += [(key, applies, 'set frame = "zamo" to move the camera, or remove')
                  for key in ("speed", "direction")]
    if isinstance(projection, str) and projection != "pinhole":
        applies = f'projection = "pinhole" only (projection "{projection}" shows the full sky)'
        rules.append(("fov", applies, 'set projection = "pinhole", or remove'))
    if isinstance(look_at, str) and look_at == "center":
        applies = 'look_at = "direction" only (look_at = "center" looks at the hole or throat)'
        rules.append(("look_direction", applies, 'set look_at = "direction", or remove'))
    for key, applies, fix in rules:
        if key in field_names and _differs(getattr(camera, key), _default_of(cls, key)):
            raise ctx.error(("camera", key), found=scene.source.get("camera", {}).get(key),
                            expected=f"its default (camera.{key} applies to {applies})",
                            reason=f"this value would be ignored: {fix} camera.{key}")


# --- disk, shapes, render --------------------------------------------------------------------

def _check_disk(scene, ctx, kind):
    if scene.disk is not None and kind != "black_hole":
        raise ctx.error(("disk",), reason='an accretion disk needs a black-hole spacetime '
                        '([spacetime] type = "kerr" or "schwarzschild"); a '
                        f'"{_spacetime_name(scene)}" spacetime has none, and the renderer would '
                        "drop it: remove [disk]")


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
        raise ctx.error(("shapes", index), expected="a shape with a bounding sphere",
                        reason=f'a "{type_name}" shape cannot be placed in a curved spacetime '
                        f"(bounding_sphere(): {error or type(error).__name__}): remove it, or "
                        "use a sphere, rectangle, disk or box") from None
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
        raise ctx.error(("shapes",), expected="no [[shapes]] in a wormhole spacetime",
                        reason="shapes in a wormhole spacetime are not supported yet (the "
                        "renderer cannot place them yet): remove the [[shapes]] entries")
    mass = float(getattr(scene.spacetime, "mass", 1.0))
    limit = SHAPE_MIN_RADIUS * mass
    for index, obj in enumerate(scene.objects):
        center, radius, type_name = _bounding_sphere(obj, index, ctx)
        expected = (f"a shape whose surface stays outside r = {_g(SHAPE_MIN_RADIUS)} M (its "
                    f"bounding sphere outside r = {_g(SHAPE_MIN_RADIUS)} M, or, for a shell "
                    f"around the hole, its distance_bound from r = 0 above "
                    f"{_g(SHAPE_MIN_RADIUS)} M)")
        if not math.isfinite(radius) or not np.all(np.isfinite(center)):
            raise ctx.error(("shapes", index), expected=expected,
                            reason=f'an unbounded "{type_name}" shape reaches the horizon of a '
                            "curved spacetime: use a bounded shape (rectangle, disk, sphere, "
                            f"box) outside r = {_g(SHAPE_MIN_RADIUS)} M")
        distance = float(np.linalg.norm(center))
        # the nearest the surface may come to the hole: outside the bounding sphere, or (a
        # shell around the hole) the shape's own lower bound on its distance from r = 0
        reach = max(distance - radius, _distance_from_hole(obj.shape), 0.0)
        if reach <= limit:
            raise ctx.error(("shapes", index), expected=expected,
                            reason=f"the shape reaches r = {_g(reach / mass)} M (bounding sphere: "
                            f"centre at r = {_g(distance / mass)} M, radius {_g(radius / mass)} M) "
                            f"and must stay outside r = {_g(SHAPE_MIN_RADIUS)} M: off the horizon "
                            "and out of the ergoregion, where the static observers whose frame a "
                            "surface scatters in do not exist; move it out or make it smaller")
    if scene.settings.backend != "jax":
        raise ctx.error(("render", "backend"), found=scene.settings.backend,
                        expected='"jax" in a curved scene with [[shapes]]',
                        reason="shapes in a curved spacetime are traced on jax only for now: "
                        'set render.backend = "jax", or remove the [[shapes]]')


def _check_render(scene, ctx, kind):
    defaults = RenderSettings()
    for key, applies in _IGNORED_RENDER_KEYS.get(kind, ()):
        value = getattr(scene.settings, key, None)
        default = getattr(defaults, key, None)
        if _differs(value, default):
            raise ctx.error(("render", key), found=value,
                            expected=f"its default {dump_value(default)} for [spacetime] "
                            f'type = "{_spacetime_name(scene)}"',
                            reason=f"render.{key} applies to {applies}: this value would be "
                            f"ignored; remove render.{key}")


def check_scene(scene, ctx) -> None:
    """Raise a :class:`SceneError` (through ``ctx.error``) for the first rule ``scene``
    breaks (module docstring); return None when it keeps them all."""
    kind = _kind(scene.spacetime)
    _check_camera_type(scene, ctx, kind)
    if kind == "black_hole":
        _check_black_hole_mass(scene, ctx)
        _check_camera_spin(scene, ctx)
        _check_black_hole_camera(scene, ctx)
    _check_camera_keys(scene, ctx)
    _check_disk(scene, ctx, kind)
    _check_shapes(scene, ctx, kind)
    _check_render(scene, ctx, kind)
