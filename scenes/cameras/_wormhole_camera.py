"""The camera near an ultrastatic spherical wormhole (Dneg / Ellis; JVFT15 appendix A).

G = c = 1, signature (-, +, +, +), chart "wormhole" x_up = (t, l, theta, phi); every length (the
camera's ``l`` included) is in the metric's unit, the throat radius rho (normally 1). g_tt = -1:
static observers all measure the same frequency, so the only frequency shift a camera sees is
its own Doppler factor.

Frames. The static observer at (l, theta, phi) has the orthonormal legs (e_l, e_theta, e_phi)-hat
("legs" below; e_l points to growing l). JVFT15 (A.9) label the same legs as Cartesian camera
axes e_x = e_l, e_y = e_phi, e_z = -e_theta (right-handed, e_z north): :meth:`static_axes`
returns directions on those axes, the input of ``geodesic.rays._spherical_table`` (for l > 0 the
wormhole's centre is at N = -e_x). A moving camera has speed ``speed`` (beta, c = 1) along the
unit vector ``direction`` (static-leg components); its own legs are the static legs boosted
along it, and a look direction N (camera legs, pointing to the sky point seen) maps to the
static frame by aberration of the photon direction n = -N (``_camera_frames.aberrate``; special
relativity, as DNGR's camera-to-FIDO step A.9). The camera measures the frequency ratio
g = nu_camera / nu_static = sqrt(1 - beta^2) / (1 + beta n . v) (``doppler_factor``).

Photon state (JVFT15 A.9c with p_t = -1, the energy in the static frame, hence at infinity):

    p_l = n_l,   p_theta = r(l_c) n_theta,   p_phi = r(l_c) sin(theta_c) n_phi,

n the static-frame propagation direction (legs); p is future-directed (traced backward).

Orientation: ``look_at = "center"`` looks at the throat, forward = -sgn(l_c) e_l (for l_c = 0,
toward the lower universe), with north (-e_theta) up; ``look_at = "direction"`` looks along
``look_direction`` (camera legs) with ``up`` as near to up as it can be. The image is never
mirrored: right = forward x up (for the default view: right = +e_phi = +e_y, JVFT15 A.9).
Projections as the Kerr camera's (``_kerr_camera`` module docstring): ``pinhole`` (horizontal
``fov``) and ``equirectangular`` (full sky, the image centre forward, top row up).

Beams (DNGR A.2, as the Kerr camera): the deviation vectors are jax.jvp of the look direction
-> p_down map along the image's right and up directions on the camera's sky (per radian,
dx_up = 0); ``pixel_radius`` = sqrt(Omega_pixel / pi).

??? cite
    James, von Tunzelmann, Franklin & Thorne 2015, "Visualizing Interstellar's Wormhole",
    Am. J. Phys. 83, 486, arXiv:1502.03809 ("JVFT15"), Eqs. (1), (A.9a-d).
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp

from geodesic import AbstractBeamCamera, Beams
from geodesic.rendering import dot, normalize
from metrics import pytree_dataclass, static_field

from .._registry import param
from ._beam_film import BeamFilm, fov_param, projection_param, size_param, up_param
from ._camera_frames import MAX_SPEED, aberrate, doppler_factor, film_directions, view_basis


def _f64(value):
    return jnp.asarray(value, dtype=jnp.float64)


@pytree_dataclass
class WormholeCamera(BeamFilm, AbstractBeamCamera):
    """A camera at (l, theta, phi) near a spherical wormhole, static or moving (module doc).

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | l | float | 6.255 | proper radial distance (metric units, rho); > 0 upper universe |
    | theta, phi | angle (deg) | 90 deg, 0 deg | the camera's angular position |
    | speed | float | 0 | speed beta relative to the static observer, [0, 1) |
    | direction | vec3 | (0, 0, 1) | direction of motion, static legs (l, theta, phi)-hat |
    | look_at | choice | "center" | "center" (the throat) or "direction" |
    | look_direction | vec3 | (-1, 0, 0) | forward, camera legs (l, theta, phi)-hat |
    | up | vec3 | (0, -1, 0) | the direction that appears up (default north, -e_theta) |
    | projection | choice | "pinhole" | "pinhole" or "equirectangular" (full sky) |
    | fov | angle (deg) | 60 deg | pinhole only: horizontal field of view |
    | width, height | int | 256, 128 | image size in pixels |

    Built by the ``[camera]`` types ``pinhole`` and ``equirectangular`` at a wormhole
    (``scenes/cameras/_camera.py``: position = [l, theta, phi]); the table of this camera::

        [camera]
        type = "pinhole"
        position = [6.255, "90 deg", "0 deg"]   # 6.25 rho + a for Interstellar's wormhole
        fov = "60 deg"
        width = 640
        height = 360
    """

    l: float = param(6.255, kind="float", doc="proper radial distance l (metric units, rho)")
    theta: float = param(
        math.pi / 2, kind="angle", unit="deg", doc="polar angle theta", min=0.0, max=math.pi
    )
    phi: float = param(0.0, kind="angle", unit="deg", doc="azimuth phi")
    speed: float = param(
        0.0, kind="float", doc="speed relative to the static observer (c)", min=0.0, max=MAX_SPEED
    )
    direction: object = param(
        (0.0, 0.0, 1.0), kind="vec3", doc="direction of motion, static (l, theta, phi)-hat legs"
    )
    look_at: str = param(
        "center",
        kind="choice",
        choices=("center", "direction"),
        doc='"center" (the throat) or "direction" (look_direction)',
        static=True,
    )
    look_direction: object = param(
        (-1.0, 0.0, 0.0), kind="vec3", doc="forward direction, camera (l, theta, phi)-hat legs"
    )
    up: object = up_param()
    projection: str = projection_param()
    fov: float = fov_param()
    width: int = size_param(256, "width")
    height: int = size_param(128, "height")
    #: the wormhole (set by :meth:`with_spacetime`; not a scene parameter)
    metric: object = None
    chart: str = static_field(default="wormhole")

    # ------------------------------------------------------------------------------ scene
    def with_spacetime(self, metric):
        """This camera placed in the wormhole ``metric`` (it needs r(l) at the camera)."""
        return dataclasses.replace(self, metric=metric)

    def position_up(self):
        """The camera event x_up = (0, l, theta, phi), shape (4,)."""
        return jnp.stack([_f64(0.0), _f64(self.l), _f64(self.theta), _f64(self.phi)])

    def _radius(self):
        if self.metric is None:
            raise ValueError("WormholeCamera needs a metric: call with_spacetime(metric)")
        return self.metric.radius_and_slope(_f64(self.l))[0]

    def velocity(self):
        """(beta, b_hat): speed (clipped below 1) and unit direction (3,) in static legs."""
        d = _f64(self.direction)
        norm = jnp.sqrt(dot(d, d))
        b_hat = jnp.where(
            norm > 0, d / jnp.where(norm > 0, norm, 1.0), jnp.asarray([0.0, 0.0, 1.0])
        )
        return jnp.clip(_f64(self.speed), 0.0, MAX_SPEED), b_hat

    # --------------------------------------------------------------------- ray directions
    def _view(self):
        if self.look_at == "center":
            side = jnp.where(_f64(self.l) > 0, 1.0, -1.0)
            forward = jnp.stack([-side, _f64(0.0), _f64(0.0)])
        else:
            forward = _f64(self.look_direction)
        return view_basis(forward, _f64(self.up))

    def camera_direction(self, pixel_xy):
        """Look directions N (*b, 3) of film positions ``pixel_xy`` (*b, 2) (pixels from the
        top-left corner, x right, y down), unit vectors on the camera legs, and the unit sky
        tangents (t_right, t_up) there."""
        film_extent = self._film_extent() if self.projection == "pinhole" else None
        return film_directions(pixel_xy, self._view(), self.width, self.height, film_extent)

    def static_direction(self, look):
        """(N_static, g): the static-frame look direction (*b, 3, static legs) of camera-leg
        look directions ``look``, and the Doppler factor g = nu_camera / nu_static (*b,)."""
        beta, b_hat = self.velocity()
        n_camera = -normalize(look)
        return -aberrate(n_camera, b_hat, beta), doppler_factor(n_camera, b_hat, beta)

    def static_axes(self, pixel_xy):
        """(N, g, pixel_radius) for the fast path: N (*b, 3) the static-frame look directions
        on JVFT15's axes (e_x, e_y, e_z) = (e_l, e_phi, -e_theta), g (*b,) the Doppler factor
        and the pixel's angular radius (rad) in the camera frame."""
        look = self.camera_direction(pixel_xy)[0]
        n_static, g = self.static_direction(look)
        axes = jnp.stack([n_static[..., 0], n_static[..., 2], -n_static[..., 1]], axis=-1)
        return axes, g, self.pixel_radius(pixel_xy)

    # ------------------------------------------------------------------------ photon state
    def momentum(self, look):
        """JVFT15 (A.9c): p_down (*b, 4), p_t = -1, of the photon arriving from camera-leg
        look direction(s) ``look`` (*b, 3)."""
        n_static = -self.static_direction(look)[0]
        r = self._radius()
        sin_theta = jnp.sin(_f64(self.theta))
        p_t = -jnp.ones_like(n_static[..., 0])
        return jnp.stack(
            [p_t, n_static[..., 0], r * n_static[..., 1], r * sin_theta * n_static[..., 2]], axis=-1
        )

    def beams(self, pixel_xy):
        """Primary beams through film positions ``pixel_xy`` (*b, 2): x_up, p_down, deviation
        vectors per radian along the image's right and up directions, ``pixel_radius``."""
        look, t_right, t_up = self.camera_direction(pixel_xy)
        x_up = jnp.broadcast_to(self.position_up(), look.shape[:-1] + (4,))

        def state(n):
            return self.momentum(normalize(n))

        p_down, dp_1 = jax.jvp(state, (look,), (t_right,))
        _, dp_2 = jax.jvp(state, (look,), (t_up,))
        dp_down = jnp.stack([dp_1, dp_2], axis=-2)
        return Beams(
            x_up=x_up,
            p_down=p_down,
            dx_up=jnp.zeros_like(dp_down),
            dp_down=dp_down,
            pixel_radius=self.pixel_radius(pixel_xy),
        )

    def frequency_ratio(self, pixel_xy):
        """g = f_camera / f_static (*b,) (= f_camera / f_infinity: g_tt = -1)."""
        return self.static_direction(self.camera_direction(pixel_xy)[0])[1]
