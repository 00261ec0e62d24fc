"""DNGR Fig. 5: the primary caustic of a = 0.999 seen from r_c = 6.03 on the celestial sphere.
G = c = M = 1; angles in degrees.

DNGR (James et al. 2015, CQG 32 065001, Fig. 5 and its inset): a tiny astroid about 0.45 deg
across in both theta' and phi', centred near phi' = -12.3 deg in DNGR's convention (phi'
measured so that the point behind the hole is 0; ours: Delta phi = phi' - phi_c - 180 deg),
theta' = 90 deg. An independent DNGR reimplementation gives theta' in [89.788, 90.212] deg (0.424
deg), phi' over 0.450 deg, centred at Delta phi = 167.697 deg, and the primary critical curve
on the FIDO camera sky 74.855 deg from the hole toward +e_phi, 46.690 toward -e_phi and 60.046
up/down. Caustics do not depend on the camera's velocity, so a ZAMO camera is used.

Ours: along rays of the camera sky at angle chi around the hole's direction (0: +e_phi, 90
deg: north), the primary critical curve is where the beam's minor axis (``geodesic.trace``
deviation vectors, ``beam_minor``) changes sign (the image's parity flips); located by a
coarse grid and regula falsi on its value; the caustic is the set of sky points (theta',
phi') of those rays. The rays are integrated in the Carter/Mino-time flow the renderer uses
(``flow="mino"``) at the trace's tight default tolerances (rtol 1e-10). ``--quick`` searches
24 directions chi, the full run 96 plus refinement around the four extremes; both add chi =
0 and 180 deg (the equatorial cusps) and the vertical directions chi = 90 and 270 deg. A beam
exactly through the Boyer-Lindquist axis fails (status 9: its deviation vectors' phi
components diverge there), and within ~1e-6 rad of it the beam is inaccurate (the up and down
critical points then differ by 1e-3 deg), so the vertical point is extrapolated from the
pairs chi = 90 deg +- 1e-3 and +- 2e-3 rad (Richardson on the pair means: O(eps^4) left),
and the same for 270 deg, where up and down agree to 1e-8 deg.

Independent reference for the equatorial cusps (computed here): for an equatorial
ray (eta = 0) the polar motion linearises to x'' = -(lambda^2 - a^2) x in Mino time (x = cos
theta; Carter's Theta, DNGR A.4 / MTW 33.32), so a thin beam from the camera refocuses in
theta, and the image's parity flips, where sqrt(lambda^2 - a^2) tau = pi, tau the ray's whole
Mino time from the camera through its periastron to infinity (a quadrature of 1/sqrt(R)); the
caustic point is then phi' = -integral of dphi/dtau. :func:`equatorial_critical_point` solves
that with scipy quad and brentq (to ~1e-12). It gives the astroid's phi' extremes, so its
span and centre in phi' exactly: span 0.45111 deg (the reimplementation prints 0.450, 1.1e-3
less, presumably from a sampled curve; DNGR's inset 0.45), centre -12.30312 deg.
"""

from __future__ import annotations

import sys

import numpy as np
import scipy.integrate
import scipy.optimize

from validation import _common

NAME = "dngr_fig5_caustic"
TITLE = "DNGR Fig. 5: primary caustic of a = 0.999 at r_c = 6.03 (astroid 0.45 deg)"
SPIN, R_CAMERA = 0.999, 6.03
#: offset of the vertical directions from the axis (rad): chi = 90, 270 deg +- this and
#: twice this (module docstring)
AXIS_OFFSET = 1e-3


def _zamo_axial_momentum(psi, sign):
    """lambda = p_phi (E = 1) of the ray seen by the equatorial ZAMO camera at angle psi from
    the hole toward sign * e_phi (DNGR A.2, A.10-A.12: n = -N, E_F = 1 / (alpha + omega
    varpi n_phi), p_phi = E_F varpi n_phi)."""
    r, a = R_CAMERA, SPIN
    delta = r * r - 2 * r + a * a
    sigma2 = (r * r + a * a) ** 2 - a * a * delta
    alpha, omega, varpi = r * np.sqrt(delta / sigma2), 2 * a * r / sigma2, np.sqrt(sigma2) / r
    n_phi = -sign * np.sin(psi)
    return varpi * n_phi / (alpha + omega * varpi * n_phi)


