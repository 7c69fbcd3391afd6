"""DisneyPrincipled against Mitsuba 3's `principled` (a peer's values) where the two define the
same lobe, and Mitsuba's chi-square test on its sampler.

Mitsuba's `principled` follows Burley 2015 (with transmission): its diffuse lobe is written as
Lambert plus a retro-reflection term, the same function as Burley 2012's diffuse for flatness 0
(the two agree to 5e-7, Mitsuba's float32, in issue 22's sweep), but its sheen, clearcoat and
dielectric specular Fresnel differ, so the whole BSDF is the same in both only for the metallic
specular lobe (metallic = 1: Schlick's Fresnel of the base colour, anisotropic GGX with
α = max(0.001, r²/a), max(0.001, r² a), a = √(1 − 0.9 anisotropic), separable Smith masking),
which these tests compare; models/disneyprincipled.rs lists the differences."""

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba", reason="Mitsuba 3 is not installed (pip install mitsuba)")

import bbm  # noqa: E402
from conftest import random_directions  # noqa: E402

BASE = [0.9, 0.6, 0.3]


def _max_rel_diff(ours, theirs, rng, n=300):
    """Largest relative difference of Mitsuba's eval (cosine included, its si.wi is bbm's wo)
    and bbm's eval · i.z over n random pairs of upper-hemisphere directions."""
    mi.set_variant("scalar_rgb")
    p = mi.load_dict(theirs)
    b = bbm.parse(ours)
    ctx, si = mi.BSDFContext(), mi.SurfaceInteraction3f()
    views, lights = random_directions(n, rng), random_directions(n, rng)
    want = b.eval(lights, views) * lights[:, 2:3]
    worst = 0.0
    for v, l, w in zip(views, lights, want):
        si.wi = mi.Vector3f(*v)
        got = np.array(p.eval(ctx, si, mi.Vector3f(*l)))
        worst = max(worst, float(np.max(np.abs(got - w) / np.maximum(np.abs(w), 1e-6))))
    return worst


def _principled(**kw):
    d = {"type": "principled", "base_color": {"type": "rgb", "value": BASE}}
    d.update(kw)
    return d


@pytest.mark.parametrize("roughness, anisotropic", [(0.5, 0.0), (0.3, 0.0), (0.4, 0.7)])
def test_the_metallic_lobe_is_mitsubas(rng, roughness, anisotropic):
    ours = (f"DisneyPrincipled(baseColor = {BASE}, metallic = 1, roughness = {roughness}, "
            f"anisotropic = {anisotropic})")
    theirs = _principled(metallic=1.0, roughness=roughness, anisotropic=anisotropic)
    # Mitsuba computes in float32.
    assert _max_rel_diff(ours, theirs, rng) < 1e-4


def test_another_roughness_is_not(rng):
    ours = f"DisneyPrincipled(baseColor = {BASE}, metallic = 1, roughness = 0.5)"
    assert _max_rel_diff(ours, _principled(metallic=1.0, roughness=0.55), rng) > 0.05


def test_mitsubas_chi2_test_passes_on_every_lobe():
    try:
        mi.set_variant("llvm_ad_rgb")
    except Exception as e:  # libLLVM missing or too old
        pytest.skip(f"llvm_ad_rgb unavailable ({e}); install libllvm19 and set "
                    "DRJIT_LIBLLVM_PATH to its libLLVM-19.so")
    import bbm.mitsuba  # noqa: F401  (registers the plugin for the variant)
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

    model = ("DisneyPrincipled(baseColor = [0.7, 0.3, 0.1], metallic = 0.3, subsurface = 0.5, "
             "roughness = 0.5, anisotropic = 0.5, sheen = 1, clearcoat = 1, "
             "clearcoatGloss = 0.3)")
    for wi in ([0.0, 0.0, 1.0], [0.6, 0.0, 0.8]):
        sample_func, pdf_func = BSDFAdapter("bbm", {"type": "bbm", "bsdf": model}, wi=wi)
        chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func,
                             pdf_func=pdf_func, sample_dim=3)
        assert chi2.run(), chi2.messages
