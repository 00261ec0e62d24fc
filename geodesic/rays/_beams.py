"""Beams: a central null ray plus two deviation vectors spanning a pixel's disc.

Conventions: G = c = M = 1 where curved, signature (-, +, +, +), chart of the metric the beam
lives in; ``p_down`` is the covariant, future-directed photon momentum (the engine traces it
backward in the affine parameter). The deviation vectors ``(dx_up[:, k], dp_down[:, k])`` are
the linearised change of ``(x_up, p_down)`` per radian of the k-th of two orthonormal angles
on the camera's sky (DNGR = James et al. 2015, CQG 32 065001, A.2: the ray bundle; here as
the exact linearised flow instead of the optical scalars). ``pixel_radius`` is the beam's
angular radius at the camera, in radians: the sky ellipse is J (2x2) times a circle of that
radius.

Cameras (``scenes.cameras``) fill a :class:`Beams`; :func:`observer_beams` is the plain
helper for a given observer frame and view directions (tests, scripts).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from metrics import pytree_dataclass


@pytree_dataclass
class Beams:
    """A batch of n beams.

    * ``x_up`` (n, 4): position of the camera event, chart coordinates.
    * ``p_down`` (n, 4): covariant momentum of the central ray (future-directed, null).
    * ``dx_up`` (n, 2, 4), ``dp_down`` (n, 2, 4): d(x_up, p_down)/d(angle_k), k = 0, 1, two
      orthonormal angles on the camera's sky (radians); ``dx_up`` is 0 for a pinhole.
    * ``pixel_radius`` (n,): angular radius of the beam at the camera (radians).
    """

    x_up: Any
    p_down: Any
    dx_up: Any
    dp_down: Any
    pixel_radius: Any

    @property
    def n(self) -> int:
        return self.x_up.shape[0]


def local_sky_basis(view_dir):
    """Two unit tangents (e_Theta, e_Phi) of the unit sphere at ``view_dir`` (n, 3), in the
    same frame: view = (sin T cos P, sin T sin P, cos T), e_Theta = d view / dT,
    e_Phi = d view / dP / sin T, so (view, e_Theta, e_Phi) is right-handed. At the frame's
    poles (sin T < 1e-12) the frame's x and y legs (times sign(cos T) for x) are used instead.
    Returns (n, 2, 3).
    """
    view = view_dir / jnp.linalg.norm(view_dir, axis=-1, keepdims=True)
    rho = jnp.sqrt(view[:, 0] ** 2 + view[:, 1] ** 2)
    pole = rho < 1e-12
    rho_safe = jnp.where(pole, 1.0, rho)
    cos_p = jnp.where(pole, 1.0, view[:, 0] / rho_safe)
    sin_p = jnp.where(pole, 0.0, view[:, 1] / rho_safe)
    cos_t = view[:, 2]
    e_theta = jnp.stack([cos_t * cos_p, cos_t * sin_p, -rho], axis=-1)
    e_phi = jnp.stack([-sin_p, cos_p, jnp.zeros_like(cos_p)], axis=-1)
    e_theta = jnp.where(
        pole[:, None], jnp.stack([jnp.sign(cos_t), 0 * cos_t, 0 * cos_t], -1), e_theta
    )
    return jnp.stack([e_theta, e_phi], axis=-2)


def p_down_from_view(metric, x_up, coords_from_tetrad, view_dir, energy=1.0):
    """Covariant momentum of the photon that an observer with tetrad ``coords_from_tetrad``
    (n, 4, 4; row a = leg a) at ``x_up`` sees arriving from the unit direction ``view_dir``
    (n, 3, tetrad components): p^a = E (1, -view), p^mu = p^a e_a^mu, p_mu = g_{mu nu} p^nu.
    ``energy`` is the frequency the observer measures (default 1). Shape (n, 4)."""
    p_tetrad = jnp.concatenate([jnp.ones_like(view_dir[:, :1]), -view_dir], axis=-1) * energy
    p_up = jnp.einsum("na,nam->nm", p_tetrad, coords_from_tetrad)
    return jnp.einsum("nmk,nk->nm", metric.g_dd(x_up), p_up)


def observer_beams(metric, x_up, view_dir, *, tetrad=None, tangents=None, pixel_radius=0.0):
    """Beams of an observer at ``x_up`` (n, 4) looking along ``view_dir`` (n, 3).

    **Arguments:**

    * ``metric``: an :class:`metrics.AbstractMetric`.
    * ``x_up`` (n, 4): the camera event.
    * ``view_dir`` (n, 3): unit direction the camera looks (where the light comes from), in
      the tetrad's spatial legs (for :meth:`static_tetrad` of a spherical-type chart:
      (r-hat, theta-hat, phi-hat), so (-1, 0, 0) looks at the centre).
    * ``tetrad``: ``coords_from_tetrad`` (n, 4, 4); default ``metric.static_tetrad(x_up)``.
    * ``tangents`` (n, 2, 3): two orthonormal directions perpendicular to ``view_dir`` (the
      camera angles); default :func:`local_sky_basis` (e_Theta, e_Phi).
    * ``pixel_radius``: scalar or (n,), radians.

    The deviation vectors are ``jax.jvp`` of view -> p_down along the tangents (exact); a
    pinhole has ``dx_up = 0``. Local energy 1.

    **Returns:** :class:`Beams`.

    Example (a static camera at r = 10 in Schwarzschild looking at the hole):

    >>> import jax.numpy as jnp, metrics, geodesic
    >>> x = jnp.array([[0.0, 10.0, jnp.pi / 2, 0.0]])
    >>> beams = observer_beams(metrics.Schwarzschild(), x, jnp.array([[-1.0, 0.0, 0.0]]))
    >>> beams.dp_down.shape
    (1, 2, 4)
    """
    x_up = jnp.asarray(x_up, jnp.float64)
    view_dir = jnp.asarray(view_dir, jnp.float64)
    view_dir = view_dir / jnp.linalg.norm(view_dir, axis=-1, keepdims=True)
    n = x_up.shape[0]
    if tetrad is None:
        tetrad = metric.static_tetrad(x_up)
    if tangents is None:
        tangents = local_sky_basis(view_dir)

    def p_of(view):
        return p_down_from_view(metric, x_up, tetrad, view)

    p_down = p_of(view_dir)
    dp = [jax.jvp(p_of, (view_dir,), (tangents[:, k],))[1] for k in range(2)]
    dp_down = jnp.stack(dp, axis=1)
    radius = jnp.broadcast_to(jnp.asarray(pixel_radius, jnp.float64), (n,))
    return Beams(
        x_up=x_up,
        p_down=p_down,
        dx_up=jnp.zeros_like(dp_down),
        dp_down=dp_down,
        pixel_radius=radius,
    )
