"""The texture interface and the table of texture types a scene file may name."""

from __future__ import annotations

import abc
from typing import ClassVar

#: ``type = "..."`` of a texture table -> its class (filled by :func:`texture_type`)
TEXTURE_TYPES: dict[str, type] = {}


def texture_type(name: str):
    """Class decorator: make ``cls`` the texture ``type = name`` of scene files."""

    def decorate(cls):
        if name in TEXTURE_TYPES and TEXTURE_TYPES[name] is not cls:
            raise ValueError(f"texture type {name!r} registered twice")
        TEXTURE_TYPES[name] = cls
        cls.type_name = name
        return cls

    return decorate


class AbstractTexture(abc.ABC):
    """An RGB function on the unit square of surface parameters uv (wrapping in u, clamped in
    v; see the package docstring for the orientation).

    Concrete textures are ``@pytree_dataclass`` es (they sit inside a BSDF's pytree, so
    renderers can jit over them) whose loader-visible fields are declared with
    :func:`scenes._registry.param`; a classmethod ``from_params(**params)`` builds one from
    what the loader read.
    """

    type_name: ClassVar[str]

    @abc.abstractmethod
    def lookup(self, uv, duv):
        """The texture's filtered value (n, 3) at ``uv`` (n, 2) over the footprint ellipse
        spanned by ``duv`` (n, 2, 2) (``duv[:, k]`` the (du, dv) of its k-th semi-axis;
        zeros: a point lookup). Non-finite uv or duv rows give finite values (the texel at
        uv 0, or a point lookup)."""

    @abc.abstractmethod
    def value_range(self) -> tuple[float, float]:
        """(smallest, largest) channel value any lookup can return (filtered values are means
        of point values); the loader checks them against the parameter's bounds."""
