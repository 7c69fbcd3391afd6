"""A peer's derivatives: Mitsuba 3's llvm_ad_rgb differentiates its own roughconductor, and
its forward-mode gradients with respect to alpha (and eta) equal bbm's exact derivatives of
the same model at the same directions, to float precision (Mitsuba computes in float32).

Which of Mitsuba's quantities equals which of bbm's models: the GGX roughconductor is bbm's
GGX (eval and pdf, uncorrelated Smith masking, visible-normal pdf); the isotropic Beckmann one
bbm's CookTorranceWalter in eval (Walter's rational Smith G1, as Mitsuba uses); the
anisotropic GGX one shares its visible-normal pdf with bbm's GGXHeitz (whose eval masks with
the height-correlated G, so only the pdf is compared); the anisotropic Beckmann one equals
bbm's CookTorranceHeitz in eval. Mitsuba's roughdielectric (GGX, isotropic and anisotropic) is
bbm's WalterDielectric in eval, reflected and refracted, from outside and inside, in both
transport modes, with respect to alpha (alpha_u, alpha_v) and eta (measured: largest
difference relative to the largest magnitude 2.9e-7 to 6.9e-6, the largest for d/dη of
refraction from inside, near total internal reflection).
"""

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba", reason="Mitsuba 3 is not installed (pip install mitsuba)")
import drjit as dr  # noqa: E402

import bbm  # noqa: E402
from conftest import mitsuba_llvm_or_skip  # noqa: E402

#: float32's precision, with the headroom of a few operations: the largest difference,
#: relative to the largest magnitude over the directions (a derivative that crosses zero
#: inside the lobe has float32 rounding far above its own size near the crossing).
FLOAT_PRECISION = 1e-5


def _directions(rng, n):
    t, p = rng.uniform(0.2, 1.2, n), rng.uniform(0.0, 2 * np.pi, n)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], 1)


def _mitsuba_gradients(plugin, key, light, view):
    """Mitsuba's eval/cos, pdf and their forward-mode derivatives along parameter `key`."""
    b = mi.load_dict(plugin)
    params = mi.traverse(b)
    dr.enable_grad(params[key])
    params.update()
    si = dr.zeros(mi.SurfaceInteraction3f, len(view))
    si.wi = mi.Vector3f(view.T)  # Mitsuba's wi is toward the camera: bbm's wo
    ctx = mi.BSDFContext()
    f = b.eval(ctx, si, mi.Vector3f(light.T))  # includes the cosine of the light
    pdf = b.pdf(ctx, si, mi.Vector3f(light.T))
    dr.forward(params[key], dr.ADFlag.ClearEdges)
    cos = light[:, 2]
    return (np.array(f)[0] / cos, np.array(dr.grad(f))[0] / cos,
            np.array(pdf), np.array(dr.grad(pdf)))


def _close(got, want):
    """The largest difference relative to the largest magnitude (0 when both vanish)."""
    scale = np.max(np.abs(want))
    return np.max(np.abs(got - want)) / scale if scale > 0 else np.max(np.abs(got))


CASES = [
    # (Mitsuba plugin, bbm model, {Mitsuba key: bbm input}, compared: eval and/or pdf)
    ({"type": "roughconductor", "distribution": "ggx", "alpha": 0.3, "eta": 1.5, "k": 0.0},
     "GGX(roughness = 0.3, eta = 1.5, albedo = 1)",
     {"alpha.value": "GGX.roughness", "eta.value": "GGX.eta"}, ("eval", "pdf")),
    ({"type": "roughconductor", "distribution": "beckmann", "alpha": 0.3, "eta": 1.5, "k": 0.0},
     "CookTorranceWalter(roughness = 0.3, eta = 1.5, albedo = 1)",
     {"alpha.value": "CookTorranceWalter.roughness", "eta.value": "CookTorranceWalter.eta"},
     ("eval",)),
    ({"type": "roughconductor", "distribution": "ggx", "alpha_u": 0.2, "alpha_v": 0.5,
      "eta": 1.5, "k": 0.0},
     "GGXHeitz(roughness = [0.2, 0.5], eta = 1.5, albedo = 1)",
     {"alpha_u.value": "GGXHeitz.roughness[0]", "alpha_v.value": "GGXHeitz.roughness[1]"},
     ("pdf",)),
    ({"type": "roughconductor", "distribution": "beckmann", "alpha_u": 0.2, "alpha_v": 0.5,
      "eta": 1.5, "k": 0.0},
     "CookTorranceHeitz(roughness = [0.2, 0.5], eta = 1.5, albedo = 1)",
     {"alpha_u.value": "CookTorranceHeitz.roughness[0]",
      "alpha_v.value": "CookTorranceHeitz.roughness[1]"},
     ("eval",)),
]


