"""Shared helpers of the validation scripts: the PASS/FAIL rows, the JSON summary, the figure.

The checks in ``validation/`` are the modules of the package ``validation``, installed
with beamtracer (their data files too, read from the package folder). Each one runs alone::

    python -m validation.<name> [--quick] [--out DIR]

(or ``python validation/<name>.py`` in a source checkout) and exposes ``run(quick: bool, out:
Path) -> dict`` for ``beamtracer validate``, which imports it as
``validation.<name>``. ``run`` returns :func:`summary` of its rows and
writes ``<out>/<name>.json`` and, when matplotlib is installed, ``<out>/<name>.png``.

A row compares one quantity: the published or closed-form value, ours, and a hand-set
tolerance (absolute, or relative when ``relative=True``), with the provenance of the
reference number and a sentence on why the tolerance is what it is. Angles are in degrees
where the name says ``deg``; lengths in M (black holes) or in the throat radius (wormholes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import numpy as np

#: default output folder of a validation run (relative to the working directory)
DEFAULT_OUT = Path("out") / "validation"

PASS, FAIL, SKIP = "PASS", "FAIL", "SKIP"


def row(quantity, reference, ours, tolerance, *, relative=False, source="", why=""):
    """One compared quantity. ``reference`` and ``ours`` are numbers; the row passes when
    |ours - reference| <= tolerance (times |reference| if ``relative``) and ours is finite."""
    reference, ours, tolerance = float(reference), float(ours), float(tolerance)
    error = abs(ours - reference)
    allowed = tolerance * abs(reference) if relative else tolerance
    passed = math.isfinite(ours) and error <= allowed
    return {
        "quantity": quantity,
        "reference": reference,
        "ours": ours,
        "error": error,
        "tolerance": tolerance,
        "relative": bool(relative),
        "status": PASS if passed else FAIL,
        "source": source,
        "why": why,
    }


def skip_row(quantity, reason):
    """A quantity that could not be checked here (e.g. mitsuba missing): neither pass nor fail."""
    return {
        "quantity": quantity,
        "reference": None,
        "ours": None,
        "error": None,
        "tolerance": None,
        "relative": False,
        "status": SKIP,
        "source": "",
        "why": reason,
    }


def summary(name, title, rows, *, quick, seconds, notes=(), figure=None, data=None):
    """The JSON-able summary of one check; its ``status`` is FAIL if any row failed, SKIP if
    all rows were skipped, else PASS."""
    statuses = [r["status"] for r in rows]
    if FAIL in statuses or not rows:
        status = FAIL
    elif all(s == SKIP for s in statuses):
        status = SKIP
    else:
        status = PASS
    return {
        "name": name,
        "title": title,
        "status": status,
        "quick": bool(quick),
        "seconds": round(float(seconds), 2),
        "rows": rows,
        "notes": list(notes),
        "figure": figure,
        "data": data or {},
    }


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, Path):
        return str(value)
    return value


def write_summary(out, result):
    """Write ``<out>/<name>.json``; returns its path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{result['name']}.json"
    path.write_text(json.dumps(_jsonable(result), indent=1) + "\n")
    return path