def _equatorial_ray(lam):
    """(Mino time tau, phi swept) of the equatorial ray with p_phi = lam (E = 1) from the
    camera inward through its periastron to infinity, by quadrature in u = 1/r: U(u) =
    u^4 R(1/u) = (1 + B u^2)^2 - K u^2 (1 - 2u + a^2 u^2), B = a (a - lam), K = (lam - a)^2
    (metrics/kerr_mino.py), dphi/dtau = lam - a + a (1 + (a^2 - a lam) u^2) / (1 - 2u +
    a^2 u^2); u = u_max - s^2 near the turning point u_max, with U / (u - u_max) divided out
    so that the integrand is regular."""
    a = SPIN
    b, k = a * (a - lam), (lam - a) ** 2
    coefficients = [b * b - k * a * a, 2 * k, 2 * b - k, 0.0, 1.0]
    roots = np.roots(coefficients)
    u_max = min(x.real for x in roots if abs(x.imag) < 1e-12 and x.real > 0)
    quotient, _ = np.polydiv(coefficients, [1.0, -u_max])

    def dphi(u):
        return lam - a + a * (1 + (a * a - a * lam) * u * u) / (1 - 2 * u + a * a * u * u)

    def leg(f, u_start):
        def integrand(s):
            u = u_max - s * s
            return 2 * f(u) / np.sqrt(-np.polyval(quotient, u))

        return scipy.integrate.quad(
            integrand, 0.0, np.sqrt(u_max - u_start), epsabs=0, epsrel=1e-13, limit=200
        )[0]

    tau = leg(lambda u: 1.0, 0.0) + leg(lambda u: 1.0, 1 / R_CAMERA)
    phi = leg(dphi, 0.0) + leg(dphi, 1 / R_CAMERA)
    return tau, phi


def equatorial_critical_point(sign):
    """(psi, Delta phi') in degrees of the primary critical curve and caustic for the
    equatorial direction chi = 0 (sign +1, toward +e_phi) or 180 deg (sign -1): the root of
    sqrt(lambda^2 - a^2) tau(psi) = pi (see the module docstring)."""

    def refocus(psi_deg):
        lam = _zamo_axial_momentum(np.radians(psi_deg), sign)
        return np.sqrt(lam * lam - SPIN**2) * _equatorial_ray(lam)[0] - np.pi

    bracket = (65.0, 85.0) if sign > 0 else (40.0, 55.0)
    psi = scipy.optimize.brentq(refocus, *bracket, xtol=1e-12)
    phi = _equatorial_ray(_zamo_axial_momentum(np.radians(psi), sign))[1]
    return psi, float(np.degrees(-phi) % 360.0)


def _view(psi, chi):
    """Directions N (FIDO r, theta, phi legs) at angle psi from the hole, azimuth chi, and
    the tangents dN/dpsi, dN/dchi / sin psi."""
    n = np.stack([-np.cos(psi), -np.sin(psi) * np.sin(chi), np.sin(psi) * np.cos(chi)], -1)
    t1 = np.stack([np.sin(psi), -np.cos(psi) * np.sin(chi), np.cos(psi) * np.cos(chi)], -1)
    t2 = np.stack([0 * psi, -np.cos(chi), -np.sin(chi)], -1)
    return n, np.stack([t1, t2], axis=-2)


def trace_directions(psi, chi):
    import jax.numpy as jnp

    import metrics
    from geodesic import Stops, TraceSettings, observer_beams, trace

    metric = metrics.Kerr(spin=SPIN)
    x = np.tile([0.0, R_CAMERA, np.pi / 2, 0.0], (len(psi), 1))
    view, tangents = _view(np.asarray(psi), np.asarray(chi))
    beams = observer_beams(
        metric,
        x,
        view,
        tetrad=metric.zamo_tetrad(jnp.asarray(x)),
        tangents=tangents,
        pixel_radius=1.0,
    )
    return trace(metric, beams, Stops(r_escape=1e4), TraceSettings(flow="mino"))


