"""Benchmark: Kerr a = 0.9 rays and beams through geodesic.trace, with their accuracy.

A static camera at Boyer-Lindquist r = 30, inclination 80 deg, looking at the hole with a
30 deg horizontal field of view, escape radius 1000 M; SIZE x SIZE pixels (default 512).
Reports, for rays and for beams: the first call apart (compile + one working batch), wall and
CPU microseconds per ray / beam, steps per ray (accepted + rejected: mean, max), the status
histogram; then the accuracy against a reference traced with Hamilton's equations at rtol
``--ref-rtol`` (default 1e-12) on an even sample of ``--sample`` pixels: the largest angle
between the sky directions (rad), how many sky rays are over 1e-6 rad and the smallest sky
footprint among them (see ``compare``), the largest error relative to the footprint, status
mismatches, and the largest relative error of the beam's semi-axes; and the peak memory
(ru_maxrss).

    .venv/bin/python benchmarks/bench_kerr.py --size 128   # the renderer's settings
    .venv/bin/python benchmarks/bench_kerr.py --size 128 --flow hamiltonian --rtol 1e-10 \
        --deviation-weight 1 --locate   # the engine's tight defaults (TraceSettings())
    .venv/bin/python benchmarks/bench_kerr.py --refine-footprint 1 --sample 8192
        # wide beams traced again at 0.1 x the tolerances (TraceSettings.refine_footprint)

CPU time (this process's threads plus its tracing workers') is printed beside wall time
because the machine may be shared; compare settings within one run. ``--parallel threads`` or
``processes`` (default: the render settings') chooses how the ``--threads`` parts run
(:mod:`geodesic.runtime._parallel`); the peak memory line then adds each worker's peak (VmHWM).
"""

from __future__ import annotations

import argparse
import resource
import time

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

from _proc import proc_field  # noqa: E402  (benchmarks/ is the script's folder)

import metrics  # noqa: E402
from geodesic import (  # noqa: E402
    RENDER_TRACE_SETTINGS,
    IntegratorSettings,  # noqa: E402
    Stops,  # noqa: E402
    TraceSettings,
    observer_beams,  # noqa: E402
    trace,
)
from geodesic.runtime import shutdown_workers, worker_pids  # noqa: E402


def cpu_seconds():
    """CPU time of this process and of its live tracing workers (s)."""
    return time.process_time() + sum(proc_field(pid, "cpu") or 0.0 for pid in worker_pids())


def camera_views(size, fov_deg):
    """Pinhole view directions in the static frame (r-hat, theta-hat, phi-hat): forward is
    -r-hat, image x along +phi-hat, image y up (-theta-hat, toward the north pole)."""
    half = np.tan(np.radians(fov_deg) / 2)
    u = (np.arange(size) + 0.5) / size * 2 - 1
    xs, ys = np.meshgrid(u * half, -u * half)
    view = np.stack([-np.ones_like(xs), -ys, xs], axis=-1).reshape(-1, 3)
    return view / np.linalg.norm(view, axis=-1, keepdims=True)


def sky_vectors(hits):
    """Unit Cartesian sky directions (n, 3) from the hits' (sky_theta, sky_phi)."""
    theta, phi = np.asarray(hits.sky_theta), np.asarray(hits.sky_phi)
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], -1)