def figure(out, name, draw):
    """Call ``draw(plt)`` to make a matplotlib figure and save it as ``<out>/<name>.png``.
    Returns (file name or None, note or None): None with a note when matplotlib is not
    installed or the drawing failed. Figures are illustrations; the JSON rows are the check."""
    try:
        import matplotlib

        if not isinstance(getattr(matplotlib, "__version__", None), str):
            raise ImportError("not the real matplotlib")  # a stand-in some packages insert
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None, (
            "figure skipped: matplotlib is not installed (pip install 'beamtracer[docs]')"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        fig = draw(plt)
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
    except Exception as error:  # a figure must never fail the check
        return None, f"figure failed: {type(error).__name__}: {error}"
    return path.name, None


def image_panels(fig, axes, colorbar_image):
    """``fig`` with its image panels' axes hidden and a colour bar for ``colorbar_image``
    beside the last panel (the comparison figures of the image checks)."""
    fig.colorbar(colorbar_image, ax=axes[-1])
    for ax in axes:
        ax.axis("off")
    return fig


def _fmt(value):
    if value is None:
        return "-"
    if value == 0 or 1e-3 <= abs(value) < 1e5:
        return f"{value:.10g}"
    return f"{value:.4e}"


def format_rows(result):
    """The rows of one check as fixed-width text lines (quantity, reference, ours, tolerance,
    status)."""
    lines = []
    for r in result["rows"]:
        tol = (
            "-"
            if r["tolerance"] is None
            else (f"{r['tolerance']:.2g} rel" if r["relative"] else f"{r['tolerance']:.2g}")
        )
        lines.append(
            f"  {r['quantity']:<56.56} {_fmt(r['reference']):>16} "
            f"{_fmt(r['ours']):>14} {tol:>11}  {r['status']}"
        )
        if r["status"] == SKIP:
            lines.append(f"      ({r['why']})")
    return lines


def header_line():
    return f"  {'quantity':<56} {'reference':>14} {'ours':>14} {'tolerance':>11}  status"


def print_result(result, stream=None):  # None: sys.stdout when called (print's default)
    print(
        f"{result['name']}: {result['title']}  [{result['status']}, "
        f"{result['seconds']:.1f} s{', quick' if result['quick'] else ''}]",
        file=stream,
    )
    print(header_line(), file=stream)
    for line in format_rows(result):
        print(line, file=stream)
    for note in result["notes"]:
        print(f"  note: {note}", file=stream)


def script_main(name, run, argv=None):
    """The ``if __name__ == "__main__"`` body of a script: parse --quick/--out, run, print the
    table, exit 0 if the check passed or was skipped, 1 if it failed."""
    parser = argparse.ArgumentParser(prog=f"validation/{name}.py")
    parser.add_argument("--quick", action="store_true", help="the small, fast version")
    parser.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"output folder for the JSON and figure (default {DEFAULT_OUT})",
    )
    args = parser.parse_args(argv)
    result = run(quick=args.quick, out=args.out)
    print_result(result)
    print(f"wrote {Path(args.out) / (name + '.json')}")
    return 0 if result["status"] in (PASS, SKIP) else 1


class Timer:
    """Wall-clock seconds since construction (``Timer().seconds``)."""

    def __init__(self):
        self.start = time.perf_counter()

    @property
    def seconds(self):
        return time.perf_counter() - self.start


def finish(name, title, rows, *, quick, out, timer, notes=(), draw=None, data=None):
    """Make the summary, draw the figure (if ``draw``), write the JSON; returns the summary."""
    fig, note = figure(out, name, draw) if draw is not None else (None, None)
    notes = list(notes) + ([note] if note else [])
    result = summary(
        name, title, rows, quick=quick, seconds=timer.seconds, notes=notes, figure=fig, data=data
    )
    write_summary(out, result)
    return result


class CheckRun:
    """One run of a check: its ``name``, ``title``, ``quick`` and ``out``, timed from
    construction (make it where the check's timing starts). ``finish(rows, ...)`` is
    :func:`finish` with those filled in, so a check's ``run`` ends with
    ``return check.finish(rows, draw=draw, data=...)``."""

    def __init__(self, name, title, *, quick, out):
        self.name, self.title, self.quick, self.out = name, title, quick, out
        self.timer = Timer()

    def finish(self, rows, *, notes=(), draw=None, data=None):
        """:func:`finish` of ``rows`` for this run; returns the summary."""
        return finish(
            self.name,
            self.title,
            rows,
            quick=self.quick,
            out=self.out,
            timer=self.timer,
            notes=notes,
            draw=draw,
            data=data,
        )


