"""Spectral mode at load: the colours as spectra, what it refuses (exit 2 with the key path),
every BSDF type at N wavelengths."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

import scenes
from geodesic.rendering._spectral import hero_wavelengths
from scenes import _registry
from scenes._errors import SceneError
from scenes._spectrum import blackbody_luminance, planck
from scenes.cli import main

_BOX = {
    "camera": {"type": "pinhole", "width": 4, "height": 4},
    "render": {"color": "spectral"},
    "sky": {"type": "constant", "radiance": [0.1, 0.2, 0.3]},
}


def _scene(bsdf, emitter=None, **extra):
    shape = {"type": "sphere", "radius": 1.0, "center": [0.0, 0.0, -3.0], "bsdf": bsdf}
    if emitter is not None:
        shape["emitter"] = emitter
    return {**_BOX, "shapes": [shape], **extra}


def _wavelengths(n=5):
    return hero_wavelengths(jnp.linspace(0.05, 0.95, n), 4)


@pytest.mark.parametrize("name", [n for n in _registry.names("bsdf") if not n.startswith("_")])
def test_every_bsdf_type_at_wavelengths_equals_its_grey_rgb(name):
    """With its default (grey) colours a BSDF's spectrum is constant (the closed-form grey
    coefficients), so each of the N channels of its spectral eval and sample weight equals its
    RGB value: to 1e-14 (S(S^-1(r)) rounding), whatever the BSDF does with its channels."""
    scene = scenes.load(_scene({"type": name}))
    lam = _wavelengths()
    objects, _ = scene.spectral.resolve(scene.objects, scene.sky, lam)
    bsdf_rgb, bsdf_spec = scene.objects[0].bsdf, objects[0].bsdf
    rng = np.random.default_rng(3)
    wo = rng.normal(size=(5, 3))
    wo[:, 2] = np.abs(wo[:, 2]) + 0.3
    wo = jnp.asarray(wo / np.linalg.norm(wo, axis=1, keepdims=True))
    wi = jnp.asarray([[0.3, -0.2, 0.93]] * 5)
    wi = wi / jnp.linalg.norm(wi, axis=1, keepdims=True)
    u = jnp.asarray(rng.uniform(size=(5, 3)))
    f_rgb, f_spec = np.asarray(bsdf_rgb.eval(wo, wi)), np.asarray(bsdf_spec.eval(wo, wi))
    assert f_spec.shape == (5, 4)
    np.testing.assert_allclose(f_spec, np.repeat(f_rgb[:, :1], 4, axis=1), rtol=1e-14, atol=1e-300)
    s_rgb, s_spec = bsdf_rgb.sample(wo, u), bsdf_spec.sample(wo, u)
    assert s_spec.weight.shape == (5, 4)
    np.testing.assert_array_equal(np.asarray(s_spec.wi), np.asarray(s_rgb.wi))
    np.testing.assert_allclose(
        np.asarray(s_spec.weight),
        np.repeat(np.asarray(s_rgb.weight)[:, :1], 4, axis=1),
        rtol=1e-14,
        atol=1e-300,
    )


def test_coloured_reflectance_and_emitters_resolve_to_their_spectra():
    scene = scenes.load(
        _scene(
            {"type": "lambertian", "reflectance": [0.2, 0.5, 0.9]},
            {"type": "area", "radiance": {"type": "blackbody", "temperature": 3000, "scale": 2.0}},
        )
    )
    lam = _wavelengths()
    objects, sky = scene.spectral.resolve(scene.objects, scene.sky, lam)
    rho = np.asarray(objects[0].bsdf.reflectance)
    assert rho.shape == (5, 4) and np.all((rho > 0) & (rho < 1))
    # a bluish reflectance: higher at the blue end than at the red end
    blue = np.asarray(
        scenes._spectrum.sigmoid_polynomial(
            scenes._spectrum.reflectance_coefficients((0.2, 0.5, 0.9)), jnp.asarray([450.0, 650.0])
        )
    )
    assert blue[0] > 0.8 and blue[1] < 0.3
    # the blackbody table is Planck's law, luminance 2 (not the upsampled RGB of its colour)
    emitted = np.asarray(objects[0].emitter.emitted(jnp.ones(5)))
    expected = 2.0 * np.asarray(planck(lam, 3000.0)) / blackbody_luminance(3000.0)
    np.testing.assert_allclose(emitted, expected, rtol=1e-14)
    assert np.all(np.asarray(objects[0].emitter.emitted(-jnp.ones(5))) == 0)  # one-sided
    assert np.asarray(sky.incoming(jnp.zeros((5, 3)))).shape == (5, 4)


def _error(tree, overrides=()):
    with pytest.raises(SceneError) as caught:
        scenes.load(tree, overrides)
    return caught.value


def test_bad_color_value_names_the_key():
    error = _error(_scene({"type": "lambertian"}), ["render.color=cmyk"])
    assert error.key_path == "render.color" and "spectral" in str(error)


def test_spectral_refuses_textures_at_their_key():
    checker = {"type": "checkerboard", "color0": [0.8, 0.8, 0.8], "color1": [0.1, 0.1, 0.1]}
    error = _error(_scene({"type": "lambertian", "reflectance": checker}))
    assert error.key_path == "shapes[0].bsdf.reflectance" and "texture" in str(error)
    named = {**_scene("matte"), "bsdfs": {"matte": {"type": "lambertian", "reflectance": checker}}}
    assert _error(named).key_path == "bsdfs.matte.reflectance"


def test_spectral_refuses_skies_it_cannot_upsample():
    tree = _scene({"type": "lambertian"})
    tree["sky"] = {"type": "grid"}
    assert _error(tree).key_path == "sky.type"


def test_spectral_refuses_white_balanced_blackbodies():
    emitter = {
        "type": "area",
        "radiance": {"type": "blackbody", "temperature": 3000, "white_balance": True},
    }
    error = _error(_scene({"type": "lambertian"}, emitter))
    assert error.key_path == "shapes[0].emitter.radiance" and "white" in str(error)


def test_spectral_refuses_disks_and_wormholes():
    error = _error("schwarzschild_disk", ["render.color=spectral"])
    assert error.key_path == "render.color" and "disk" in str(error)
    error = _error("ellis_wormhole", ["render.color=spectral"])
    assert error.key_path == "render.color" and "wormhole" in str(error)


def test_render_refuses_a_spectral_scene_without_its_spectra():
    import dataclasses

    import geodesic

    scene = scenes.load(_scene({"type": "lambertian"}))
    with pytest.raises(ValueError, match="spectra"):
        geodesic.render(dataclasses.replace(scene, spectral=None))


def test_cli_exits_2_on_a_bad_color(tmp_path, capsys):
    out = tmp_path / "x.exr"
    assert main(["render", "furnace", "-o", str(out), "--set", "render.color=hsv", "-q"]) == 2
    assert "render.color" in capsys.readouterr().err
    assert not out.exists()
