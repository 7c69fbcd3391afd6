"""WalterDielectric against Mitsuba 3's ``roughdielectric`` (distribution ggx, alpha or
alpha_u/alpha_v, int_ior = eta, ext_ior = 1): the same BSDF value on random direction pairs
above and below the surface in both transport modes, and Mitsuba's own chi-square test on
bbm's sampler over the whole sphere.

Conventions (see ``bbm.mitsuba``): Mitsuba's ``si.wi`` is bbm's ``wo`` (the camera side in
radiance mode), Mitsuba's ``wo`` is bbm's ``wi``, and Mitsuba's eval includes |cos θ| of its
``wo``. The two sample differently (Mitsuba picks the lobe by the microfacet's Fresnel term
F(wo·m) with a third random number, bbm by the clamped macro-surface term with its two): the
densities differ by design (docs/deviations.md), so densities are compared only through each
sampler's own chi-square test.
"""

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba", reason="Mitsuba 3 is not installed (pip install mitsuba)")

import bbm  # noqa: E402
from conftest import mitsuba_llvm_or_skip  # noqa: E402

CASES = [
    # (bbm roughness, Mitsuba's alpha properties, eta)
    (0.3, {"alpha": 0.3}, 1.5),
    (0.1, {"alpha": 0.1}, 1.33),
    ([0.2, 0.5], {"alpha_u": 0.2, "alpha_v": 0.5}, 2.0),
]


def _pairs(rng, n):
    """Random unit direction pairs on the whole sphere, away from grazing (|z| > 0.05:
    Mitsuba computes in float32, and grazing values have no digits left there)."""
    def dirs():
        v = rng.normal(size=(4 * n, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        return v[np.abs(v[:, 2]) > 0.05][:n]
    return dirs(), dirs()


def _bbm(roughness, eta):
    r = f"[{roughness[0]}, {roughness[1]}]" if isinstance(roughness, list) else roughness
    return bbm.parse(f"WalterDielectric(roughness = {r}, eta = {eta})")


def _mitsuba(alpha, eta):
    return mi.load_dict({"type": "roughdielectric", "distribution": "ggx", "int_ior": eta,
                         "ext_ior": 1.0, **alpha})


@pytest.mark.parametrize("roughness, alpha, eta", CASES)
@pytest.mark.parametrize("mode", ["radiance", "importance"])
def test_eval_matches_roughdielectric_on_both_sides(roughness, alpha, eta, mode):
    mi.set_variant("scalar_rgb")
    ours, theirs = _bbm(roughness, eta), _mitsuba(alpha, eta)
    ctx = mi.BSDFContext(mi.TransportMode.Radiance if mode == "radiance"
                         else mi.TransportMode.Importance)
    rng = np.random.default_rng(12)
    wi, wo = _pairs(rng, 1500)
    want = ours.eval(wi, wo, unit=mode)[:, 0] * np.abs(wi[:, 2])
    got = np.empty(len(wi))
    si = mi.SurfaceInteraction3f()
    for k, (a, b) in enumerate(zip(wi, wo)):
        si.wi = mi.Vector3f(*b)
        got[k] = np.array(theirs.eval(ctx, si, mi.Vector3f(*a)))[0]
    transmitted = wi[:, 2] * wo[:, 2] < 0
    # Both sides and both lobes are exercised with non-zero values.
    for lobe in (transmitted, ~transmitted):
        assert (want[lobe] > 1e-3).sum() > 50
    rel = np.abs(got - want) / np.maximum(np.abs(want), 1e-3)
    worst = int(np.argmax(rel))
    # float32 against float64 (measured: median ~1e-7, 99% below 5e-6, max 2.5e-4).
    assert np.quantile(rel, 0.99) < 3e-5 and rel.max() < 1e-3, (
        f"worst {rel[worst]:.3g} at wi {wi[worst]}, wo {wo[worst]}: "
        f"Mitsuba {got[worst]:.6g}, bbm {want[worst]:.6g}")


def _adapter(sampler, density, view):
    """Mitsuba's chi-square functions for bbm's sample(view, u) and pdf(·, view)."""
    view = np.asarray(view, dtype=np.float64)

    def sample_func(sample):
        u = np.array(sample, dtype=np.float64).reshape(2, -1).T
        wi, pdf, _ = sampler.sample(np.tile(view, (len(u), 1)), u)
        ok = pdf > 0
        wi = np.where(ok[:, None], wi, 0.0)
        return (mi.Vector3f(np.ascontiguousarray(wi.T, dtype=np.float32)),
                mi.Float(ok.astype(np.float32)))

    def pdf_func(d):
        d = np.array(d, dtype=np.float64).reshape(3, -1).T
        p = density.pdf(d, np.tile(view, (len(d), 1)))
        return mi.Float(np.ascontiguousarray(p, dtype=np.float32))

    return sample_func, pdf_func


# Views whose lobes stay off the poles and are not too sharp for Mitsuba's grid (101 x 101
# cells, 400,000 samples): its own roughdielectric "integrates to 1.21" at normal incidence,
# and with alpha_u = 0.25 fails at (-0.4, 0.5, 0.77) and (0, -0.9, 0.44) (p < 1e-3). The test
# runs Mitsuba's own model at every view as a control.
VIEWS = [[0.6, 0.0, 0.8], [0.48, 0.36, -0.8], [-0.4, 0.5, 0.7681145747868608],
         [0.0, -0.9, 0.4358898943540674]]


@pytest.mark.parametrize("roughness, alpha, eta, views", [
    (0.3, {"alpha": 0.3}, 1.5, VIEWS),
    ([0.25, 0.5], {"alpha_u": 0.25, "alpha_v": 0.5}, 1.33, VIEWS[:2]),
])
def test_mitsubas_chi2_test_passes_on_the_sampler(roughness, alpha, eta, views, tmp_path,
                                                   monkeypatch):
    monkeypatch.chdir(tmp_path)  # a rejected test writes chi2_data.py into the working directory
    mitsuba_llvm_or_skip()
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

    b = _bbm(roughness, eta)
    theirs = {"type": "roughdielectric", "distribution": "ggx", "int_ior": eta, **alpha}
    for view in views:
        sample_theirs, pdf_theirs = BSDFAdapter("roughdielectric", theirs, wi=view)
        control = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_theirs,
                                pdf_func=pdf_theirs, sample_dim=3, sample_count=400_000)
        assert control.run(), f"Mitsuba's own model at {view}: {control.messages}"
        sample_func, pdf_func = _adapter(b, b, view)
        chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func,
                             pdf_func=pdf_func, sample_dim=2, sample_count=400_000)
        assert chi2.run(), f"{b} at {view}: {chi2.messages}"


def test_mitsubas_chi2_test_catches_a_wrong_refraction_density(tmp_path, monkeypatch):
    """Not vacuous: bbm's sampler against the density of another index fails."""
    monkeypatch.chdir(tmp_path)
    mitsuba_llvm_or_skip()
    from mitsuba.chi2 import ChiSquareTest, SphericalDomain

    sampler = bbm.parse("WalterDielectric(roughness = 0.3, eta = 1.5)")
    density = bbm.parse("WalterDielectric(roughness = 0.3, eta = 1.6)")
    sample_func, pdf_func = _adapter(sampler, density, VIEWS[1])
    chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func, pdf_func=pdf_func,
                         sample_dim=2, sample_count=400_000)
    assert not chi2.run()
