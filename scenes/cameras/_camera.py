"""One ``[camera]`` block for every spacetime: ``type`` names the projection, the other keys
the observer.

.. code-block:: toml

    [camera]
    type = "pinhole"                         # pinhole | equirectangular | thin_lens
    position = [74.1, "86.57 deg", "0 deg"]  # the spacetime's chart
    frame = "zamo"                           # static | zamo | circular-orbit
    speed = 0.0                              # boost relative to the frame
    direction = [0, 0, 1]
    look_at = "center"
    fov = "40 deg"
    width = 1280
    height = 720

The registered types (:class:`PinholeSpec`, :class:`EquirectangularSpec`,
:class:`ThinLensSpec`) hold what the scene file says; :meth:`CameraSpec.for_spacetime` builds
the camera that renders it in the scene's spacetime:

* flat space (``[spacetime] type = "minkowski"``): :class:`PinholeCamera`,
  :class:`FlatEquirectangularCamera` or :class:`ThinLensCamera`; ``position`` is Cartesian
  [x, y, z], ``look_at`` a point (``"center"``: the origin), ``up`` a world direction;
* a black hole (``kerr``, ``schwarzschild``): :class:`KerrCamera` (DNGR A.1), ``position`` =
  Boyer-Lindquist (r, theta, phi), ``look_at`` ``"center"`` (the hole) or a direction on the
  camera's legs (r', theta', phi');
* a wormhole (``dneg_wormhole``, ``ellis_wormhole``): :class:`WormholeCamera`, ``position`` =
  (l, theta, phi), ``look_at`` ``"center"`` (the throat) or a direction on the camera's legs.

So a scene moves from one spacetime to another by changing ``[spacetime]`` (and the
position). Elements of ``position`` are bare numbers (lengths in M, or scene units in flat
space; angles in radians) or strings with a unit (``"90 deg"``, ``"1.5 rad"``, ``"6 M"``),
converted per element. Keys left out take the spacetime's defaults (today's: the flat camera's
at (0, 0, 5) with a 40 deg field and 256 x 256 pixels; near a hole r = 6.03 M, a ZAMO, 60 deg,
256 x 128; at a wormhole l = 6.255, static, 60 deg, 256 x 128).

Frames: "zamo" (the FIDO, DNGR A.3), "static" (dphi/dt = 0; outside a black hole's ergoregion
only) and "circular-orbit" (the prograde circular equatorial orbit) near a black hole; in flat
space and at a wormhole (no shift: the ZAMO is the static observer) "static" and "zamo" are the
same observer, and no circular orbit exists. ``speed`` and ``direction`` boost the camera
relative to its frame: near a black hole relative to the ZAMO only (the other frames fix the
velocity), at a wormhole relative to the static observer; the flat cameras do not move yet.

Anything the built camera would ignore or cannot do is refused with a
:class:`CameraSettingError` naming the key (the loader makes it a SceneError), e.g. a thin lens
in curved space (not supported yet). The old per-spacetime camera types ``kerr`` and
``wormhole`` are gone: :func:`old_spelling` says what to write instead.
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

from metrics import AbstractSphericalWormhole, Minkowski

from .._registry import param, register
from .._toml_lines import dump_value
from .._units import describe_dimension
from ._camera_frames import MAX_SPEED
from ._equirectangular import FlatEquirectangularCamera
from ._kerr_camera import KerrCamera
from ._pinhole import PinholeCamera
from ._thin_lens import ThinLensCamera
from ._wormhole_camera import WormholeCamera

FRAMES = ("static", "zamo", "circular-orbit")
#: the metric charts of black holes (a horizon, a ZAMO frame)
BLACK_HOLE_CHARTS = ("boyer_lindquist", "schwarzschild")
#: the names of the position's elements in each setting, for messages
AXES = {
    "flat": ("x", "y", "z"),
    "black_hole": ("r", "theta", "phi"),
    "wormhole": ("l", "theta", "phi"),
}
#: the frames each setting's camera supports (the first is the default)
SUPPORTED_FRAMES = {
    "flat": ("static", "zamo"),
    "black_hole": ("zamo", "static", "circular-orbit"),
    "wormhole": ("static", "zamo"),
}
_DIRECTION_DEFAULT = (0.0, 0.0, 1.0)


class CameraSettingError(ValueError):
    """A camera key that does not fit the spacetime; ``key`` is the path inside [camera]
    (``("position", 1)``), ``expected`` and ``reason`` the SceneError's phrases."""

    def __init__(self, key, *, reason, expected=None):
        super().__init__(reason)
        self.key = tuple(key)
        self.reason = reason
        self.expected = expected