def critical_curve(chi, iterations=6):
    """psi (rad) of the primary critical curve along each chi: the outermost sign change of
    ``beam_minor`` on a coarse grid of psi, then regula falsi (Illinois) on its value, which
    crosses zero linearly there (a fold). NaN where no sign change is found."""
    estimate = np.radians(60.4 + 14.1 * np.cos(chi))  # the reimplementation's three values
    grid = np.linspace(-7.0, 12.0, 9)
    psi = estimate[:, None] + np.radians(grid)[None, :]
    minor = np.asarray(trace_directions(psi.ravel(), np.repeat(chi, len(grid))).beam_minor)
    minor = minor.reshape(psi.shape)
    change = np.sign(minor[:, :-1]) != np.sign(minor[:, 1:])
    # the outermost change (largest psi): the primary curve
    k = np.where(change.any(axis=1), change.shape[1] - 1 - np.argmax(change[:, ::-1], axis=1), -1)
    rows = np.arange(len(chi))
    found = k >= 0
    k = np.maximum(k, 0)
    a, b = psi[rows, k], psi[rows, k + 1]
    fa, fb = minor[rows, k], minor[rows, k + 1]
    side = np.zeros(len(chi))
    with np.errstate(invalid="ignore", divide="ignore"):  # rows without a bracket: NaN
        for _ in range(iterations):
            c = np.where(fb != fa, b - fb * (b - a) / (fb - fa), 0.5 * (a + b))
            fc = np.asarray(trace_directions(c, chi).beam_minor)
            left = np.sign(fc) == np.sign(fa)
            # Illinois: halve the stale end's value when the same end is kept twice
            fb_new = np.where(left, fb, fc)
            fa_new = np.where(left, fc, fa)
            fb_new = np.where(left & (side == 1), 0.5 * fb_new, fb_new)
            fa_new = np.where(~left & (side == -1), 0.5 * fa_new, fa_new)
            a, b = np.where(left, c, a), np.where(left, b, c)
            fa, fb = fa_new, fb_new
            side = np.where(left, 1, -1)
        c = np.where(fb != fa, b - fb * (b - a) / (fb - fa), 0.5 * (a + b))
    return np.where(found & (np.abs(b - a) < 1e-3), c, np.nan)


def caustic(chi):
    psi = critical_curve(chi)
    ok = np.isfinite(psi)
    hits = trace_directions(np.where(ok, psi, 1.0), chi)
    theta = np.degrees(np.asarray(hits.sky_theta))
    dphi = np.degrees(np.asarray(hits.sky_phi)) % 360.0
    return psi, np.where(ok, theta, np.nan), np.where(ok, dphi, np.nan)