def multisect(predicate, lo, hi, tol, points=3):
    """Shrink brackets [lo, hi] (arrays, either order) on whose ends the boolean
    ``predicate(values, which)`` differs, testing ``points`` interior points per bracket in one
    batch, until every |hi - lo| < tol; ``which`` holds the bracket index of every value (for
    per-bracket parameters). Returns the midpoints; NaN for a bracket whose ends agree (no
    crossing inside it, so the row using it fails)."""
    lo, hi = np.array(lo, float), np.array(hi, float)
    index = np.arange(len(lo))
    ends = np.asarray(predicate(np.concatenate([lo, hi]), np.concatenate([index, index])))
    lo_value, valid = ends[: len(lo)], ends[: len(lo)] != ends[len(lo) :]
    frac = np.arange(1, points + 1) / (points + 1)
    while np.max(np.abs(hi - lo)) > tol:
        xs = lo[:, None] + (hi - lo)[:, None] * frac[None, :]
        which = np.repeat(index, points)
        same = np.asarray(predicate(xs.ravel(), which)).reshape(xs.shape) == lo_value[:, None]
        k = np.where(same.all(axis=1), points, np.argmin(same, axis=1))
        padded = np.concatenate([lo[:, None], xs, hi[:, None]], axis=1)
        lo, hi = padded[index, k], padded[index, k + 1]
    return np.where(valid, 0.5 * (lo + hi), np.nan)


def reference_table(name):
    """Rows of ``validation/data/<name>.csv`` (published or closed-form reference numbers with
    provenance columns) as a list of dicts; numeric-looking fields become floats."""
    import csv

    path = Path(__file__).resolve().parent / "data" / f"{name}.csv"
    rows = []
    with path.open(newline="") as handle:
        for record in csv.DictReader(line for line in handle if not line.startswith("#")):
            parsed = {}
            for key, value in record.items():
                try:
                    parsed[key] = float(value)
                except (TypeError, ValueError):
                    parsed[key] = value
            rows.append(parsed)
    return rows


# ---------------------------------------------------------------- running checks by name
def validation_dir():
    """The folder of the validation scripts (this file's folder)."""
    return Path(__file__).resolve().parent


def check_names():
    """The checks, sorted: the ``validation/<name>.py`` (no leading underscore) that use this
    module and define ``run`` (other scripts there, e.g. examples, are not checks)."""
    names = []
    for path in validation_dir().glob("*.py"):
        text = path.read_text()
        if not path.stem.startswith("_") and "import _common" in text and "\ndef run(" in text:
            names.append(path.stem)
    return sorted(names)


def load_check(name):
    """The check ``name`` as the module ``validation.<name>`` of the installed package."""
    import importlib

    return importlib.import_module(f"validation.{name}")


def run_checks(names, *, quick, out, stream=None):  # None: sys.stdout when called
    """Run the named checks (all if empty), print each table to ``stream``, write every
    check's JSON and ``<out>/report.json`` (all results without their ``data`` arrays, for
    the docs' validation page; its ``complete`` is true when ``names`` is empty, i.e. every
    check ran).
    Returns the exit code: 0 if every check passed or was skipped, 1 otherwise. An exception
    inside a check makes that check FAIL (with the error as its note), not the run."""
    import platform
    import traceback

    out = Path(out)
    complete = not names  # every check, as ``beamtracer validate`` without names
    names = list(names) or check_names()
    run_timer = Timer()
    results = []
    for name in names:
        timer = Timer()
        try:
            result = load_check(name).run(quick=quick, out=out)
        except Exception as error:  # one broken check must not hide the others
            detail = traceback.format_exc(limit=3).strip().splitlines()[-1]
            result = summary(
                name,
                "(raised an exception)",
                [],
                quick=quick,
                seconds=timer.seconds,
                notes=[f"error: {detail}"],
            )
            write_summary(out, result)
            del error
        print_result(result, stream=stream)
        print("", file=stream)
        results.append(result)
    failed = [r["name"] for r in results if r["status"] == FAIL]
    skipped = [r["name"] for r in results if r["status"] == SKIP]
    passed = len(results) - len(failed) - len(skipped)
    report = {
        "quick": bool(quick),
        "complete": complete,
        "created": time.strftime("%Y-%m-%d %H:%M:%S"),
        "seconds": round(run_timer.seconds, 1),
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        # the per-check arrays ("data") stay in <name>.json: the report holds the rows
        "checks": [{k: v for k, v in r.items() if k != "data"} for r in results],
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(_jsonable(report), indent=1) + "\n")
    print(
        f"{passed} passed, {len(failed)} failed, {len(skipped)} skipped"
        + (f" (failed: {', '.join(failed)})" if failed else "")
        + f" in {report['seconds']:.0f} s",
        file=stream,
    )
    print(f"wrote {out / 'report.json'}", file=stream)
    return 1 if failed else 0
