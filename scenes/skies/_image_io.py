"""Reading an environment image into linear Rec.709 texels (H, W, 3).

* OpenEXR (recognised by its magic number, whatever the file name): the ``R``, ``G``, ``B``
  channels (or a single ``Y`` channel, as grey), taken as linear Rec.709.
* PNG, JPEG and the other formats Pillow reads: 8 bits per channel (greyscale and palette
  images are expanded, alpha is dropped; a 16-bit greyscale PNG keeps its 16 bits), decoded
  from sRGB to linear with the exact IEC 61966-2-1 curve.
"""

from __future__ import annotations

import os

import numpy as np

from geodesic import read_exr
from geodesic.rendering import srgb_to_linear

_EXR_MAGIC = b"\x76\x2f\x31\x01"


def load_environment_image(path: str | os.PathLike) -> np.ndarray:
    """Linear texels (H, W, 3) float32 of the image at ``path``, row 0 the top row.

    Raises ``FileNotFoundError`` if there is no file at ``path`` and ``ValueError`` naming
    the path if it cannot be read as an image (or an EXR has no R, G, B or Y channels).
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"environment image not found: {path}")
    with open(path, "rb") as file:
        magic = file.read(4)
    if magic == _EXR_MAGIC:
        return _load_exr(path)
    return _load_with_pillow(path)


def _load_exr(path: str) -> np.ndarray:
    channels, _ = read_exr(path)
    if all(name in channels for name in "RGB"):
        texels = np.stack([channels["R"], channels["G"], channels["B"]], axis=-1)
    elif "Y" in channels:
        texels = np.repeat(channels["Y"][..., None], 3, axis=-1)
    else:
        raise ValueError(
            f"environment image {path}: expected EXR channels R, G, B (or Y); "
            f"found {sorted(channels)}"
        )
    return np.ascontiguousarray(texels, dtype=np.float32)


def _load_with_pillow(path: str) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            image.load()
            if image.mode in ("I;16", "I;16B", "I;16L"):
                grey = np.asarray(image, dtype=np.float64) / 65535.0
                encoded = np.repeat(grey[..., None], 3, axis=-1)
            else:
                encoded = np.asarray(image.convert("RGB"), dtype=np.float64) / 255.0
    except (UnidentifiedImageError, OSError, ValueError) as error:
        raise ValueError(
            f"environment image {path}: not a readable EXR, PNG or JPEG image ({error})"
        ) from error
    return np.ascontiguousarray(srgb_to_linear(encoded), dtype=np.float32)