def run(quick=False, out=_common.DEFAULT_OUT):
    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    n_chi = 24 if quick else 96
    # half a step off the poles, plus the equatorial directions chi = 0 and 180 deg and the
    # vertical ones as pairs AXIS_OFFSET either side of the axis (module docstring)
    offsets = AXIS_OFFSET * np.array([-1.0, 1.0, -2.0, 2.0])
    vertical = np.concatenate([0.5 * np.pi + offsets, 1.5 * np.pi + offsets])
    chi = np.concatenate([(np.arange(n_chi) + 0.5) * 2 * np.pi / n_chi, [0.0, np.pi], vertical])
    psi, theta, dphi = caustic(chi)

    def on_axis(four):  # Richardson: the pair means at eps and 2 eps, O(eps^4) left
        near, far = np.mean(four[:2]), np.mean(four[2:])
        return float(np.degrees((4 * near - far) / 3))

    psi_up, psi_down = on_axis(psi[-8:-4]), on_axis(psi[-4:])
    if not quick:  # refine around the extremes (the astroid's cusps)
        extra = []
        step = 2 * np.pi / n_chi
        for values in (theta, -theta, dphi, -dphi):
            k = int(np.nanargmax(values))
            # 12 offsets, none zero: never lands on chi[k] +- AXIS_OFFSET's axis
            extra.append(chi[k] + np.linspace(-1.4 * step, 1.4 * step, 12))
        chi2 = np.concatenate(extra)
        psi2, theta2, dphi2 = caustic(chi2)
        chi, psi = np.concatenate([chi, chi2]), np.concatenate([psi, psi2])
        theta, dphi = np.concatenate([theta, theta2]), np.concatenate([dphi, dphi2])
    ok = np.isfinite(theta)
    theta_min, theta_max = float(np.nanmin(theta)), float(np.nanmax(theta))
    phi_min, phi_max = float(np.nanmin(dphi)), float(np.nanmax(dphi))
    centre = 0.5 * (phi_max + phi_min)
    psi_deg = np.degrees(psi)
    # the independent quadrature of the equatorial cusps (module docstring)
    (psi_0, phi_0), (psi_180, phi_180) = (
        equatorial_critical_point(+1),
        equatorial_critical_point(-1),
    )
    reimpl = "DNGR Fig. 5 reimplementation (3 decimals)"
    half_unit = (
        "half a unit of the reimplementation's third decimal, plus 1e-4 for our cusp sampling"
    )
    # the sky map's contract: 1e-7 rad (docs/architecture.md, "EXR channels") on each end
    map_deg = float(np.degrees(1e-7))
    quad = "Mino-time quadrature of the equatorial ray (this script, module docstring)"
    theta_tol = 0.06 if quick else 6e-4
    theta_why = "24 directions sample the theta' cusps coarsely (quick)" if quick else half_unit
    rows = [
        _common.row(
            "caustic theta' min (deg)", 89.788, theta_min, theta_tol, source=reimpl, why=theta_why
        ),
        _common.row(
            "caustic theta' max (deg)", 90.212, theta_max, theta_tol, source=reimpl, why=theta_why
        ),
        _common.row(
            "caustic span in phi' (deg)",
            0.45,
            phi_max - phi_min,
            5e-3,
            source="DNGR 2015 Fig. 5 inset (2 digits, 0.45 deg)",
            why="half a unit of DNGR's second digit (the reimplementation's 0.450 "
            "is from a sampled curve, 1.1e-3 below the quadrature)",
        ),
        _common.row(
            "caustic span in phi' vs quadrature (deg)",
            phi_0 - phi_180,
            phi_max - phi_min,
            2 * map_deg,
            source=quad,
            why="the sky map's 1e-7 rad contract on each end",
        ),
        _common.row(
            "caustic centre, DNGR phi' = Delta phi - 180 (deg)",
            -12.3,
            centre - 180,
            0.05,
            source="DNGR 2015 Fig. 5 inset (-12.3 deg)",
            why="half a unit of DNGR's printed digit",
        ),
        _common.row(
            "caustic centre phi' vs reimplementation (deg)",
            -12.303,
            centre - 180,
            6e-4,
            source="DNGR Fig. 5 reimplementation (167.697 - 180)",
            why=half_unit,
        ),
        _common.row(
            "caustic centre phi' vs quadrature (deg)",
            0.5 * (phi_0 + phi_180) - 180,
            centre - 180,
            map_deg,
            source=quad,
            why="the sky map's 1e-7 rad contract",
        ),
        _common.row(
            "caustic centre theta' (deg)",
            90.0,
            0.5 * (theta_max + theta_min),
            0.02 if quick else 1e-4,
            source="symmetry about the equator",
            why="the centre of the sampled theta' cusps",
        ),
        _common.row(
            "directions with a critical point found",
            float(len(chi)),
            float(ok.sum()),
            0,
            source="every direction must bracket the curve",
            why="a count",
        ),
    ]
    for chi_deg, ref, exact in ((0.0, 74.855, psi_0), (180.0, 46.690, psi_180)):
        k = int(np.argmin(np.abs(np.degrees(chi) - chi_deg)))
        rows.append(
            _common.row(
                f"critical curve psi at chi = {chi_deg:g} deg",
                ref,
                psi_deg[k],
                6e-4,
                source=reimpl,
                why=half_unit,
            )
        )
        rows.append(
            _common.row(
                f"critical curve psi at chi = {chi_deg:g} deg vs quadrature",
                exact,
                psi_deg[k],
                1e-6,
                source=quad,
                why="regula falsi on beam_minor converged far below; the "
                "quadrature is good to ~1e-12",
            )
        )
    for label, value in (("90 deg (up)", psi_up), ("270 deg (down)", psi_down)):
        rows.append(
            _common.row(
                f"critical curve psi at chi = {label}",
                60.046,
                value,
                6e-4,
                source=reimpl,
                why=half_unit,
            )
        )
    rows.append(
        _common.row(
            "critical psi up minus down (deg)",
            0.0,
            psi_up - psi_down,
            1e-6,
            source="symmetry about the equator (rays over the north and the south pole)",
            why="regula falsi converged far below",
        )
    )

    def draw(plt):
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8, 3.5))
        order = np.argsort(chi)
        ax1.plot(np.degrees(chi[order]), psi_deg[order], ".")
        ax1.set_xlabel("chi (deg, 0 = +e_phi, 90 = north)")
        ax1.set_ylabel("critical curve psi (deg)")
        ax2.plot(dphi[order] - 180, theta[order], ".-", lw=0.5)
        ax2.set_xlabel("DNGR phi' (deg)")
        ax2.set_ylabel("theta' (deg)")
        ax2.invert_yaxis()
        ax2.set_title("primary caustic (DNGR Fig. 5 inset)", fontsize=9)
        return fig

    return check.finish(
        rows, draw=draw, data={"chi": chi, "psi_deg": psi_deg, "theta_deg": theta, "dphi_deg": dphi}
    )


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
