"""The command line: ``beamtracer render SCENE -o OUT.exr``, ``beamtracer presets``,
``beamtracer validate [NAME ...] [--quick] [--out DIR]``.

Exit codes: 0 success; 2 bad input (the message on stderr names the file, line and key path;
no output file is written); 1 internal error; 130 interrupted (the finished part of the image
is kept in ``OUT.partial.exr``).
"""

from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # argparse's usage errors are bad input too: exit 2
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"beamtracer: error: {message}\n")


def _build_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(
        prog="beamtracer", description="Relativistic beam tracer and path tracer."
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", parser_class=_ArgumentParser)

    render = sub.add_parser("render", help="render a scene file or preset to OpenEXR")
    render.add_argument("scene", help="a scene TOML file or the name of a preset")
    render.add_argument("-o", "--output", help="output EXR path (default: <scene>.exr)")
    render.add_argument("--width", type=int, help="image width in pixels (camera.width)")
    render.add_argument("--height", type=int, help="image height in pixels (camera.height)")
    render.add_argument("--spp", type=int, help="samples per pixel (render.spp)")
    render.add_argument("--seed", type=int, help="random seed (render.seed)")
    render.add_argument("--max-depth", type=int, help="most scatterings per path")
    render.add_argument(
        "--backend",
        choices=["jax", "torch"],
        help="integrator backend of curved renders (render.backend)",
    )
    render.add_argument(
        "--bounces",
        action="store_true",
        help="also write bounce.k channels (light scattered exactly k times)",
    )
    render.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help='override any scene key, e.g. --set camera.fov="30 deg"',
    )
    render.add_argument(
        "--preview", metavar="OUT.png", help="PNG preview path (default: the EXR path with .png)"
    )
    render.add_argument("--no-preview", action="store_true", help="do not write a PNG preview")
    render.add_argument(
        "--exposure", type=float, default=0.0, help="preview exposure in stops (default 0)"
    )
    render.add_argument(
        "--dump-scene",
        metavar="OUT.toml",
        help="also write the resolved scene (defaults filled in) as TOML",
    )
    render.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")

    sub.add_parser("presets", help="list the shipped preset scenes")

    validate = sub.add_parser(
        "validate",
        help="compare against published and closed-form "
        "values (the validation package; needs "
        "pip install 'beamtracer[validate]')",
    )
    validate.add_argument(
        "names", nargs="*", metavar="NAME", help="checks to run (default: all; --list names them)"
    )
    validate.add_argument(
        "--quick",
        action="store_true",
        help="small versions of the checks (seconds to a minute each)",
    )
    validate.add_argument(
        "--out",
        default=str(Path("out") / "validation"),
        metavar="DIR",
        help="folder for the JSON summaries and figures (default out/validation)",
    )
    validate.add_argument("--list", action="store_true", help="list the checks and exit")
    return parser


def _overrides_from_flags(args) -> list[str]:
    overrides = []
    for flag, key in (
        ("width", "camera.width"),
        ("height", "camera.height"),
        ("spp", "render.spp"),
        ("seed", "render.seed"),
        ("max_depth", "render.max_depth"),
    ):
        value = getattr(args, flag)
        if value is not None:
            overrides.append(f"{key}={value}")
    if args.backend is not None:
        overrides.append(f'render.backend="{args.backend}"')
    if args.bounces:
        overrides.append("render.bounce_channels=true")
    return overrides + list(args.overrides)


def _output_paths(args):
    scene_stem = Path(args.scene).stem
    exr = Path(args.output) if args.output else Path(f"{scene_stem}.exr")
    if exr.suffix.lower() != ".exr":
        raise ValueError(f"output {str(exr)!r}: expected a path ending in .exr")
    if not exr.parent.exists():
        raise ValueError(f"output {str(exr)!r}: the folder {str(exr.parent)!r} does not exist")
    preview = None
    if not args.no_preview:
        preview = Path(args.preview) if args.preview else exr.with_suffix(".png")
        if preview.suffix.lower() != ".png":
            raise ValueError(f"preview {str(preview)!r}: expected a path ending in .png")
    return exr, preview


