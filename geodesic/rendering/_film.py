"""The film's file output: linear OpenEXR images with named channels and run metadata.

Channels are written as 32-bit float (``FLOAT``) scanline images with lossless ZIP
compression (16 scanlines per block), so a round trip is bit-exact. Channel names are kept
exactly as given (``R``, ``G``, ``B``, ``status``, ``bounce.0``, ``sky.theta`` ...; see
docs/architecture.md, "EXR channels"). The image is declared linear Rec.709 (ITU-R BT.709
primaries, D65 white) through the standard ``chromaticities`` attribute.

Header values
-------------
* ``str`` -> EXR ``string``.
* ``int`` (and ``bool``, numpy integers) in the signed 32-bit range -> EXR ``int``; an ``int``
  outside it (a 64-bit seed, say) is written as its decimal ``string``, because the EXR ``int``
  attribute would silently wrap it.
* ``float`` (and numpy floats) -> EXR ``float``, which is **32-bit**: about 7 significant digits
  come back (the OpenEXR >= 3.3 Python API writes no ``double`` attributes). Values that need
  full float64 precision belong in a string (the resolved scene TOML is one).

Attribute names that OpenEXR owns (``channels``, ``compression``, ``version``, ``type`` ...,
see :data:`RESERVED_ATTRIBUTES`) cannot be used as they are: OpenEXR would drop or misread
them silently (it drops ``version`` on write). Such a key is written as
``beamtracer.<key>`` (:data:`RESERVED_PREFIX`), and :func:`read_exr` maps it back, so the
render metadata key ``version`` round-trips and shows as ``beamtracer.version`` in other
tools.

Files are written atomically (:func:`atomic_output`): to a temporary file in the target
directory, then ``os.replace``-d onto the path, so a crash leaves either the old file or the
complete new one, never a half-written image.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Mapping

import numpy as np
import OpenEXR

#: Attributes OpenEXR defines itself (structure, multi-part, deep data) or that this writer
#: sets; a user header key with one of these names is stored as ``beamtracer.<name>``.
RESERVED_ATTRIBUTES = frozenset(
    {
        "channels",
        "compression",
        "dataWindow",
        "displayWindow",
        "lineOrder",
        "pixelAspectRatio",
        "screenWindowCenter",
        "screenWindowWidth",
        "tiles",
        "type",
        "name",
        "version",
        "chunkCount",
        "maxSamplesPerPixel",
        "view",
        "chromaticities",
    }
)

#: CIE xy of the Rec.709 red, green, blue primaries and the D65 white (ITU-R BT.709-6, table 1).
REC709_CHROMATICITIES = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)

#: Prefix under which a header key that collides with :data:`RESERVED_ATTRIBUTES` is stored.
RESERVED_PREFIX = "beamtracer."

_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[str]:
    """Yield a temporary path next to ``path``; on success move it onto ``path``.

    The temporary file lives in the same directory (so ``os.replace`` is an atomic rename on
    POSIX and Windows) and is removed if the body raises (any exception, KeyboardInterrupt
    included); an existing file at ``path`` is then left untouched. The new file gets the
    permissions a plainly created file would get (0o666 less the umask).
    """
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    descriptor, temp_path = tempfile.mkstemp(
        dir=directory, prefix="." + os.path.basename(path) + ".", suffix=".part"
    )
    os.close(descriptor)
    try:
        yield temp_path
        os.chmod(temp_path, 0o666 & ~_current_umask())
        os.replace(temp_path, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp_path)
        raise


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _exr_header_value(key: str, value):
    """Python/numpy scalar -> the object the OpenEXR binding maps to the documented type."""
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (int, np.integer)):
        value = int(value)
        return value if _INT32_MIN <= value <= _INT32_MAX else str(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    raise TypeError(
        f"EXR header value {key!r} must be a str, int or float; "
        f"got {type(value).__name__} {value!r}"
    )


def _write_exr_file(path: str, header: dict, channels: dict) -> None:
    """The one call into OpenEXR that writes bytes (kept apart so tests can make it fail)."""
    OpenEXR.File(header, channels).write(path)


def write_exr(
    path: str | os.PathLike,
    channels: Mapping[str, np.ndarray],
    header: Mapping[str, str | float | int] | None = None,
) -> None:
    """Write a single-part scanline EXR of float32 channels, atomically.

    **Arguments:**

    * ``path``: the output file; its directory must exist.
    * ``channels``: channel name -> array of shape (H, W), all the same shape; converted to
      float32 (values are written as they are: the renderer guarantees finiteness).
    * ``header``: extra attributes (str, int, float; see the module docstring for how each
      is stored), e.g. the resolved scene TOML, seed, spp, render time.

    Raises ``ValueError`` for no channels, a bad channel name, mismatched or non-2-D shapes,
    or two header keys that would be stored under one name; ``TypeError`` for an unsupported
    header value (e.g. ``None``).
    """
    if not channels:
        raise ValueError("write_exr: no channels given; expected at least one (H, W) array")
    pixels: dict[str, np.ndarray] = {}
    shape = None
    for name, array in channels.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"write_exr: channel names must be non-empty strings; got {name!r}")
        array = np.ascontiguousarray(np.asarray(array), dtype=np.float32)
        if array.ndim != 2:
            raise ValueError(
                f"write_exr: channel {name!r} must have shape (H, W); got shape {array.shape}"
            )
        if shape is not None and array.shape != shape:
            raise ValueError(
                f"write_exr: channel {name!r} has shape {array.shape}, the others {shape}"
            )
        shape = array.shape
        pixels[name] = array
    if shape is None or 0 in shape:
        raise ValueError(f"write_exr: empty image of shape {shape}")

    exr_header = {
        "compression": OpenEXR.ZIP_COMPRESSION,
        "type": OpenEXR.scanlineimage,
        "chromaticities": REC709_CHROMATICITIES,
    }
    for key, value in (header or {}).items():
        if not isinstance(key, str) or not key:
            raise ValueError(f"write_exr: header keys must be non-empty strings; got {key!r}")
        stored_key = RESERVED_PREFIX + key if key in RESERVED_ATTRIBUTES else key
        if stored_key in exr_header:
            raise ValueError(
                f"write_exr: header keys {key!r} and {stored_key!r} would both be "
                f"stored as {stored_key!r}"
            )
        exr_header[stored_key] = _exr_header_value(key, value)

    with atomic_output(path) as temp_path:
        _write_exr_file(temp_path, exr_header, pixels)


def read_exr(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict]:
    """Read an EXR file (first part) into float32 channels and its user header.

    **Returns:** ``(channels, header)``: ``channels`` maps each channel name, exactly as in
    the file, to a float32 array (H, W) (``HALF`` and ``UINT`` channels are converted);
    ``header`` holds the file's attributes except the structural ones OpenEXR and
    :func:`write_exr` set themselves (:data:`RESERVED_ATTRIBUTES`), with the
    ``beamtracer.<reserved key>`` names mapped back to ``<reserved key>``, so that a
    :func:`write_exr` / :func:`read_exr` round trip gives back the header written
    (floats at 32-bit precision).

    Raises ``FileNotFoundError`` if ``path`` does not exist, ``ValueError`` naming the path if
    it is not a readable EXR image.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"EXR file not found: {path}")
    try:
        exr_file = OpenEXR.File(path, separate_channels=True)
        exr_header = exr_file.header()
        exr_channels = exr_file.channels()
    except Exception as error:  # the binding raises RuntimeError / OSError variants
        raise ValueError(f"cannot read EXR file {path}: {error}") from error
    channels = {
        name: np.ascontiguousarray(channel.pixels, dtype=np.float32)
        for name, channel in exr_channels.items()
    }
    header = {}
    for key, value in exr_header.items():
        if key in RESERVED_ATTRIBUTES:
            continue
        if key.startswith(RESERVED_PREFIX) and key[len(RESERVED_PREFIX) :] in RESERVED_ATTRIBUTES:
            key = key[len(RESERVED_PREFIX) :]
        header[key] = value
    return channels, header
