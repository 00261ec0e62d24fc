"""Frame math of a camera moving through a local observer's frame (DNGR appendix A.1).

Shared by the Kerr camera and the wormhole camera: everything here is flat-space special
relativity in one observer's orthonormal frame, independent of the metric.

Conventions. Spatial vectors are 3-arrays of components on an orthonormal spatial triad (for
the Kerr camera: the FIDO legs (e_r-hat, e_theta-hat, e_phi-hat) of DNGR A.3, or the camera's
own legs, the boost of those along its velocity). ``look`` directions N point from the camera to
the sky point that is seen (the direction one looks in); the photon propagates along n = -N.
The camera moves with speed ``beta`` (signed, |beta| < 1, c = 1) along the unit vector
``b_hat`` relative to the reference observer.

??? cite
    James, von Tunzelmann, Franklin & Thorne 2015, "Gravitational lensing by spinning black holes
    in astrophysics, and in the movie Interstellar", CQG 32, 065001 ("DNGR"), eqs. A.8-A.10, A.16.
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from geodesic.rendering import dot, normalize

#: largest |beta| the frame math accepts; faster inputs (e.g. a "static" camera inside the
#: ergosphere, where no static observer exists) are clipped here so results stay finite
MAX_SPEED = 1.0 - 1e-12


def sky_direction(theta_cs, phi_cs):
    """DNGR (A.8): the unit look direction N = (sin th cos ph, sin th sin ph, cos th) on the
    camera's (e_x, e_y, e_z) basis, for camera-sky angles (theta_cs, phi_cs) in radians."""
    s = jnp.sin(theta_cs)
    return jnp.stack([s * jnp.cos(phi_cs), s * jnp.sin(phi_cs), jnp.cos(theta_cs)], axis=-1)


def dngr_camera_basis(b_hat):
    """DNGR's camera basis (A.10 columns) as ``triad_from_camera`` (*b, 3, 3): column j is e_x,
    e_y, e_z in the triad's components; e_y = B, e_x in the (e_r, e_phi) plane,
    e_z = e_x x e_y:

        e_x = (B_phi/kappa, 0, -B_r/kappa),  e_y = B,  e_z = (B_r B_theta/kappa, -kappa,
        B_theta B_phi/kappa),   kappa = sqrt(B_r^2 + B_phi^2).

    For B = e_phi: e_x = e_r, e_y = e_phi, e_z = -e_theta (north). Where B is along +-e_theta
    (kappa = 0, A.10 singular) e_x = e_r is used, so the result stays a rotation.
    """
    b_hat = normalize(b_hat)
    b_r, b_phi = b_hat[..., 0], b_hat[..., 2]
    kappa2 = b_r**2 + b_phi**2
    degenerate = kappa2 < 1e-24
    kappa = jnp.sqrt(jnp.where(degenerate, 1.0, kappa2))
    c_phi = jnp.where(degenerate, 1.0, b_phi / kappa)  # e_x = (c_phi, 0, -c_r)
    c_r = jnp.where(degenerate, 0.0, b_r / kappa)
    zero = jnp.zeros_like(b_r)
    e_x = jnp.stack([c_phi, zero, -c_r], axis=-1)
    e_z = jnp.cross(e_x, b_hat)
    return jnp.stack([e_x, b_hat, e_z], axis=-1)


def aberrate(n_camera, b_hat, beta):
    """Photon propagation direction seen by the reference observer, from the direction
    ``n_camera`` (*b, 3) seen by a camera moving at ``beta`` along ``b_hat``; DNGR (A.9) in
    vector form (any orthonormal basis, B not necessarily e_y):

        n_par = (n'_par + beta) / (1 + beta n'_par),
        n_perp = sqrt(1 - beta^2) n'_perp / (1 + beta n'_par),   n'_par = n' . B.

    With (e_x, e_y, e_z) = DNGR's basis and n' = -N this is (A.9) exactly.
    """
    b_hat = jnp.broadcast_to(normalize(b_hat), n_camera.shape)
    beta = jnp.clip(beta, -MAX_SPEED, MAX_SPEED)
    n_par = dot(n_camera, b_hat)
    n_perp = n_camera - n_par[..., None] * b_hat
    denominator = 1.0 + beta * n_par
    par = (n_par + beta) / denominator
    perp_scale = jnp.sqrt(1.0 - beta**2) / denominator
    return par[..., None] * b_hat + perp_scale[..., None] * n_perp