def _exr_channels(image):
    """Film channels for the EXR: floats as they are, the status code as a float."""
    return {name: values for name, values in image.channels.items()}


def _command_render(args) -> int:
    from geodesic import render, require_backend, write_exr, write_png

    from ._errors import SceneError
    from ._loader import dump_scene, load
    from ._tqdm_progress import TqdmProgress

    try:
        exr_path, preview_path = _output_paths(args)
        scene = load(args.scene, overrides=_overrides_from_flags(args))
        require_backend(scene.settings.backend)  # torch not installed: exit 2, pip hint
    except SceneError as error:
        print(f"beamtracer: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as error:
        print(f"beamtracer: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT

    scene_toml = dump_scene(scene)
    if args.dump_scene:
        Path(args.dump_scene).write_text(scene_toml)
    progress = None if args.quiet else TqdmProgress(Path(args.scene).stem)
    image = render(scene, progress=progress)
    interrupted = not image.metadata.get("complete", True)
    header = {key: value for key, value in image.metadata.items()}
    header.update(
        {
            "scene": scene_toml,
            "scene_path": str(scene.path or args.scene),
            "software": f"beamtracer {image.metadata['version']}",
        }
    )
    target = exr_path.with_suffix(".partial.exr") if interrupted else exr_path
    write_exr(target, _exr_channels(image), header)
    if preview_path is not None and not interrupted:
        write_png(preview_path, image.rgb, exposure_stops=args.exposure)
    if not args.quiet:
        meta = image.metadata
        rate = meta["paths"] / max(meta["render_seconds"], 1e-9)
        print(
            f"wrote {target}"
            + (f" and {preview_path}" if preview_path and not interrupted else "")
            + f" ({meta['width']}x{meta['height']}, {meta['spp']} spp, "
            f"{meta['render_seconds']:.1f} s, of which compile {meta['compile_seconds']:.1f} s,"
            f" {rate:,.0f} paths/s)",
            file=sys.stderr,
        )
    if interrupted:
        print(f"beamtracer: interrupted; the finished tiles are in {target}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def _command_presets(args) -> int:
    from ._presets import list_presets

    presets = list_presets()
    width = max((len(name) for name, _ in presets), default=0)
    for name, description in presets:
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


#: what ``beamtracer validate`` needs beyond beamtracer's own dependencies
VALIDATE_EXTRA_HINT = "pip install 'beamtracer[validate]'"


def _command_validate(args) -> int:
    """Run the checks, the modules ``validation.<name>`` of the package installed with
    beamtracer. They need scipy (the ``validate`` extra): without it, exit 2 with the pip line
    (``--list`` works without it)."""
    import importlib

    try:
        common = importlib.import_module("validation._common")
    except ImportError as error:
        print(
            f"beamtracer: validate cannot import the checks (validation._common: {error}); "
            f"reinstall beamtracer",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    known = common.check_names()
    if args.list:
        for name in known:
            print(name)
        return EXIT_OK
    unknown = [name for name in args.names if name not in known]
    if unknown:
        print(
            f"beamtracer: unknown check {', '.join(map(repr, unknown))}; known checks: "
            f"{', '.join(known)}",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    try:
        import scipy  # noqa: F401  (the checks' closed forms, quadratures and root finders)
    except ImportError:
        print(
            f"beamtracer: validate needs scipy, which is not installed: {VALIDATE_EXTRA_HINT}",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    return common.run_checks(args.names, quick=args.quick, out=Path(args.out))


def main(argv: list[str] | None = None) -> int:
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from geodesic.rendering import version

        print(f"beamtracer {version()}")
        return EXIT_OK
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    commands = {
        "render": _command_render,
        "presets": _command_presets,
        "validate": _command_validate,
    }
    if args.command in ("render", "validate"):
        from geodesic.runtime import enable_compile_cache

        enable_compile_cache()  # compiled programs kept on disk for the next run
    try:
        return commands[args.command](args)
    except KeyboardInterrupt:
        print("beamtracer: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception:  # an internal error: say so, with the traceback, and exit 1
        traceback.print_exc()
        print(
            "beamtracer: internal error (please report it with the traceback above)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