def spacetime_setting(spacetime) -> str:
    """ "flat", "black_hole", "wormhole" or "other": which camera ``spacetime`` gets."""
    if spacetime is None or isinstance(spacetime, Minkowski):
        return "flat"
    if isinstance(spacetime, AbstractSphericalWormhole):
        return "wormhole"
    if getattr(spacetime, "chart", None) in BLACK_HOLE_CHARTS:
        return "black_hole"
    return "other"


def _field_default(cls, name):
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


def _defaults():
    """Today's defaults of each setting, from the concrete cameras."""

    def curved(cls, first, frame):
        return {
            "position": (
                _field_default(cls, first),
                _field_default(cls, "theta"),
                _field_default(cls, "phi"),
            ),
            "frame": frame,
            "up": tuple(_field_default(cls, "up")),
            "fov": _field_default(cls, "fov"),
            "width": _field_default(cls, "width"),
            "height": _field_default(cls, "height"),
        }

    flat = {
        "position": tuple(_field_default(PinholeCamera, "position")),
        "frame": "static",
        "up": tuple(_field_default(PinholeCamera, "up")),
        "fov": _field_default(PinholeCamera, "fov"),
        "width": _field_default(PinholeCamera, "width"),
        "height": _field_default(PinholeCamera, "height"),
    }
    return {
        "flat": flat,
        "black_hole": curved(KerrCamera, "r", "zamo"),
        "wormhole": curved(WormholeCamera, "l", "static"),
    }


DEFAULTS = _defaults()


def _vector(values):
    return jnp.asarray(np.asarray(values, dtype=np.float64))


def _vector_or_default(values, cls, name):
    default = _field_default(cls, name)
    if tuple(float(v) for v in values) == tuple(default):
        return default
    return _vector(values)


def _g(x) -> str:
    return f"{float(x):.6g}"


def _position_field():
    return param(
        None,
        kind="coordinates",
        static=True,
        doc="the spacetime's chart: (r, theta, phi) near a black hole, (l, theta, "
        "phi) at a wormhole, [x, y, z] in flat space; angles as \"90 deg\" or radians",
    )


def _fov_field():
    return param(
        None,
        kind="angle",
        unit="deg",
        min=1e-6,
        max=math.pi - 1e-6,
        doc="horizontal field of view (default 40 deg flat, 60 deg curved)",
    )


def _width_field():
    return param(None, kind="int", min=1, max=65536, doc="image width in pixels (default 256)")


def _height_field():
    return param(
        None,
        kind="int",
        min=1,
        max=65536,
        doc="image height in pixels (default 256 flat, 128 curved)",
    )