def compare(hits, ref, rows, bound=1e-6):
    """Accuracy of ``hits`` on ``rows`` against ``ref`` (traced with beams) as a dict: the
    largest angle on the sky (rad), status mismatches, the rays over ``bound`` rad with the
    smallest sky footprint (reference beam semi-major axis, rad) among them, the largest
    error relative to the footprint, and the largest relative error of the beam's semi-axes
    (0 when ``hits`` has no beams).

    Rays that skim the photon orbit amplify any integration error by their lensing: the same
    amplification makes their pixel's footprint on the sky huge, so the error that shows in an
    image is the one relative to the footprint."""
    status, status_ref = np.asarray(hits.status)[rows], np.asarray(ref.status)
    both = (status == 0) & (status_ref == 0)
    cos = np.clip(np.sum(sky_vectors(hits)[rows] * sky_vectors(ref), -1), -1.0, 1.0)
    # arccos loses digits near 1: use the chord for small angles
    chord = np.linalg.norm(sky_vectors(hits)[rows] - sky_vectors(ref), axis=-1)
    angle = np.where(cos > 0.99, 2 * np.arcsin(np.minimum(chord / 2, 1.0)), np.arccos(cos))
    angle, footprint = angle[both], np.asarray(ref.beam_major)[both]
    over = angle > bound
    out = dict(
        angle=float(angle.max()) if both.any() else 0.0,
        mismatches=int(np.sum(status != status_ref)),
        sky=int(both.sum()),
        over=int(over.sum()),
        over_footprint=float(footprint[over].min()) if over.any() else float("nan"),
        relative=float(np.max(angle / footprint)) if both.any() else 0.0,
        beam=0.0,
    )
    if np.any(np.asarray(hits.beam_major)[rows][both] != 0):
        # sky rays only: horizon rays carry zero axes (0/0)
        rel = [
            np.abs(np.asarray(getattr(hits, k))[rows][both] / np.asarray(getattr(ref, k))[both] - 1)
            for k in ("beam_major", "beam_minor")
        ]
        out["beam"] = float(np.nanmax(np.concatenate(rel)))
    return out