def doppler_factor(n_camera, b_hat, beta):
    """E_camera / E_reference = sqrt(1 - beta^2) / (1 + beta n'.B) for a photon propagating
    along ``n_camera`` in the camera frame: the first factor of DNGR (A.16) (there n'.B = -N_y).
    Above 1 (blueshift) for light met head-on (n'.B = -1: sqrt((1 + beta) / (1 - beta)))."""
    beta = jnp.clip(beta, -MAX_SPEED, MAX_SPEED)
    b_hat = jnp.broadcast_to(normalize(b_hat), n_camera.shape)
    return jnp.sqrt(1.0 - beta**2) / (1.0 + beta * dot(n_camera, b_hat))


def relative_speed(beta_a, beta_b):
    """Collinear relativistic velocity subtraction: the speed of a relative to b,
    (beta_a - beta_b) / (1 - beta_a beta_b), both measured along the same line by one observer."""
    return (beta_a - beta_b) / (1.0 - beta_a * beta_b)


def view_basis(forward, up):
    """An orthonormal right-handed view basis (forward, right, true_up), each (*b, 3), with
    right = forward x up: image x to the right and y up as the camera sees them (not mirrored).
    Where ``up`` is parallel to ``forward`` another up is taken, so the basis stays finite."""
    forward = normalize(forward)
    right = jnp.cross(forward, normalize(up))
    fallback = jnp.cross(forward, jnp.broadcast_to(jnp.asarray([0.0, 0.0, 1.0]), forward.shape))
    fallback = jnp.where(
        (dot(fallback, fallback) > 1e-12)[..., None],
        fallback,
        jnp.cross(forward, jnp.broadcast_to(jnp.asarray([1.0, 0.0, 0.0]), forward.shape)),
    )
    right = normalize(jnp.where((dot(right, right) > 1e-20)[..., None], right, fallback))
    return forward, right, jnp.cross(right, forward)


def film_directions(pixel_xy, view, width, height, film_extent=None):
    """Look directions (*b, 3) of film positions ``pixel_xy`` (*b, 2) (pixels from the top-left
    corner, x right, y down) and the unit sky tangents (t_right, t_up) there, in the frame of
    the ``view`` basis (forward, right, up). ``film_extent`` = (half width, half height) of a
    pinhole's film at unit distance; None for the full-sky equirectangular projection (polar
    angle from ``up`` down the image, azimuth across it, ``forward`` at the centre)."""
    x, y = pixel_xy[..., 0], pixel_xy[..., 1]
    forward, right, up = (jnp.broadcast_to(v, x.shape + (3,)) for v in view)
    if film_extent is not None:
        half_w, half_h = film_extent
        big_x = (2.0 * x / width - 1.0) * half_w
        big_y = (1.0 - 2.0 * y / height) * half_h
        look = normalize(forward + big_x[..., None] * right + big_y[..., None] * up)
        t_right = normalize(right - dot(right, look)[..., None] * look)
    else:
        theta_v = math.pi * y / height
        psi = 2.0 * math.pi * x / width - math.pi
        s = jnp.sin(theta_v)[..., None]
        c_psi, s_psi = jnp.cos(psi)[..., None], jnp.sin(psi)[..., None]
        look = jnp.cos(theta_v)[..., None] * up + s * (c_psi * forward + s_psi * right)
        t_right = -s_psi * forward + c_psi * right
    return look, t_right, jnp.cross(t_right, look)
