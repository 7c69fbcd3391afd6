"""The Mitsuba 3 plugin: Mitsuba's own chi-square test on it, eval/sample conventions, and a
sphere render that matches Mitsuba's roughconductor within Monte Carlo noise."""

import os

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba", reason="Mitsuba 3 is not installed (pip install mitsuba)")
import drjit as dr  # noqa: E402

import bbm  # noqa: E402
from conftest import mitsuba_llvm_or_skip  # noqa: E402


def _llvm_or_skip():
    mitsuba_llvm_or_skip()
    import bbm.mitsuba  # noqa: F401  (registers for the variant)


@pytest.fixture
def scalar():
    mi.set_variant("scalar_rgb")
    import bbm.mitsuba  # noqa: F401
    yield


@pytest.fixture
def llvm():
    _llvm_or_skip()
    yield


def test_plugin_matches_bbm_in_mitsubas_conventions(scalar):
    b = bbm.parse("GGX(roughness = 0.3, eta = 1.5)")
    p = mi.load_dict({"type": "bbm", "bsdf": str(b)})
    assert "GGX" in str(p)
    ctx = mi.BSDFContext()
    si = mi.SurfaceInteraction3f()
    view, light = np.array([0.3, 0.1, 0.9]), np.array([-0.4, 0.2, 0.8])
    view, light = view / np.linalg.norm(view), light / np.linalg.norm(light)
    si.wi = mi.Vector3f(*view)  # Mitsuba: toward the camera
    got = np.array(p.eval(ctx, si, mi.Vector3f(*light)))
    want = b.eval(light, view) * light[2]  # bbm: wi toward the light, plus the cosine
    np.testing.assert_allclose(got, want, rtol=1e-5)
    np.testing.assert_allclose(p.pdf(ctx, si, mi.Vector3f(*light)), b.pdf(light, view), rtol=1e-5)
    bs, w = p.sample(ctx, si, 0.5, mi.Point2f(0.3, 0.7))
    wi, pdf, _ = b.sample(view, [0.3, 0.7])
    np.testing.assert_allclose(np.array(bs.wo), wi, atol=1e-6)
    np.testing.assert_allclose(bs.pdf, pdf, rtol=1e-5)
    np.testing.assert_allclose(np.array(w), b.eval(wi, view) * wi[2] / pdf, rtol=1e-5)
    with pytest.raises(Exception, match="unknown parameter"):
        mi.load_dict({"type": "bbm", "bsdf": "GGX(roughnes = 0.3)"})


@pytest.mark.parametrize("model", [
    "GGX(roughness = 0.3)",
    "Aggregate(Lambertian(albedo = 0.4), GGX(roughness = 0.15, albedo = 0.6))",
    "Ward(roughness = [0.3, 0.2])",
    "Lambertian()",
])
def test_mitsubas_chi2_test_passes(llvm, model):
    # Moderate roughness: at wi = (0, -0.9, 0.44) Mitsuba's test rejects sharp lobes
    # (α = 0.1) even for its own roughconductor, a limit of its grid, not of the plugin.
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

    for wi in ([0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, -0.9, float(np.sqrt(1 - 0.81))]):
        sample_func, pdf_func = BSDFAdapter("bbm", {"type": "bbm", "bsdf": model}, wi=wi)
        chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func,
                             pdf_func=pdf_func, sample_dim=3)
        assert chi2.run(), chi2.messages


def test_mitsubas_chi2_test_catches_a_wrong_pdf(llvm):
    """The adapter is not vacuous: bbm's pdf of another roughness fails Mitsuba's test."""
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

    sample_func, _ = BSDFAdapter("bbm", {"type": "bbm", "bsdf": "GGX(roughness = 0.3)"})
    _, pdf_func = BSDFAdapter("bbm", {"type": "bbm", "bsdf": "GGX(roughness = 0.36)"})
    chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func, pdf_func=pdf_func,
                         sample_dim=3)
    assert not chi2.run()


def _sphere_scene(bsdf, seed, spp, size):
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 2, "hide_emitters": True},
        "sensor": {
            "type": "orthographic",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 3], target=[0, 0, 0],
                                                       up=[0, 1, 0]) @ mi.ScalarTransform4f().scale(1.1),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": spp, "seed": seed},
        },
        "sphere": {"type": "sphere", "bsdf": bsdf},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
        "sun": {"type": "directional", "direction": [-0.5, -0.3, -1.0], "irradiance": 3.0},
    })


OURS = {"type": "bbm", "bsdf": "GGX(albedo = 1, roughness = 0.3, eta = 1.5)"}


def _roughconductor(alpha):
    return {"type": "roughconductor", "distribution": "ggx", "alpha": alpha, "eta": 1.5, "k": 0.0}


def _renders(bsdf, seed0, R=10, spp=32, size=32):
    return np.stack([np.array(mi.render(_sphere_scene(bsdf, seed0 + s, spp, size)))[..., :3]
                     for s in range(R)])


def _agree(a, b):
    """Whether two stacks of R independent renders agree within Monte Carlo noise.

    With d the per-pixel difference of the two means and s its standard error (from the spread
    of the R = 10 renders of each): (1) the sphere-wide mean of d is within 4.5 standard errors
    of 0 (Student-t with R - 1 = 9 degrees of freedom: P(|t| > 4.5) ≈ 1.5e-3), and (2) at most
    1% of the sphere's pixels have |d / s| > 5 (about 18 degrees of freedom: P ≈ 1e-4 per
    pixel). Returns (passed, figures).
    """
    R = len(a)
    mask = b.mean(axis=(0, 3)) > 0
    d = a.mean(0) - b.mean(0)
    s = np.sqrt(a.var(0, ddof=1) / R + b.var(0, ddof=1) / R)
    per_render = (a - b)[:, mask].mean(axis=1)
    dm, se = d[mask].mean(), per_render.std(ddof=1) / np.sqrt(R)
    frac = (np.abs(d[mask]) / np.maximum(s[mask], 1e-12) > 5).mean()
    return abs(dm) < 4.5 * se + 1e-7 and frac < 0.01, (dm, se, frac, mask.sum())


def test_sphere_render_matches_roughconductor(llvm):
    """The same BSDF in bbm and in Mitsuba's roughconductor renders the same sphere (a sky and
    a sun light it, so eval, pdf and sampling all contribute); another roughness does not."""
    a = _renders(OURS, 0)
    b = _renders(_roughconductor(0.3), 100)
    ok, fig = _agree(a, b)
    assert ok, fig
    assert fig[3] > 0.5 * 32 * 32 and a.mean(0).max() > 0.05  # a lit sphere
    wrong, fig = _agree(a, _renders(_roughconductor(0.4), 200))
    assert not wrong, f"the criterion does not tell roughness 0.3 from 0.4: {fig}"


def test_scalar_variant_renders(scalar):
    img = np.array(mi.render(_sphere_scene({"type": "bbm", "bsdf": "Lambertian()"}, 0, 4, 8)))
    assert img.shape == (8, 8, 3) and np.isfinite(img).all() and img.max() > 0
