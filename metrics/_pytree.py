"""Frozen dataclasses that jax sees as pytrees (equinox's abstract/final pattern, without equinox).

A concrete class is decorated with :func:`pytree_dataclass`; its fields become pytree leaves that
``jit``, ``vmap`` and ``grad`` see (spin, mass, camera pose ...), except fields declared with
``static_field()`` (names, integer settings, flags), which are part of the tree structure and so
trigger a recompile when they change.

The class itself is part of the tree structure. (``jax.tree_util.register_dataclass`` is not used:
in jax 0.10 its tree definitions of two *different* classes with the same field layout compare
equal, e.g. ``Minkowski()`` and ``MinkowskiSpherical()``, and jit's cache then sometimes hands one
class the executable compiled for the other.)
"""

from __future__ import annotations

import dataclasses
from typing import TypeVar, dataclass_transform

import jax

_T = TypeVar("_T")


def static_field(**kwargs):
    """A dataclass field that is pytree metadata (hashable, compile-time constant), not a leaf."""
    metadata = dict(kwargs.pop("metadata", {}))
    metadata["static"] = True
    return dataclasses.field(metadata=metadata, **kwargs)


# dataclass_transform: type checkers see the generated __init__ and frozen fields
@dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field, static_field))
def pytree_dataclass(cls: type[_T]) -> type[_T]:
    """Make ``cls`` a frozen dataclass registered as a jax pytree.

    Fields whose metadata has ``static=True`` are metadata; all others are data leaves.
    Unflattening bypasses ``__init__`` (leaves may be tracers or placeholders inside jax
    transformations), as equinox does.
    """
    cls = dataclasses.dataclass(frozen=True)(cls)
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    data_fields = tuple(f.name for f in fields if not f.metadata.get("static", False))
    meta_fields = tuple(f.name for f in fields if f.metadata.get("static", False))

    def flatten_with_keys(obj):
        children = [(jax.tree_util.GetAttrKey(name), getattr(obj, name)) for name in data_fields]
        # the class in the aux data keeps tree definitions of different classes distinct
        return children, (cls, tuple(getattr(obj, name) for name in meta_fields))

    def flatten(obj):
        return (
            [getattr(obj, name) for name in data_fields],
            (cls, tuple(getattr(obj, name) for name in meta_fields)),
        )

    def unflatten(aux, children):
        obj = object.__new__(cls)
        for name, value in zip(data_fields, children):
            object.__setattr__(obj, name, value)
        for name, value in zip(meta_fields, aux[1]):
            object.__setattr__(obj, name, value)
        return obj

    jax.tree_util.register_pytree_with_keys(cls, flatten_with_keys, unflatten, flatten)
    return cls