@dataclasses.dataclass(frozen=True)
class CameraSpec:
    """The observer part of a ``[camera]`` table, common to every projection (module doc)."""

    projection = None  # the projection's name (the registered type); set by each subclass

    position: object = _position_field()
    frame: object = param(
        None,
        kind="choice",
        choices=FRAMES,
        static=True,
        doc='the observer: "zamo", "static" or "circular-orbit" (default '
        '"zamo" near a black hole, else "static")',
    )
    speed: float = param(
        0.0,
        kind="float",
        min=0.0,
        max=MAX_SPEED,
        doc="boost relative to the frame (c); curved spacetimes",
    )
    direction: object = param(
        _DIRECTION_DEFAULT,
        kind="vec3",
        static=True,
        doc="direction of the boost, the frame's (r, theta, phi)-hat "
        "(wormhole: (l, theta, phi)-hat) legs",
    )
    look_at: object = param(
        "center",
        kind="vec3_or_choice",
        choices=("center",),
        static=True,
        doc='"center" (the hole, the throat; flat: the origin), or a '
        "direction on the camera's legs (flat: a point [x, y, z])",
    )
    up: object = param(
        None,
        kind="vec3",
        static=True,
        doc="the direction that appears up: camera legs (default north, "
        "[0, -1, 0]); flat: a world direction (default [0, 1, 0])",
    )

    #: the cells of the scene reference's default column for the defaults per spacetime
    default_texts = {
        "position": "[0, 0, 5] flat; [6.03, \"90 deg\", \"0 deg\"] black hole; [6.255, "
        "\"90 deg\", \"0 deg\"] wormhole",
        "frame": '"zamo" black hole, else "static"',
        "up": "[0, 1, 0] flat, [0, -1, 0] curved",
        "fov": '"40 deg" flat, "60 deg" curved',
        "width": "256",
        "height": "256 flat, 128 curved",
    }

    # ------------------------------------------------------------------- the loader's side
    @classmethod
    def moved_key_hint(cls, key):
        """The reason for an unknown key that an old camera type had, or None."""
        return MOVED_KEYS.get(key)

    def resolved(self, spacetime) -> dict:
        """Every parameter's value with the spacetime's defaults filled in."""
        setting = spacetime_setting(spacetime)
        defaults = DEFAULTS.get(setting, DEFAULTS["black_hole"])
        values = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            values[field.name] = defaults.get(field.name) if value is None else value
        return values

    def source_defaults(self, spacetime) -> dict:
        """The parameters left out of the table, as scene-file values (for ``Scene.source``)."""
        out = {}
        for name, value in self.resolved(spacetime).items():
            if getattr(self, name) is not None or value is None:
                continue
            if name == "fov":
                out[name] = f"{float(value)!r} rad"
            elif isinstance(value, tuple):
                out[name] = [float(v) for v in value]
            else:
                out[name] = value
        return out

    def for_spacetime(self, spacetime):
        """The camera that renders this table in ``spacetime`` (a metric, or None for flat
        space). Raises :class:`CameraSettingError` for a key that does not fit it."""
        setting = spacetime_setting(spacetime)
        if setting == "other":
            raise CameraSettingError(
                ("type",),
                reason=f"no camera is implemented for a {type(spacetime).__name__} spacetime yet",
            )
        values = self.resolved(spacetime)
        self._check_frame(setting, values)
        position = self._check_position(setting, values["position"])
        if setting == "flat":
            return self._flat_camera(values, position)
        return self._curved_camera(setting, spacetime, values, position)

    # --------------------------------------------------------------------------- checks
    def _check_frame(self, setting, values):
        frame = values["frame"]
        supported = SUPPORTED_FRAMES[setting]
        if frame not in supported:
            where = (
                "in flat space"
                if setting == "flat"
                else "at a wormhole (no gravity holds a camera on one)"
            )
            raise CameraSettingError(
                ("frame",),
                expected=" or ".join(f'"{f}"' for f in supported),
                reason=f'no circular orbit exists {where}: use frame = "{supported[0]}"',
            )
        changed = {
            "speed": float(values["speed"]) != 0.0,
            "direction": tuple(values["direction"]) != _DIRECTION_DEFAULT,
        }
        for key in ("speed", "direction"):
            if not changed[key]:
                continue
            if setting == "flat" and key == "speed":
                raise CameraSettingError(
                    ("speed",),
                    expected="0 in flat space",
                    reason="a moving camera in flat space is not supported yet (the flat "
                    "cameras have no boost): set speed = 0, or remove camera.speed",
                )
            if setting == "flat":
                raise CameraSettingError(
                    ("direction",),
                    expected="its default [0, 0, 1] in flat space",
                    reason="this value would be ignored: the flat cameras do not move; remove "
                    "camera.direction",
                )
            if setting == "black_hole" and frame != "zamo":
                raise CameraSettingError(
                    (key,),
                    expected=f'its default (camera.{key} applies to frame = "zamo" '
                    f'only (frame "{frame}" fixes the camera\'s velocity))',
                    reason=f'this value would be ignored: set frame = "zamo" to move the '
                    f"camera, or remove camera.{key}",
                )

    def _check_position(self, setting, position):
        """The position as three floats, each element's unit checked against the chart."""
        axes = AXES[setting]
        if len(position) != 3:
            raise CameraSettingError(
                ("position",),
                expected=f"[{', '.join(axes)}]",
                reason=f"{len(position)} elements, need 3",
            )
        dimensions = getattr(position, "dimensions", (None,) * 3)
        values = tuple(float(x) for x in position)
        chart = f"({', '.join(axes)})"
        for index, dimension in enumerate(dimensions):
            if dimension is None:
                continue
            if setting == "flat":
                raise CameraSettingError(
                    ("position", index),
                    expected="a plain number (flat space: Cartesian [x, y, z] in scene units)",
                    reason=f"{describe_dimension(dimension)}: the position is [x, y, z] in "
                    "flat space; angles only near a black hole or a wormhole, (r or l, theta, "
                    "phi)",
                )
            wanted = "length" if index == 0 else "angle"
            if dimension != wanted:
                raise CameraSettingError(
                    ("position", index),
                    expected=f"{axes[index]}: a number or "
                    + ("a length" if wanted == "length" else 'an angle like "90 deg"'),
                    reason=f"{describe_dimension(dimension)}, but element {index} of the "
                    f"position {chart} is {axes[index]}",
                )
        if setting != "flat":
            r_or_l, theta, _ = values
            if setting == "black_hole" and r_or_l < 0.0:
                raise CameraSettingError(
                    ("position", 0), expected="r >= 0 M", reason="a negative Boyer-Lindquist radius"
                )
            if not 0.0 <= theta <= math.pi:
                raise CameraSettingError(
                    ("position", 1),
                    expected="theta between 0 and 180 deg",
                    reason=f"theta = {_g(math.degrees(theta))} deg is off the chart's polar range",
                )
        return values

    # ---------------------------------------------------------------------------- cameras
    def _film(self, values):
        """Film keyword arguments of the concrete camera: width, height and (pinhole) fov."""
        film = {"width": int(values["width"]), "height": int(values["height"])}
        if "fov" in values:
            film["fov"] = float(values["fov"])
        return film

    def _flat_camera(self, values, position):
        look_at = values["look_at"]
        target = (0.0, 0.0, 0.0) if isinstance(look_at, str) else tuple(map(float, look_at))
        forward = np.subtract(target, position)
        if not np.any(forward):
            raise CameraSettingError(
                ("look_at",),
                expected="a point other than the camera's position",
                reason="the camera would look at itself: move look_at or the camera",
            )
        up = np.asarray(values["up"], dtype=np.float64)
        if not np.any(np.cross(forward, up)):
            raise CameraSettingError(
                ("up",),
                expected="a direction not parallel to the view (look_at - position)",
                reason="up along the viewing direction leaves the image's right undefined",
            )
        common = dict(position=_vector(position), look_at=_vector(target), up=_vector(up))
        return self._flat_class(common, self._film(values), values)

    def _flat_class(self, common, film, values):
        raise NotImplementedError

    def _curved_camera(self, setting, spacetime, values, position):
        if self.projection not in ("pinhole", "equirectangular"):
            raise CameraSettingError(
                ("type",),
                expected='"pinhole" or "equirectangular" in a curved spacetime',
                reason=f"{self.projection} in curved spacetime is not supported yet; use pinhole",
            )
        look_at = values["look_at"]
        view = {"look_at": "center"}
        if not isinstance(look_at, str):
            if not np.any(np.asarray(look_at, dtype=np.float64)):
                raise CameraSettingError(
                    ("look_at",),
                    expected='"center" or a non-zero direction on the camera\'s legs',
                    reason="a zero vector is no direction",
                )
            view = {"look_at": "direction", "look_direction": _vector(look_at)}
        cls = KerrCamera if setting == "black_hole" else WormholeCamera
        # a vector at the camera's default is passed as that default (the pytree the
        # per-spacetime camera types of old gave a table without it)
        common = dict(
            theta=position[1],
            phi=position[2],
            speed=float(values["speed"]),
            direction=_vector_or_default(values["direction"], cls, "direction"),
            up=_vector_or_default(values["up"], cls, "up"),
            projection=self.projection,
            **view,
            **self._film(values),
        )
        if setting == "black_hole":
            camera = KerrCamera(r=position[0], frame=values["frame"], **common)
        else:
            camera = WormholeCamera(l=position[0], **common)
        return camera.with_spacetime(spacetime)