@pytest.mark.parametrize("plugin, model, inputs, compared", CASES)
def test_roughconductor_gradients_equal_bbms(plugin, model, inputs, compared):
    mitsuba_llvm_or_skip()
    rng = np.random.default_rng(11)
    light, view = _directions(rng, 64), _directions(rng, 64)
    b = bbm.parse(model)
    f, df, names = b.eval_grad(light, view)
    p, dp, _ = b.pdf_grad(light, view)
    for key, name in inputs.items():
        mf, mdf, mp, mdp = _mitsuba_gradients(plugin, key, light, view)
        j = names.index(name)
        if "eval" in compared:
            assert _close(mf, f[:, 0]) < FLOAT_PRECISION, (model, "eval")
            assert _close(mdf, df[:, j, 0]) < FLOAT_PRECISION, (model, key, "d eval")
        if "pdf" in compared:
            assert _close(mp, p) < FLOAT_PRECISION, (model, "pdf")
            if np.any(mdp != 0):
                assert _close(mdp, dp[:, j]) < FLOAT_PRECISION, (model, key, "d pdf")
            else:  # the pdf does not depend on eta
                np.testing.assert_array_equal(dp[:, j], 0.0)


def test_a_wrong_derivative_differs_from_mitsubas():
    """The comparison is not vacuous: bbm's derivative at another roughness fails it."""
    mitsuba_llvm_or_skip()
    rng = np.random.default_rng(12)
    light, view = _directions(rng, 64), _directions(rng, 64)
    plugin, _, _, _ = CASES[0]
    _, mdf, _, _ = _mitsuba_gradients(plugin, "alpha.value", light, view)
    _, df, names = bbm.parse("GGX(roughness = 0.303, eta = 1.5, albedo = 1)").eval_grad(light, view)
    assert _close(mdf, df[:, names.index("GGX.roughness"), 0]) > 100 * FLOAT_PRECISION


# roughdielectric against WalterDielectric: reflection and refraction, views outside and
# inside the medium, radiance and importance. bbm's isotropic roughness is the pair
# (αx, αy), so Mitsuba's d/dalpha is the sum of bbm's two derivatives. Only eval is compared:
# the two choose the lobe differently in sampling, so their pdfs differ by design
# (docs/deviations.md).
DIELECTRIC_CASES = [
    ({"type": "roughdielectric", "distribution": "ggx", "alpha": 0.3, "int_ior": 1.5,
      "ext_ior": 1.0},
     "WalterDielectric(roughness = 0.3, eta = 1.5)", 1.5,
     {"alpha.value": ["WalterDielectric.roughness[0]", "WalterDielectric.roughness[1]"],
      "eta": ["WalterDielectric.eta"]}),
    ({"type": "roughdielectric", "distribution": "ggx", "alpha_u": 0.2, "alpha_v": 0.5,
      "int_ior": 1.33, "ext_ior": 1.0},
     "WalterDielectric(roughness = [0.2, 0.5], eta = 1.33)", 1.33,
     {"alpha_u.value": ["WalterDielectric.roughness[0]"],
      "alpha_v.value": ["WalterDielectric.roughness[1]"], "eta": ["WalterDielectric.eta"]}),
]


