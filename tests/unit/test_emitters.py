"""The area emitter: front-side emission, two-sided option, the radiance spec."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from scenes._color import luminance, radiance_from_spec
from scenes._registry import lookup, parameters
from scenes.emitters import AreaEmitter

RGB = np.array([18.387, 13.9873, 6.75357])  # mitsuba's Cornell box light


def test_one_sided_emits_only_in_front():
    emitter = AreaEmitter(radiance=RGB)
    cos = jnp.array([1.0, 0.3, 1e-300, 0.0, -1e-300, -0.7, -1.0, jnp.nan])
    # in front (cos > 0) the radiance itself, exactly; grazing (0), behind and NaN: zero
    expected = np.array([RGB, RGB, RGB] + [np.zeros(3)] * 5)
    np.testing.assert_array_equal(emitter.emitted(cos), expected)


def test_two_sided_emits_on_both_sides():
    emitter = AreaEmitter(radiance=RGB, two_sided=True)
    cos = jnp.array([0.5, -0.5, 0.0])
    np.testing.assert_array_equal(emitter.emitted(cos), [RGB, RGB, np.zeros(3)])
    # the flag is static (a compile-time constant) and replace() keeps the field consistent
    assert jax.tree_util.tree_leaves(emitter)[0].shape == (3,)
    back_only = dataclasses.replace(AreaEmitter(radiance=RGB), two_sided=True)
    np.testing.assert_array_equal(back_only.emitted(jnp.array(-1.0)), RGB)


def test_shapes_jit_vmap_and_grad():
    emitter = AreaEmitter(radiance=0.5)
    assert emitter.emitted(jnp.ones(())).shape == (3,)
    assert emitter.emitted(jnp.ones((4, 5))).shape == (4, 5, 3)
    out = jax.jit(lambda e, c: e.emitted(c))(emitter, jnp.array([1.0, -1.0]))
    np.testing.assert_array_equal(out, [[0.5] * 3, [0.0] * 3])
    batched = jax.vmap(lambda e: e.emitted(jnp.ones(())))(AreaEmitter(radiance=jnp.ones((6, 3))))
    assert batched.shape == (6, 3)
    # d(sum of emitted radiance over 2 front-facing samples)/d(rgb) = 2 per channel
    grad = jax.grad(lambda rgb: AreaEmitter(radiance=rgb).emitted(jnp.ones(2)).sum())(jnp.ones(3))
    np.testing.assert_array_equal(grad, [2.0, 2.0, 2.0])


def test_registered_with_its_parameters_and_blackbody_radiance():
    assert lookup("emitter", "area") is AreaEmitter
    kinds = {field.name: field.metadata["kind"] for field in parameters(AreaEmitter)}
    assert kinds == {"radiance": "radiance", "two_sided": "bool"}
    # what the loader builds from { type = "blackbody", temperature = "4500 K", scale = 10 }
    emitter = AreaEmitter(
        radiance=radiance_from_spec({"type": "blackbody", "temperature": "4500 K", "scale": 10.0})
    )
    front = emitter.emitted(jnp.array(1.0))
    assert abs(float(luminance(front)) - 10.0) < 1e-12  # the scale is the luminance
    assert front[0] > front[1] > front[2] > 0  # 4500 K: warm (R > G > B)
    np.testing.assert_array_equal(np.asarray(emitter.radiance), np.asarray(front))
