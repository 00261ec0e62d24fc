"""The camera near a Kerr (or Schwarzschild, a = 0) black hole, after DNGR appendix A.1.

G = c = M = 1, signature (-, +, +, +), Boyer-Lindquist x_up = (t, r, theta, phi). The camera
sits at (r, theta, phi) and moves relative to the local FIDO (ZAMO, DNGR A.3) with speed beta
along a unit vector B in FIDO (r-hat, theta-hat, phi-hat) components. Every pixel becomes the
photon that arrives at the camera from the sky point seen in that pixel: its look direction N
(camera frame, DNGR A.8), the propagation direction n = -N aberrated into the FIDO frame (A.9,
A.10), and the covariant momentum (A.11)

    p_t = -1,  p_r = E_F (rho / sqrt(Delta)) n_F^r,  p_theta = E_F rho n_F^theta,
    p_phi = E_F varpi n_F^phi,   E_F = 1 / (alpha + omega varpi n_F^phi) = (1 - b omega) / alpha,

normalised to unit energy at infinity; p is future-directed (the engine traces it backward).

Camera frame and orientation (our convention, written down because DNGR's figures are mirrored
against their equations A.8-A.10): the camera's legs (r', theta', phi') are the
FIDO legs boosted along B (for a ZAMO camera they are the FIDO legs). ``look_at = "center"``
looks along -r' (towards the hole) with north (-theta') up; ``look_at = "direction"`` looks
along ``look_direction`` (camera-leg components) with ``up`` as near to up as it can. The image
is never mirrored: x runs to the right and y up **as the camera sees them** (right = forward x
up). For the ZAMO camera looking at the hole, +e_phi (the direction of the hole's rotation at
the camera) is on the right, so the flat edge of a fast hole's shadow (prograde photons, where
the horizon moves towards the camera) is on the left, as in DNGR's Figs. 4, 10 and 12.

Projections, for film positions (x, y) in pixels from the top-left corner (y down):

* ``pinhole``: N = normalize(forward + X right + Y up), X = (2x/W - 1) tan(fov/2), Y = (1 -
  2y/H) tan(fov/2) H/W.
* ``equirectangular`` (full sky): polar angle from up theta_v = pi y / H (top row = up, bottom
  = down), azimuth psi = 2 pi x / W - pi from forward towards right, so the image centre is
  forward, the left and right edges are behind the camera. For DNGR's basis (B = e_phi,
  e_x = e_r, e_y = e_phi, e_z = -e_theta; ZAMO camera looking at the hole) this is
  theta_cs = pi y / H and phi_cs = 2 pi (1 - x / W): DNGR's figure axis phi_plot = 360 deg -
  phi_cs = 360 deg x / W runs to the right and the hole (theta_cs, phi_cs) = (90, 180 deg) is at
  the centre.

Beams: the two deviation vectors are jax.jvp of the direction -> (x_up, p_down) map along two
orthonormal unit angles on the camera's sky (per radian; dx_up = 0: all rays start at the
camera): first the image's right direction at the pixel, then up (t_up = t_right x N).
``pixel_radius`` is the angular radius (radians) of the disc with the pixel's solid angle,
sqrt(Omega_pixel / pi).

??? cite
    James, von Tunzelmann, Franklin & Thorne 2015, CQG 32, 065001 ("DNGR"), A.1 eqs. A.7-A.12,
    A.16. Bardeen, Press & Teukolsky 1972, ApJ 178, 347 (FIDO / ZAMO, circular orbits).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from geodesic import AbstractBeamCamera, Beams
from geodesic.rendering import dot, normalize
from metrics import kerr_lapse_shift, pytree_dataclass, static_field

from .._registry import param
from ._beam_film import BeamFilm, fov_param, projection_param, size_param, up_param
from ._camera_frames import (
    MAX_SPEED,
    aberrate,
    dngr_camera_basis,
    doppler_factor,
    film_directions,
    sky_direction,
    view_basis,
)

#: floor on the FIDO energy denominator alpha + omega varpi n_phi, which vanishes only for
#: photons of zero energy at infinity (cameras in the ergosphere): keeps p finite there
_ENERGY_FLOOR = 1e-12


def _f64(value):
    return jnp.asarray(value, dtype=jnp.float64)


@pytree_dataclass
class KerrCamera(BeamFilm, AbstractBeamCamera):
    """A camera at Boyer-Lindquist (r, theta, phi) near a Kerr hole of spin a/M (DNGR A.1).

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | r | float | 6.03 | Boyer-Lindquist radius (M), outside the horizon |
    | theta, phi | angle (deg) | 90 deg, 0 deg | Boyer-Lindquist polar angles |
    | spin | float | 0 | a/M of the hole; copy of [spacetime].spin (see ``with_spacetime``) |
    | frame | choice | "zamo" | "zamo", "static" or "circular-orbit" (below) |
    | speed | float | 0 | zamo frame only: speed beta relative to the FIDO, [0, 1) |
    | direction | vec3 | (0, 0, 1) | zamo frame only: direction of motion, FIDO components |
    | look_at | choice | "center" | "center" (the hole, -r') or "direction" |
    | look_direction | vec3 | (-1, 0, 0) | forward, camera legs (r', theta', phi') |
    | up | vec3 | (0, -1, 0) | the direction that appears up (default north, -theta') |
    | projection | choice | "pinhole" | "pinhole" or "equirectangular" (full sky) |
    | fov | angle (deg) | 60 deg | pinhole only: horizontal field of view |
    | width, height | int | 256, 128 | image size in pixels |

    Frames: "zamo" is the FIDO, boosted by ``speed`` along ``direction`` ((r, theta, phi)-hat
    components); "static" has dphi/dt = 0, beta = -varpi omega / alpha along e_phi (exists
    outside the ergosphere only; inside, beta is clipped below 1 and the result is finite but
    meaningless); "circular-orbit" is the prograde circular equatorial geodesic, DNGR (A.7):
    beta = (varpi / alpha)(Omega - omega), Omega = 1 / (a + r^1.5), along e_phi (off the
    equator the same Omega, no longer a geodesic). ``speed`` and ``direction`` apply to "zamo"
    only.

    Built by the ``[camera]`` types ``pinhole`` and ``equirectangular`` near a black hole
    (``scenes/cameras/_camera.py``: position = [r, theta, phi], look_at = "center" or the
    look direction, the projection from the type); the table of this camera::

        [camera]
        type = "equirectangular"
        position = [6.03, "90 deg", "0 deg"]
        frame = "circular-orbit"
        width = 1024
        height = 512
    """

    r: float = param(6.03, kind="float", doc="Boyer-Lindquist radius r (M)", min=0.0)
    theta: float = param(
        math.pi / 2, kind="angle", unit="deg", doc="Boyer-Lindquist theta", min=0.0, max=math.pi
    )
    phi: float = param(0.0, kind="angle", unit="deg", doc="Boyer-Lindquist phi")
    spin: float = param(
        0.0, kind="float", doc="a/M of the hole (copy of [spacetime].spin)", min=0.0, max=1.0
    )
    frame: str = param(
        "zamo",
        kind="choice",
        choices=("zamo", "static", "circular-orbit"),
        doc="the camera's motion: FIDO (+ speed), static, or circular orbit",
        static=True,
    )
    speed: float = param(
        0.0, kind="float", doc="zamo frame: speed relative to the FIDO (c)", min=0.0, max=MAX_SPEED
    )
    direction: object = param(
        (0.0, 0.0, 1.0),
        kind="vec3",
        doc="zamo frame: direction of motion, FIDO (r, theta, phi)-hat",
    )
    look_at: str = param(
        "center",
        kind="choice",
        choices=("center", "direction"),
        doc='"center" (the hole) or "direction" (look_direction)',
        static=True,
    )
    look_direction: object = param(
        (-1.0, 0.0, 0.0), kind="vec3", doc="forward direction, camera (r', theta', phi') legs"
    )
    up: object = up_param()
    projection: str = projection_param()
    fov: float = fov_param()
    width: int = size_param(256, "width")
    height: int = size_param(128, "height")
    #: not a scene parameter: the loader never sees it
    chart: str = static_field(default="boyer_lindquist")

    # ------------------------------------------------------------------------------ scene
    def with_spacetime(self, metric):
        """This camera with ``spin`` taken from a Kerr/Schwarzschild metric (spin 0 if none)."""
        import dataclasses

        return dataclasses.replace(self, spin=getattr(metric, "spin", 0.0))

    # ------------------------------------------------------------------------------ frame
    def position_up(self):
        """The camera event x_up = (0, r, theta, phi), shape (4,)."""
        return jnp.stack([_f64(0.0), _f64(self.r), _f64(self.theta), _f64(self.phi)])

    def _lapse_shift(self):
        return kerr_lapse_shift(_f64(self.r), _f64(self.theta), _f64(self.spin))

    def velocity(self):
        """(beta, b_hat): the camera's signed speed relative to the FIDO along the unit vector
        b_hat (3,) in FIDO (r, theta, phi)-hat components (|beta| clipped below 1)."""
        e_phi = jnp.asarray([0.0, 0.0, 1.0])
        if self.frame == "zamo":
            d = _f64(self.direction)
            norm = jnp.sqrt(dot(d, d))
            b_hat = jnp.where(norm > 0, d / jnp.where(norm > 0, norm, 1.0), e_phi)
            beta = _f64(self.speed)
        else:
            q = self._lapse_shift()
            alpha = jnp.maximum(q.alpha, 1e-300)
            if self.frame == "static":
                beta = -q.varpi * q.omega / alpha
            else:  # "circular-orbit": DNGR (A.7)
                a, r = _f64(self.spin), _f64(self.r)
                big_omega = 1.0 / (a + r**1.5)
                beta = q.varpi / alpha * (big_omega - q.omega)
            b_hat = e_phi
        return jnp.clip(beta, -MAX_SPEED, MAX_SPEED), b_hat

    def four_velocity(self):
        """The camera's 4-velocity u^mu (4,) in Boyer-Lindquist components:
        u = gamma (u_FIDO + beta B^i e_i), u_FIDO = (d_t + omega d_phi) / alpha (DNGR A.3)."""
        q = self._lapse_shift()
        beta, b_hat = self.velocity()
        gamma = 1.0 / jnp.sqrt(1.0 - beta**2)
        v = beta * b_hat
        return gamma * jnp.stack(
            [
                1.0 / jnp.maximum(q.alpha, 1e-300),
                v[0] * jnp.sqrt(jnp.maximum(q.delta, 0.0)) / q.rho,
                v[1] / q.rho,
                q.omega / q.alpha + v[2] / jnp.maximum(q.varpi, 1e-300),  # finite on the axis
            ]
        )

    # --------------------------------------------------------------------- ray directions
    def _view(self):
        forward = (
            jnp.asarray([-1.0, 0.0, 0.0]) if self.look_at == "center" else _f64(self.look_direction)
        )
        return view_basis(forward, _f64(self.up))

    def camera_direction(self, pixel_xy):
        """Look directions N (*b, 3) of film positions ``pixel_xy`` (*b, 2), unit vectors on
        the camera's legs (r', theta', phi'), and the unit sky tangents (t_right, t_up) there."""
        film_extent = self._film_extent() if self.projection == "pinhole" else None
        return film_directions(pixel_xy, self._view(), self.width, self.height, film_extent)

    def camera_direction_from_sky_angles(self, theta_cs, phi_cs):
        """DNGR (A.8) look direction on the camera legs for camera-sky angles (theta_cs,
        phi_cs) (radians) on DNGR's basis (A.10, e_y = B), with the unit tangents along
        increasing theta_cs and phi_cs (the second flipped where sin theta_cs < 0)."""
        triad_from_camera = dngr_camera_basis(self.velocity()[1])
        to_legs = lambda v: jnp.einsum("ij,...j->...i", triad_from_camera, v)  # noqa: E731
        zero = jnp.zeros_like(phi_cs)
        t_theta = jnp.stack(
            [
                jnp.cos(theta_cs) * jnp.cos(phi_cs),
                jnp.cos(theta_cs) * jnp.sin(phi_cs),
                -jnp.sin(theta_cs),
            ],
            axis=-1,
        )
        t_phi = jnp.stack([-jnp.sin(phi_cs), jnp.cos(phi_cs), zero], axis=-1)
        return to_legs(sky_direction(theta_cs, phi_cs)), to_legs(t_theta), to_legs(t_phi)

    # ------------------------------------------------------------------------ photon state
    def _fido_direction(self, look):
        """(n_F, n_camera): propagation directions in the FIDO and camera legs (A.9-A.10)."""
        beta, b_hat = self.velocity()
        n_camera = -normalize(look)
        return aberrate(n_camera, b_hat, beta), n_camera

    def _fido_energy(self, n_fido):
        q = self._lapse_shift()
        return 1.0 / jnp.maximum(q.alpha + q.omega * q.varpi * n_fido[..., 2], _ENERGY_FLOOR)

    def momentum(self, look):
        """DNGR (A.11): covariant momentum p_down (*b, 4), p_t = -1, of the photon that the
        camera sees arriving from look direction(s) ``look`` (*b, 3) (camera legs)."""
        q = self._lapse_shift()
        n_fido, _ = self._fido_direction(look)
        e_fido = self._fido_energy(n_fido)
        sqrt_delta = jnp.sqrt(jnp.maximum(q.delta, 1e-300))
        p_t = -jnp.ones_like(e_fido)
        return jnp.stack(
            [
                p_t,
                e_fido * q.rho / sqrt_delta * n_fido[..., 0],
                e_fido * q.rho * n_fido[..., 1],
                e_fido * q.varpi * n_fido[..., 2],
            ],
            axis=-1,
        )

    def _frequency_ratio_of(self, look):
        beta, b_hat = self.velocity()
        n_fido, n_camera = self._fido_direction(look)
        return doppler_factor(n_camera, b_hat, beta) * self._fido_energy(n_fido)

    def _beams_of(self, look, t_1, t_2, radius):
        x_up = jnp.broadcast_to(self.position_up(), look.shape[:-1] + (4,))

        def state(n):
            return self.momentum(normalize(n))

        p_down, dp_1 = jax.jvp(state, (look,), (t_1,))
        _, dp_2 = jax.jvp(state, (look,), (t_2,))
        dp_down = jnp.stack([dp_1, dp_2], axis=-2)
        return Beams(
            x_up=x_up,
            p_down=p_down,
            dx_up=jnp.zeros_like(dp_down),
            dp_down=dp_down,
            pixel_radius=radius,
        )

    def beams(self, pixel_xy):
        """Primary beams through film positions ``pixel_xy`` (*b, 2) (pixels, x right, y down
        from the top-left corner): x_up, p_down (A.11), deviation vectors per unit angle along
        the image's right and up directions on the camera's sky, and ``pixel_radius``."""
        look, t_right, t_up = self.camera_direction(pixel_xy)
        return self._beams_of(look, t_right, t_up, self.pixel_radius(pixel_xy))

    def beams_from_sky_angles(self, theta_cs, phi_cs, radius=0.0):
        """Beams for DNGR camera-sky angles (theta_cs, phi_cs) (*b,) (A.8, DNGR's basis), the
        deviation vectors along unit increases of theta_cs and of the angle sin(theta_cs) phi_cs."""
        look, t_theta, t_phi = self.camera_direction_from_sky_angles(theta_cs, phi_cs)
        return self._beams_of(look, t_theta, t_phi, jnp.broadcast_to(_f64(radius), look.shape[:-1]))

    def frequency_ratio(self, pixel_xy):
        """DNGR (A.16): f_camera / f' (*b,), the camera-measured frequency over that emitted by
        a source at rest at infinity (= -p . u_camera for p_t = -1): the camera/FIDO Doppler
        factor times E_F = (1 - b omega) / alpha."""
        return self._frequency_ratio_of(self.camera_direction(pixel_xy)[0])

    def frequency_ratio_from_sky_angles(self, theta_cs, phi_cs):
        """:meth:`frequency_ratio` for DNGR camera-sky angles (theta_cs, phi_cs)."""
        return self._frequency_ratio_of(self.camera_direction_from_sky_angles(theta_cs, phi_cs)[0])

    def constants(self, pixel_xy):
        """DNGR (A.12): (b, q), each (*b,): b = p_phi (axial angular momentum over energy) and
        Carter's q = p_theta^2 + cos^2 theta (b^2 / sin^2 theta - a^2), at the camera."""
        return self.constants_of(self.momentum(self.camera_direction(pixel_xy)[0]))

    def constants_of(self, p_down):
        """(b, q) of momenta ``p_down`` (*b, 4) with p_t = -1 at the camera (A.12)."""
        theta, a = _f64(self.theta), _f64(self.spin)
        sin_theta = jnp.maximum(jnp.abs(jnp.sin(theta)), 1e-60)
        b = p_down[..., 3]
        q = p_down[..., 2] ** 2 + jnp.cos(theta) ** 2 * (b**2 / sin_theta**2 - a**2)
        return b, q