def timed_trace(metric, beams, stops, settings):
    t_wall, t_cpu = time.perf_counter(), cpu_seconds()
    hits = trace(metric, beams, stops, settings)
    jax.block_until_ready(hits.sky_theta)
    return hits, time.perf_counter() - t_wall, cpu_seconds() - t_cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument(
        "--rtol",
        type=float,
        default=None,
        help="default: the render settings' (RENDER_TRACE_SETTINGS)",
    )
    parser.add_argument(
        "--locate", action="store_true", help="locate the sky and horizon crossings (root search)"
    )
    parser.add_argument("--flow", default=None, help="auto | mino | hamiltonian")
    parser.add_argument("--method", default=None, help="dopri5 | dop853")
    parser.add_argument("--deviation-weight", type=float, default=None)
    parser.add_argument(
        "--max-step-fraction", type=float, default=-1.0, help="negative: the default; 0: no cap"
    )
    parser.add_argument("--event-tol", type=float, default=None)
    parser.add_argument("--slots", type=int, default=1024)
    parser.add_argument("--chunk", type=int, default=None)
    parser.add_argument("--sample", type=int, default=1024, help="pixels in the reference")
    parser.add_argument("--ref-rtol", type=float, default=1e-12)
    parser.add_argument("--no-beams", action="store_true")
    parser.add_argument("--no-reference", action="store_true")
    parser.add_argument(
        "--parallel",
        default=None,
        choices=("threads", "processes"),
        help="how the parts run (default: the render settings')",
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=None,
        help="parts traced at once (default: the render settings')",
    )
    parser.add_argument(
        "--refine-footprint",
        type=float,
        default=None,
        help="retrace sky beams with a wider footprint (rad) at a tighter "
        "tolerance (TraceSettings.refine_footprint; beams only)",
    )
    opts = parser.parse_args()

    metric = metrics.Kerr(spin=0.9)
    stops = Stops(r_escape=1000.0)
    view = camera_views(opts.size, 30.0)
    n = len(view)
    x = np.tile([0.0, 30.0, np.radians(80.0), 0.0], (n, 1))
    pixel_radius = np.radians(30.0) / opts.size / 2
    beams = observer_beams(metric, x, view, pixel_radius=pixel_radius)
    base = RENDER_TRACE_SETTINGS  # what the renderer uses
    changes = dict(slots=opts.slots)
    integrator = base.integrator
    if opts.rtol is not None:
        integrator = IntegratorSettings(rtol=opts.rtol, atol=opts.rtol * 1e-2)
    if opts.method is not None:
        integrator = IntegratorSettings(**{**integrator.__dict__, "method": opts.method})
    if opts.event_tol is not None:
        integrator = IntegratorSettings(**{**integrator.__dict__, "event_tol": opts.event_tol})
    changes["integrator"] = integrator
    if opts.flow is not None:
        changes["flow"] = opts.flow
    if opts.deviation_weight is not None:
        changes["deviation_error_weight"] = opts.deviation_weight
    if opts.max_step_fraction >= 0:
        changes["max_step_fraction"] = opts.max_step_fraction or None
    if opts.locate:
        changes["locate_sky_and_horizon"] = True
    if opts.chunk is not None:
        changes["chunk"] = opts.chunk
    if opts.parallel is not None:
        changes["parallel"] = opts.parallel
    if opts.threads is not None:
        changes["threads"] = opts.threads
    if opts.refine_footprint is not None:
        changes["refine_footprint"] = opts.refine_footprint
    base = TraceSettings(**{**base.__dict__, **changes})
    rows = np.unique(np.linspace(0, n - 1, min(opts.sample, n)).astype(int))
    sample = jax.tree_util.tree_map(lambda a: a[rows], beams)
    kinds = [("ray", False)] + ([] if opts.no_beams else [("beam", True)])
    ref = None
    print(
        f"Kerr a=0.9, r=30, incl 80 deg, fov 30 deg, {opts.size}x{opts.size} = {n} pixels, "
        f"r_escape 1000, flow {base.flow}, rtol {base.integrator.rtol:g}, atol "
        f"{base.integrator.atol:g}, deviation weight {base.deviation_error_weight:g}, "
        f"max step fraction {base.max_step_fraction}, slots {base.slots}, chunk "
        f"{base.chunk}, sky/horizon located {base.locate_sky_and_horizon}, {base.threads} "
        f"{base.parallel}, refine footprint {base.refine_footprint}, "
        f"{jax.device_count()} device(s)"
    )
    for name, with_beams in kinds:
        settings = TraceSettings(**{**base.__dict__, "beams": with_beams})
        # the first call compiles for this many rays (the on-device queue's length is part
        # of the compiled shapes), and is timed apart
        warm = n
        _, t_first, _ = timed_trace(metric, beams, stops, settings)
        hits, t_wall, t_cpu = timed_trace(metric, beams, stops, settings)
        steps = np.asarray(hits.steps) + np.asarray(hits.rejected)
        status, counts = np.unique(np.asarray(hits.status), return_counts=True)
        hist = ", ".join(f"{int(s)}:{int(c)}" for s, c in zip(status, counts))
        print(
            f"{name:5s}: first call {t_first:6.2f} s (compile + {warm}), then {t_wall:7.2f} s "
            f"wall -> {1e6 * t_wall / n:8.1f} us per {name} ({1e6 * t_cpu / n:8.1f} us CPU); "
            f"steps mean {steps.mean():.1f} max {steps.max()}; status {hist}",
            flush=True,
        )
        if opts.no_reference:
            continue
        if ref is None:  # with beams for both: the rays' footprints on the sky
            ref = trace(
                metric,
                sample,
                stops,
                TraceSettings(
                    integrator=IntegratorSettings(rtol=opts.ref_rtol, atol=opts.ref_rtol * 1e-2),
                    flow="hamiltonian",
                    beams=True,
                    deviation_error_weight=1.0,
                ),
            )
        acc = compare(hits, ref, rows)
        print(
            f"       vs Hamiltonian rtol {opts.ref_rtol:g} on {len(rows)} pixels: sky "
            f"direction max error {acc['angle']:.2e} rad, {acc['over']} of {acc['sky']} sky "
            f"rays over 1e-6 rad"
            + (
                f" (their footprints on the sky >= {acc['over_footprint']:.3g} rad)"
                if acc["over"]
                else ""
            )
            + f", max error / footprint {acc['relative']:.2e}, status mismatches "
            f"{acc['mismatches']}"
            + (f", beam axes max rel error {acc['beam']:.2e}" if with_beams else ""),
            flush=True,
        )
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    workers = [proc_field(pid, "VmHWM") for pid in worker_pids()]
    shutdown_workers()
    print(
        f"peak memory (maxrss) {rss:.0f} MiB"
        + (
            ", workers' " + " + ".join(f"{w:.0f}" for w in workers if w is not None) + " MiB"
            if workers
            else ""
        )
    )


if __name__ == "__main__":
    main()