@register("camera", "pinhole")
@dataclasses.dataclass(frozen=True)
class PinholeSpec(CameraSpec):
    """A perspective (pinhole) camera in any spacetime: ``fov`` is the horizontal field of view.

    The observer keys are the same everywhere (``scenes/cameras/_camera.py``): ``position`` in
    the spacetime's chart, ``frame``, ``speed`` and ``direction`` of the observer (curved
    spacetimes), ``look_at`` ("center" or a direction; flat space: a point), ``up``; keys left
    out take the spacetime's defaults. Flat space builds ``PinholeCamera``, a black hole
    ``KerrCamera`` (DNGR A.1), a wormhole ``WormholeCamera`` (JVFT15).

    ```toml
    [camera]
    type = "pinhole"
    position = [74.1, "86.57 deg", "0 deg"]   # (r, theta, phi) near a black hole
    frame = "zamo"
    look_at = "center"
    fov = "40 deg"
    width = 1280
    height = 720
    ```
    """

    projection = "pinhole"

    fov: float = _fov_field()
    width: int = _width_field()
    height: int = _height_field()

    def _flat_class(self, common, film, values):
        return PinholeCamera(**common, **film)


@register("camera", "equirectangular")
@dataclasses.dataclass(frozen=True)
class EquirectangularSpec(CameraSpec):
    """A full-sky camera in any spacetime: polar angle from up down the image, azimuth across it.

    The image centre looks forward (``look_at``), the top row up, the left and right edges
    behind the camera (``_kerr_camera`` module doc; flat space: ``FlatEquirectangularCamera``).
    The observer keys are the pinhole's (``scenes/cameras/_camera.py``).

    ```toml
    [camera]
    type = "equirectangular"
    position = [6.03, "90 deg", "0 deg"]      # (r, theta, phi) near a black hole
    frame = "circular-orbit"
    width = 1024
    height = 512
    ```
    """

    projection = "equirectangular"

    width: int = _width_field()
    height: int = _height_field()

    def _flat_class(self, common, film, values):
        return FlatEquirectangularCamera(**common, **film)


