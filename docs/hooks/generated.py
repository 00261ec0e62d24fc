"""mkdocs hooks: pages generated at build time from the code and from the last validation run.

* ``<!-- generated: scene-reference -->``: every registered plugin (``scenes._registry``):
  its parameters (name, kind, unit, default, bounds, doc line), its doc line, a TOML snippet
  (a default the class describes in ``default_texts``, e.g. a camera's per spacetime, as it
  says).
* ``<!-- generated: presets -->``: the shipped presets with the commands that render them.
* ``<!-- generated: validation-report -->``: the tables of the last full ``beamtracer
  validate`` run (every check, not ``--quick``): ``$BEAMTRACER_VALIDATION_REPORT`` when set,
  else the newer of ``out/validation/report.json`` (if it is such a run) and the committed
  ``docs/validation-report.json``.
* ``on_config``: adds ``architecture.md`` and ``backends.md`` to the navigation when the
  files exist.

Nothing here prints; mkdocs reports errors.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from pathlib import Path

MARKERS = ("scene-reference", "presets", "validation-report")


#: pages other developers own, added to the navigation when they exist (title, file, where)
OPTIONAL_PAGES = (("Architecture", "architecture.md", 1), ("Backends", "backends.md", None))


def on_config(config, **kwargs):
    docs = Path(config["docs_dir"])
    nav = config.get("nav")
    for title, page, where in OPTIONAL_PAGES:
        if nav is not None and (docs / page).is_file():
            if not any(isinstance(item, dict) and title in item for item in nav):
                nav.insert(len(nav) if where is None else where, {title: page})
    return config


def on_page_markdown(markdown, page, config, files, **kwargs):
    for marker in MARKERS:
        tag = f"<!-- generated: {marker} -->"
        if tag in markdown:
            root = Path(config["config_file_path"]).resolve().parent
            markdown = markdown.replace(tag, GENERATORS[marker](root))
    return markdown


# ------------------------------------------------------------------------ scene reference
def _default_text(field, meta):
    if field.default is dataclasses.MISSING:
        return "required"
    value = field.default
    if meta.get("kind") == "angle" and isinstance(value, (int, float)):
        if meta.get("unit") == "deg":
            return f'"{math.degrees(value):.6g} deg"'
        return f"{value:.6g} rad"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    return f"`{value!r}`"


def _toml_value(field, meta):
    text = _default_text(field, meta)
    if text == "required" or text.startswith("`") or text.endswith(" rad"):
        return None
    return text


def _join_inline_tables(lines):
    """Join a line that leaves an inline table ``{...}`` open with the next ones: TOML 1.0
    (tomllib) allows no newline inside an inline table, and docstrings wrap long ones."""
    out, pending, depth = [], "", 0
    for line in lines:
        pending = f"{pending} {line}" if pending else line
        code = re.sub(r'"[^"]*"', "", line.split(" #", 1)[0])  # braces outside strings
        depth += code.count("{") - code.count("}")
        if depth <= 0:
            out.append(pending)
            pending, depth = "", 0
    if pending:
        out.append(pending)
    return "\n".join(out)


def _snippet(kind, name, cls):
    doc = cls.__doc__ or ""
    if "```toml" in doc:
        body = doc.split("```toml", 1)[1].split("```", 1)[0]
        return _join_inline_tables([line.strip() for line in body.strip().splitlines()])
    from scenes import parameters

    table = {
        "spacetime": "[spacetime]",
        "camera": "[camera]",
        "sky": "[sky]",
        "disk": "[disk]",
        "shape": "[[shapes]]",
        "bsdf": "[bsdfs.my_material]",
        "emitter": "# inline: emitter = { type = ... }",
    }[kind]
    lines = [table, f'type = "{name}"']
    for field in parameters(cls):
        value = _toml_value(field, field.metadata)
        if value is not None:
            lines.append(f"{field.name} = {value}")
    return "\n".join(lines)


def _escape(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def scene_reference(root):
    import scenes
    from scenes import KINDS, lookup, names, parameters

    scenes.load_plugins()
    out = []
    for kind in KINDS:
        out.append(f"## `{kind}`\n")
        for name in names(kind):
            cls = lookup(kind, name)
            doc = (cls.__doc__ or "").strip().splitlines()
            out.append(f"### `{kind}.{name}`\n")
            out.append(
                f"{_escape(doc[0]) if doc else ''} (class `{cls.__module__}.{cls.__qualname__}`)\n"
            )
            fields = parameters(cls)
            if fields:
                out.append("| parameter | kind | unit | default | bounds | meaning |")
                out.append("|---|---|---|---|---|---|")
                for field in fields:
                    meta = field.metadata
                    bounds = []
                    in_deg = meta.get("kind") == "angle" and meta.get("unit") == "deg"
                    scale = math.degrees(1.0) if in_deg else 1.0
                    if meta.get("min") is not None:
                        bounds.append(f">= {meta['min'] * scale:g}")
                    if meta.get("max") is not None:
                        bounds.append(f"<= {meta['max'] * scale:g}")
                    if meta.get("choices"):
                        bounds.append(" / ".join(meta["choices"]))
                    # a class may describe a default itself (a camera's, per spacetime)
                    default = getattr(cls, "default_texts", {}).get(field.name) or _default_text(
                        field, meta
                    )
                    out.append(
                        f"| `{field.name}` | {meta.get('kind')} | "
                        f"{meta.get('unit') or ''} | {_escape(default)}"
                        f" | {_escape(', '.join(bounds))}"
                        f" | {_escape(meta.get('doc', ''))} |"
                    )
                out.append("")
            out.append("```toml\n" + _snippet(kind, name, cls) + "\n```\n")
    return "\n".join(out)


# ------------------------------------------------------------------------------- presets
def presets(root):
    import scenes

    out = []
    for name, description in scenes.list_presets():
        out.append(f"## `{name}`\n\n{_escape(description)}\n")
        out.append("```sh")
        out.append(
            f".venv/bin/beamtracer render {name} --width 320 --height 180 --spp 1 "
            f"-o out/{name}_preview.exr   # a quick look"
        )
        out.append(
            f".venv/bin/beamtracer render {name} -o out/{name}.exr"
            f"                              # as shipped"
        )
        out.append("```\n")
    return "\n".join(out)


# ------------------------------------------------------------------------ validation report
def _fmt(value):
    if value is None:
        return "-"
    if value == 0 or 1e-3 <= abs(value) < 1e5:
        return f"{value:.8g}"
    return f"{value:.4e}"


COMMITTED_REPORT = Path("docs") / "validation-report.json"
LAST_RUN_REPORT = Path("out") / "validation" / "report.json"


def _read_report(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def report_path(root):
    """The report the validation page is generated from (module docstring), or None."""
    root = Path(root)
    if os.environ.get("BEAMTRACER_VALIDATION_REPORT"):
        return Path(os.environ["BEAMTRACER_VALIDATION_REPORT"])
    candidates = []
    for path in (root / LAST_RUN_REPORT, root / COMMITTED_REPORT):
        report = _read_report(path)
        if report and report.get("complete") and not report.get("quick"):
            candidates.append((report.get("created", ""), path))
    return max(candidates)[1] if candidates else None


def _duration(seconds):
    if seconds is None:
        return "?"
    minutes, rest = divmod(int(round(seconds)), 60)
    return f"{minutes:.0f} min {rest:02d} s" if minutes else f"{rest} s"


def validation_report(root, path=None):
    path = report_path(root) if path is None else Path(path)
    report = _read_report(path) if path is not None else None
    if report is None:
        return (
            "*No validation report yet.* Run `.venv/bin/beamtracer validate` (or "
            "`make validate`), which writes `out/validation/report.json`, then rebuild the "
            "docs.\n"
        )
    checks = report.get("checks", [])
    n_pass = sum(c["status"] == "PASS" for c in checks)
    n_fail = sum(c["status"] == "FAIL" for c in checks)
    n_skip = sum(c["status"] == "SKIP" for c in checks)
    try:
        shown = Path(path).resolve().relative_to(Path(root).resolve())
    except ValueError:
        shown = Path(path)
    kind = "quick" if report.get("quick") else "full"
    every = ", every check" if report.get("complete") else ""
    out = [
        f"Run of {report.get('created', '?')} ({kind} set{every}; wall time "
        f"{_duration(report.get('seconds'))} on {report.get('machine', '?')}; Python "
        f"{report.get('python', '?')}; from `{shown}`): **{n_pass} passed, {n_fail} failed, "
        f"{n_skip} skipped**.\n",
        "| check | status | seconds |",
        "|---|---|---|",
    ]
    # the toc extension's slug of "## name" keeps the underscores
    out += [f"| [{c['name']}](#{c['name']}) | {c['status']} | {c['seconds']:.1f} |" for c in checks]
    out.append("")
    for c in checks:
        out.append(f"## {c['name']}\n\n{_escape(c['title'])} — **{c['status']}**\n")
        if c["rows"]:
            out.append(
                "| quantity | reference | ours | tolerance | status | source | why this tolerance |"
            )
            out.append("|---|---|---|---|---|---|---|")
            for r in c["rows"]:
                tol = (
                    "-"
                    if r["tolerance"] is None
                    else (f"{r['tolerance']:.2g}" + (" rel" if r["relative"] else ""))
                )
                out.append(
                    f"| {_escape(r['quantity'])} | {_fmt(r['reference'])} | "
                    f"{_fmt(r['ours'])} | {tol} | {r['status']} | "
                    f"{_escape(r['source'])} | {_escape(r['why'])} |"
                )
            out.append("")
        for note in c.get("notes", []):
            out.append(f"* {_escape(note)}")
        out.append("")
    return "\n".join(out)


GENERATORS = {
    "scene-reference": scene_reference,
    "presets": presets,
    "validation-report": validation_report,
}
