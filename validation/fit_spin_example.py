"""Fit the spin of a Kerr black hole to a target image of its shadow, by gradient descent (torch).

Run: ``.venv/bin/python validation/fit_spin_example.py`` (about a minute on 2 cores).

Units G = c = M = 1, signature (-, +, +, +), Boyer-Lindquist chart. A ZAMO camera at r = 15 on
the equator looks at the hole through a 24 x 24 pinhole grid (40 deg field of view). The target
is the shadow traced at a/M = 0.9 (``geodesic.trace``: status HORIZON = in the shadow); the fit
starts from a/M = 0.3.

**The discontinuous integrand.** A pixel is in the shadow or not: the traced image is a step
function of the spin, whose derivative is 0 almost everywhere (and a delta at the edge), so no
gradient of a traced pixel count can drive a fit. This example smooths the edge instead of the
image: a backward ray from the camera is captured iff its radial potential (Carter 1968; Bardeen
1973; MTW 33.33)

    R(r) = [(r^2 + a^2) E - a L_z]^2 - Delta [Q + (L_z - a E)^2]

has no turning point between the horizon and the camera, i.e. iff the *margin*
m = min_r R(r) / r^4 over r in [r_+, r_camera] is positive. m is a smooth function of the
pixel's constants (E, L_z, Q), which come by autodiff from the camera's ZAMO frame and hence
from the spin. The soft shadow is sigmoid(m / width) with the min taken as a soft-min
(log-sum-exp over a radius grid); as width -> 0 it tends to the traced image (checked below
against the traced statuses). The loss is the mean squared difference to the target image;
its gradient is tested against a finite difference in tests/unit/test_backends.py.
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import metrics  # noqa: E402
from geodesic.rays import observer_beams_torch  # noqa: E402

R_CAMERA = 15.0
SIZE = 24
FOV = math.radians(40.0)
#: sigmoid width of the soft edge, in units of the margin R / r^4 (~E^2 = 1 far away)
EDGE_WIDTH = 0.01
#: soft-min temperature (same units), and the radius samples of the min
SOFTMIN_WIDTH = 1e-3
N_RADII = 400


def pixel_views(size=SIZE, fov=FOV):
    """Unit view directions (size^2, 3) in the ZAMO legs (r-hat, theta-hat, phi-hat)."""
    half = math.tan(0.5 * fov)
    u = np.linspace(-half, half, size)
    uu, vv = np.meshgrid(u, u, indexing="xy")
    view = np.stack([-np.ones_like(uu), -vv, uu], axis=-1).reshape(-1, 3)
    return view / np.linalg.norm(view, axis=-1, keepdims=True)


def camera_event(n):
    return np.tile([0.0, R_CAMERA, 0.5 * math.pi, 0.0], (n, 1))


def capture_margin(spin):
    """Soft-min over r of R(r) / r^4 for every pixel (size^2,), differentiable in ``spin``."""
    metric = metrics.Kerr(spin=spin)
    views = pixel_views()
    beams = observer_beams_torch(metric, camera_event(len(views)), views)
    p, x = beams.p_down, beams.x_up
    energy, l_z = -p[:, 0], p[:, 3]
    q = metric.conserved(x, p)["Q"]
    a = metric.a
    r_plus = metric.horizon_radius()
    s = torch.linspace(0.0, 1.0, N_RADII, dtype=torch.float64)
    r = (r_plus * 1.001 + s * (R_CAMERA - r_plus * 1.001))[None, :]
    delta = r**2 - 2.0 * r + a**2
    big_r = ((r**2 + a**2) * energy[:, None] - a * l_z[:, None]) ** 2 - delta * (
        q[:, None] + (l_z[:, None] - a * energy[:, None]) ** 2
    )
    scaled = big_r / r**4
    return -SOFTMIN_WIDTH * (torch.logsumexp(-scaled / SOFTMIN_WIDTH, dim=-1) - math.log(N_RADII))


def soft_shadow(spin):
    """Soft shadow image (size^2,) in [0, 1]: 1 inside (captured)."""
    return torch.sigmoid(capture_margin(spin) / EDGE_WIDTH)


def objective(spin, target):
    """Mean squared difference between the soft shadow at ``spin`` and ``target``."""
    return torch.mean((soft_shadow(spin) - target) ** 2)


def traced_shadow(spin):
    """The hard shadow (size^2,) bool from the tracer (jax backend, statuses)."""
    import jax.numpy as jnp

    from geodesic import Status, Stops, observer_beams, to_numpy, trace

    metric = metrics.Kerr(spin=spin)
    x = jnp.asarray(camera_event(SIZE * SIZE))
    beams = observer_beams(metric, x, jnp.asarray(pixel_views()), tetrad=metric.zamo_tetrad(x))
    hits = to_numpy(trace(metric, beams, Stops(r_escape=1e3), backend="jax"))
    return hits.status == int(Status.HORIZON)


def fit(target, start=0.3, steps=60, learning_rate=0.05):
    """Adam on :func:`objective` from a/M = ``start``; returns the spins after each step."""
    spin = torch.tensor(start, dtype=torch.float64, requires_grad=True)
    optimiser = torch.optim.Adam([spin], lr=learning_rate)
    history = []
    for _ in range(steps):
        optimiser.zero_grad()
        loss = objective(spin, target)
        loss.backward()
        optimiser.step()
        with torch.no_grad():
            spin.clamp_(0.0, 0.998)
        history.append((spin.item(), loss.item()))
    return history


def main():
    true_spin = 0.9
    target_hard = traced_shadow(true_spin)
    soft_true = soft_shadow(torch.tensor(true_spin, dtype=torch.float64)).detach().numpy()
    agree = np.mean((soft_true > 0.5) == target_hard)
    print(f"soft edge vs traced shadow at a = {true_spin}: {100 * agree:.1f}% of pixels agree")
    target = torch.as_tensor(target_hard.astype(np.float64))
    history = fit(target)
    for step in range(0, len(history), 10):
        spin, loss = history[step]
        print(f"step {step:2d}  a/M = {spin:.4f}  loss = {loss:.5f}")
    print(f"fitted a/M = {history[-1][0]:.4f} (target {true_spin})")


if __name__ == "__main__":
    main()