@register("camera", "thin_lens")
@dataclasses.dataclass(frozen=True)
class ThinLensSpec(CameraSpec):
    """A pinhole camera with a thin lens (depth of field; Cook, Porter & Carpenter 1984).

    Flat space only for now (``ThinLensCamera``): a lens of radius ``aperture`` (scene units)
    at the pinhole, focused on the plane at ``focus_distance`` in front of it; ``aperture = 0``
    is the pinhole camera. In a curved spacetime it is refused at load time.

    ```toml
    [camera]
    type = "thin_lens"
    position = [0.0, 0.0, 3.9]
    look_at = [0.0, 0.0, 0.0]
    fov = "39.3077 deg"
    aperture = 0.05
    focus_distance = 3.9
    ```
    """

    projection = "thin_lens"

    fov: float = _fov_field()
    width: int = _width_field()
    height: int = _height_field()
    aperture: float = param(
        0.0, kind="float", min=0.0, doc="lens radius (scene units); 0: a pinhole"
    )
    focus_distance: float = param(
        1.0, kind="float", min=1e-12, doc="distance of the plane in focus from the lens"
    )

    def _flat_class(self, common, film, values):
        return ThinLensCamera(
            **common,
            **film,
            aperture=float(values["aperture"]),
            focus_distance=float(values["focus_distance"]),
        )


#: the keys of the old camera types, and what to write instead (unknown-key messages)
MOVED_KEYS = {
    "r": "the old kerr camera's r: write position = [r, theta, phi]",
    "l": "the old wormhole camera's l: write position = [l, theta, phi]",
    "theta": "write position = [r or l, theta, phi]",
    "phi": "write position = [r or l, theta, phi]",
    "projection": 'the projection is the type now: type = "pinhole" or "equirectangular"',
    "look_direction": "write look_at = [x, y, z] (the direction on the camera's legs)",
    "spin": "the camera takes the spin from [spacetime]: remove camera.spin",
}

#: the old per-spacetime camera types: (first position element, its default)
OLD_TYPES = {"kerr": ("r", 6.03), "wormhole": ("l", 6.255)}


def old_spelling(table) -> str | None:
    """What to write instead of an old ``[camera]`` type (``kerr``, ``wormhole``), computed
    from the table itself; None for any other table."""
    if not isinstance(table, dict) or table.get("type") not in OLD_TYPES:
        return None
    old = table["type"]
    first, first_default = OLD_TYPES[old]

    def text(key, default):
        try:
            return dump_value(table[key]) if key in table else default
        except TypeError:
            return repr(table[key])

    projection = table.get("projection", "pinhole")
    projection = projection if projection in ("pinhole", "equirectangular") else "pinhole"
    position = (
        f"[{text(first, _g(first_default))}, {text('theta', dump_value('90 deg'))}, "
        f"{text('phi', dump_value('0 deg'))}]"
    )
    replaced = [key for key in (first, "theta", "phi", "projection") if key in table]
    instead = (
        (
            " instead of "
            + ", ".join(replaced[:-1])
            + (" and " if len(replaced) > 1 else "")
            + replaced[-1]
        )
        if replaced
        else ""
    )
    parts = [
        f'write type = "{projection}" (its projection) and position = {position} '
        f"({first}, theta, phi){instead}"
    ]
    if table.get("look_at") == "direction":
        parts.append(
            f"look_at = {text('look_direction', '[-1.0, 0.0, 0.0]')} (the direction) "
            'instead of look_at = "direction" and look_direction'
        )
    elif "look_direction" in table:
        parts.append("remove look_direction")
    if "spin" in table:
        parts.append("remove spin (taken from [spacetime])")
    return f'camera type "{old}" is gone: ' + "; ".join(parts) + "; the other keys stay"
