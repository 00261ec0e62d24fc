"""Benchmark: Kerr a = 0.9 rays and beams through geodesic.trace, with their accuracy.

A static camera at Boyer-Lindquist r = 30, inclination 80 deg, looking at the hole with a
30 deg horizontal field of view, escape radius 1000 M; SIZE x SIZE pixels (default 512).
Reports, for rays and for beams: the first call apart (compile + one working batch), wall and
CPU microseconds per ray / beam, steps per ray (accepted + rejected: mean, max), the status
histogram; then the accuracy against a reference traced with Hamilton's equations at rtol
``--ref-rtol`` (default 1e-12) on an even sample of ``--sample`` pixels: the largest angle
between the sky directions (rad), status mismatches, and the largest relative error of the
beam's semi-axes; and the peak memory (ru_maxrss).

    .venv/bin/python benchmarks/bench_kerr.py --size 128   # the renderer's settings
    .venv/bin/python benchmarks/bench_kerr.py --size 128 --flow hamiltonian --rtol 1e-10 \
        --deviation-weight 1 --locate   # the engine's tight defaults (TraceSettings())

CPU time (process_time, all threads) is printed beside wall time because the machine may be
shared; compare settings within one run.
"""

from __future__ import annotations

import argparse
import resource
import time

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

import metrics  # noqa: E402
from geodesic._beams import observer_beams  # noqa: E402
from geodesic._integrate import IntegratorSettings  # noqa: E402
from geodesic._stops import Stops  # noqa: E402
from geodesic._trace import RENDER_TRACE_SETTINGS, TraceSettings, trace  # noqa: E402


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


def compare(hits, ref, rows):
    """(max angle on the sky (rad), status mismatches, max relative beam-axis error)."""
    status, status_ref = np.asarray(hits.status)[rows], np.asarray(ref.status)
    both = (status == 0) & (status_ref == 0)
    cos = np.clip(np.sum(sky_vectors(hits)[rows] * sky_vectors(ref), -1), -1.0, 1.0)
    # arccos loses digits near 1: use the chord for small angles
    chord = np.linalg.norm(sky_vectors(hits)[rows] - sky_vectors(ref), axis=-1)
    angle = np.where(cos > 0.99, 2 * np.arcsin(np.minimum(chord / 2, 1.0)), np.arccos(cos))
    beam = 0.0
    major_ref = np.asarray(ref.beam_major)
    if np.any(major_ref[both] != 0):
        rel = [np.abs(np.asarray(getattr(hits, k))[rows] / np.asarray(getattr(ref, k)) - 1)[both]
               for k in ("beam_major", "beam_minor")]
        beam = float(np.nanmax(np.concatenate(rel)))
    return (float(angle[both].max()) if both.any() else 0.0,
            int(np.sum(status != status_ref)), beam)


def timed_trace(metric, beams, stops, settings):
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    hits = trace(metric, beams, stops, settings)
    jax.block_until_ready(hits.sky_theta)
    return hits, time.perf_counter() - t_wall, time.process_time() - t_cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--rtol", type=float, default=None,
                        help="default: the render settings' (RENDER_TRACE_SETTINGS)")
    parser.add_argument("--locate", action="store_true",
                        help="locate the sky and horizon crossings (root search)")
    parser.add_argument("--flow", default=None, help="auto | mino | hamiltonian")
    parser.add_argument("--method", default=None, help="dopri5 | dop853")
    parser.add_argument("--deviation-weight", type=float, default=None)
    parser.add_argument("--max-step-fraction", type=float, default=-1.0,
                        help="negative: the default; 0: no cap")
    parser.add_argument("--event-tol", type=float, default=None)
    parser.add_argument("--slots", type=int, default=1024)
    parser.add_argument("--chunk", type=int, default=None)
    parser.add_argument("--sample", type=int, default=1024, help="pixels in the reference")
    parser.add_argument("--ref-rtol", type=float, default=1e-12)
    parser.add_argument("--no-beams", action="store_true")
    parser.add_argument("--no-reference", action="store_true")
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
    base = TraceSettings(**{**base.__dict__, **changes})
    rows = np.unique(np.linspace(0, n - 1, min(opts.sample, n)).astype(int))
    sample = jax.tree_util.tree_map(lambda a: a[rows], beams)
    kinds = [("ray", False)] + ([] if opts.no_beams else [("beam", True)])
    print(f"Kerr a=0.9, r=30, incl 80 deg, fov 30 deg, {opts.size}x{opts.size} = {n} pixels, "
          f"r_escape 1000, flow {base.flow}, rtol {base.integrator.rtol:g}, atol "
          f"{base.integrator.atol:g}, deviation weight {base.deviation_error_weight:g}, "
          f"max step fraction {base.max_step_fraction}, slots {base.slots}, chunk "
          f"{base.chunk}, sky/horizon located {base.locate_sky_and_horizon}, "
          f"{jax.device_count()} device(s)")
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
        print(f"{name:5s}: first call {t_first:6.2f} s (compile + {warm}), then {t_wall:7.2f} s "
              f"wall -> {1e6 * t_wall / n:8.1f} us per {name} ({1e6 * t_cpu / n:8.1f} us CPU); "
              f"steps mean {steps.mean():.1f} max {steps.max()}; status {hist}", flush=True)
        if opts.no_reference:
            continue
        ref_settings = TraceSettings(
            integrator=IntegratorSettings(rtol=opts.ref_rtol, atol=opts.ref_rtol * 1e-2),
            flow="hamiltonian", beams=with_beams, deviation_error_weight=1.0)
        ref = trace(metric, sample, stops, ref_settings)
        angle, mismatches, beam = compare(hits, ref, rows)
        print(f"       vs Hamiltonian rtol {opts.ref_rtol:g} on {len(rows)} pixels: sky "
              f"direction max error {angle:.2e} rad, status mismatches {mismatches}"
              + (f", beam axes max rel error {beam:.2e}" if with_beams else ""), flush=True)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory (maxrss) {rss:.0f} MiB")


if __name__ == "__main__":
    main()
