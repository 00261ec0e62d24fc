"""Precision is explicit: ``metrics`` alone computes in jax's float32 and says so (one
``metrics.PrecisionWarning``), ``metrics.enable_float64()`` makes it float64 without a warning,
and ``import geodesic`` turns float64 on. Each case runs in a fresh interpreter: jax's float64
switch is process-wide and cannot be turned back off once arrays exist."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

#: evaluates Kerr's g_dd at a jax point made from Python floats (twice: the warning comes once
#: per process) and prints what happened as JSON
PROBE = """
import json, warnings
warnings.simplefilter("always")
with warnings.catch_warnings(record=True) as caught:
    SETUP
    import jax.numpy as jnp
    import metrics
    metric = metrics.Kerr(spin=0.5)
    x_up = jnp.array([0.0, 10.0, 1.2, 0.3])
    dtypes = [str(metric.g_dd(x_up).dtype), str(metric.g_dd(x_up + 1.0).dtype)]
print(json.dumps({"dtypes": dtypes, "enabled": metrics.float64_enabled(),
    "warnings": [str(w.message) for w in caught
                 if issubclass(w.category, metrics.PrecisionWarning)]}))
"""


def _probe(setup):
    env = {k: v for k, v in os.environ.items() if not k.startswith("JAX_")}
    env["JAX_PLATFORMS"] = "cpu"
    code = textwrap.dedent(PROBE).replace("SETUP", setup)
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "setup, dtype, warns",
    [
        ("pass", "float32", True),  # metrics alone
        ("import metrics; metrics.enable_float64()", "float64", False),
        ("import geodesic", "float64", False),  # the engine turns it on
    ],
    ids=["metrics-alone", "enable_float64", "import-geodesic"],
)
def test_metrics_precision_is_explicit(setup, dtype, warns):
    seen = _probe(setup)
    assert seen["dtypes"] == [dtype, dtype]
    assert seen["enabled"] is (dtype == "float64")
    if warns:  # once per process, naming the fix
        assert len(seen["warnings"]) == 1, seen
        assert "metrics.enable_float64()" in seen["warnings"][0]
    else:
        assert seen["warnings"] == [], seen


@pytest.mark.parametrize(
    "module, point",
    [
        ("numpy", "numpy.array([0.0, 10.0, 1.2, 0.3])"),
        ("torch", "torch.tensor([0.0, 10.0, 1.2, 0.3], dtype=torch.float64)"),
    ],
    ids=["numpy", "torch"],
)
def test_numpy_and_torch_inputs_keep_their_dtype_and_never_warn(module, point):
    pytest.importorskip(module)
    code = (
        f"import warnings, {module}, metrics\n"
        "warnings.simplefilter('error', metrics.PrecisionWarning)\n"
        f"g = metrics.Kerr(spin=0.5).g_dd({point})\n"
        f"assert g.dtype == {module}.float64 and not metrics.float64_enabled()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