def _sphere_directions(rng, n):
    """Unit directions on the whole sphere, |z| > 0.2 (float32 has few digits at grazing)."""
    v = rng.normal(size=(6 * n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v[np.abs(v[:, 2]) > 0.2][:n]


def _mitsuba_eval_gradient(plugin, key, light, view, mode):
    """Mitsuba's eval/|cos| and its forward-mode derivative along parameter `key`."""
    b = mi.load_dict(plugin)
    params = mi.traverse(b)
    dr.enable_grad(params[key])
    params.update()
    si = dr.zeros(mi.SurfaceInteraction3f, len(view))
    si.wi = mi.Vector3f(view.T)
    f = b.eval(mi.BSDFContext(mode), si, mi.Vector3f(light.T))
    dr.forward(params[key], dr.ADFlag.ClearEdges)
    cos = np.abs(light[:, 2])
    return np.array(f)[0] / cos, np.array(dr.grad(f))[0] / cos


def _near_critical(light, view, eta):
    """Internal reflections whose microfacet cosine is within 0.02 of the critical angle's,
    where dF/dη is unbounded and float32 rounding in Mitsuba grows without bound."""
    m = light + view
    m /= np.linalg.norm(m, axis=1, keepdims=True)
    c = np.abs(np.sum(view * m, axis=1))
    inside = (view[:, 2] < 0) & (light[:, 2] < 0)
    return inside & (np.abs(c - np.sqrt(1 - 1 / eta**2)) < 0.02)


@pytest.mark.parametrize("plugin, model, eta, inputs", DIELECTRIC_CASES)
@pytest.mark.parametrize("side", ["outside", "inside"])
@pytest.mark.parametrize("unit", ["radiance", "importance"])
def test_roughdielectric_gradients_equal_walterdielectrics(plugin, model, eta, inputs, side,
                                                          unit):
    mitsuba_llvm_or_skip()
    mode = mi.TransportMode.Radiance if unit == "radiance" else mi.TransportMode.Importance
    rng = np.random.default_rng(13)
    view = _sphere_directions(rng, 256)
    view[:, 2] = np.abs(view[:, 2]) * (1 if side == "outside" else -1)
    light = _sphere_directions(rng, 256)
    f, df, names = bbm.parse(model).eval_grad(light, view, unit=unit)
    refracted = light[:, 2] * view[:, 2] < 0
    keep = ~_near_critical(light, view, eta)
    for key, ours in inputs.items():
        mf, mdf = _mitsuba_eval_gradient(plugin, key, light, view, mode)
        d = sum(df[:, names.index(n), 0] for n in ours)
        assert _close(mf, f[:, 0]) < FLOAT_PRECISION, (model, side, unit, "eval")
        for lobe, where in (("reflection", ~refracted & keep), ("refraction", refracted)):
            # Both lobes have derivatives to compare.
            assert np.count_nonzero(d[where]) > 15, (model, side, unit, lobe)
            assert _close(mdf[where], d[where]) < FLOAT_PRECISION, (model, side, key, lobe)


def test_a_wrong_dielectric_derivative_differs_from_mitsubas():
    """The dielectric comparison is not vacuous: bbm's derivative at another index fails."""
    mitsuba_llvm_or_skip()
    plugin, _, _, _ = DIELECTRIC_CASES[0]
    rng = np.random.default_rng(14)
    view, light = np.abs(_sphere_directions(rng, 256)), _sphere_directions(rng, 256)
    _, mdf = _mitsuba_eval_gradient(plugin, "eta", light, view, mi.TransportMode.Radiance)
    _, df, names = bbm.parse("WalterDielectric(roughness = 0.3, eta = 1.51)").eval_grad(
        light, view)
    assert _close(mdf, df[:, names.index("WalterDielectric.eta"), 0]) > 100 * FLOAT_PRECISION
