"""Python-defined BSDFs: a numpy GGX under bbm's checks, tools and Aggregate; planted defects
fail the check that should catch them; exceptions in callbacks surface from the bbm call."""

import numpy as np
import pytest

import bbm
from conftest import random_directions
from numpy_ggx import NumpyGGX

GGX = "GGX(albedo = 1, roughness = 0.3, eta = 1.5)"

# Every check runs with its default options: the check engine calls the model in batches, so
# a numpy model pays Python's price a few hundred times per check (the call counts are
# asserted below; python/bench/bench_check.py times each check).


def test_numpy_ggx_is_bbms_ggx(rng):
    m, b = NumpyGGX(), bbm.parse(GGX)
    wi, wo = random_directions(5000, rng, upper=False), random_directions(5000, rng, upper=False)
    np.testing.assert_allclose(m.eval(wi, wo), b.eval(wi, wo), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(m.pdf(wi, wo), b.pdf(wi, wo), rtol=1e-10, atol=1e-12)
    # Its sampler maps u differently (the checks judge it); its pdf is bbm's.
    wo = random_directions(5000, rng)
    a, pa, _ = m.sample(wo, rng.random((5000, 2)))
    ok = pa > 0
    np.testing.assert_allclose(pa[ok], b.pdf(a[ok], wo[ok]), rtol=1e-10)


def test_wrapped_model_answers_like_the_object(rng):
    m = NumpyGGX(roughness=0.2)
    w = bbm.as_bsdf(m)
    assert w.python_defined and w.name == "Python" and str(w).startswith("<python NumpyGGX")
    wi, wo = random_directions(100, rng), random_directions(100, rng)
    np.testing.assert_array_equal(w.eval(wi, wo), m.eval(wi, wo))
    np.testing.assert_array_equal(w.pdf(wi, wo), m.pdf(wi, wo))
    u = rng.random((100, 2))
    np.testing.assert_array_equal(w.sample(wo, u)[0], m.sample(wo, u)[0])
    assert w.eval(wi[0], wo[0]).shape == (3,)  # a batch of one


def test_numpy_ggx_passes_every_check():
    m = NumpyGGX()
    suite = bbm.check(m, "all")
    assert [c.check for c in suite.checks] == list(bbm.CHECKS)
    assert suite.passed, str(suite)
    assert sum(m.calls.values()) < 2000, m.calls
    # With its own reflectance (the derived one is used above).
    m = NumpyGGX(roughness=0.1, reflectance=True)
    assert bbm.check(m, "reflectance").passed and m.calls["reflectance"] > 0


@pytest.mark.parametrize("defect, check", [
    ("pdf_scale", "pdfInt"),
    ("sampling_roughness", "sample"),
    ("non_reciprocal", "reciprocity"),
])
def test_planted_defects_fail_their_check(defect, check):
    m = NumpyGGX(roughness=0.1 if defect == "pdf_scale" else 0.3, defect=defect)
    r = bbm.check(m, check)
    assert not r.passed, r.text
    assert r.failures
    good = bbm.check(NumpyGGX(roughness=m.alpha), check)
    assert good.passed, good.text


def test_a_python_model_inside_aggregate(rng):
    m = NumpyGGX(roughness=0.2, reflectance=True)
    lam = bbm.parse("Lambertian(albedo = 0.4)")
    agg = bbm.Aggregate(m, lam)
    native = bbm.parse("Aggregate(GGX(albedo = 1, roughness = 0.2, eta = 1.5), "
                       "Lambertian(albedo = 0.4))")
    wi, wo = random_directions(500, rng), random_directions(500, rng)
    np.testing.assert_allclose(agg.eval(wi, wo), native.eval(wi, wo), rtol=1e-10)
    np.testing.assert_allclose(agg.pdf(wi, wo), native.pdf(wi, wo), rtol=1e-10)
    a, pa, ca = agg.sample(wo, rng.random((500, 2)))
    ok = ca != 0
    np.testing.assert_allclose(pa[ok], native.pdf(a[ok], wo[ok]), rtol=1e-10)
    assert set(np.unique(ca[ok])) == {bbm.DIFFUSE, bbm.SPECULAR}
    assert agg.python_defined and agg.children[0] is m
    assert str(agg).startswith("Aggregate(<python NumpyGGX")
    assert bbm.check(agg, "pdf", samples=2000).passed


def test_tools_on_a_python_model():
    m, b = NumpyGGX(), bbm.parse(GGX)
    np.testing.assert_allclose(bbm.render_sphere(m, width=24, height=24),
                               bbm.render_sphere(b, width=24, height=24), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(bbm.plot(m, "pdf", width=16, height=8, samples=4),
                               bbm.plot(b, "pdf", width=16, height=8, samples=4), rtol=1e-9)
    s = bbm.plot(m, "sample", width=16, height=8, samples=256)
    assert abs(s.sum() - bbm.plot(b, "sample", width=16, height=8, samples=256).sum()) < 0.02


def test_derived_reflectance_is_the_albedo(rng):
    m, b = NumpyGGX(roughness=0.4), bbm.parse("GGX(albedo = 1, roughness = 0.4, eta = 1.5)")
    wo = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, 0.9, np.sqrt(1 - 0.81)]])
    got = bbm.as_bsdf(m).reflectance(wo)
    # The albedo ∫ f cos by BSDF sampling with bbm's GGX, 2e5 samples per direction.
    n = 200_000
    for k, o in enumerate(wo):
        wi, pdf, _ = b.sample(o, rng.random((n, 2)))
        ok = pdf > 0
        w = np.where(ok[:, None], b.eval(wi, o) * np.abs(wi[:, 2:3])
                     / np.where(ok, pdf, 1)[:, None], 0)
        np.testing.assert_allclose(got[k], w.mean(axis=0), rtol=0.03)
    assert m.calls["eval"] == 1  # one batch for all directions


class Minimal:
    """No component/unit parameters, grey results, (wi, pdf) samples: still a BSDF."""

    def eval(self, wi, wo):
        return np.where((wi[:, 2] > 0) & (wo[:, 2] > 0), 0.5 / np.pi, 0.0)

    def pdf(self, wi, wo):
        return np.where((wi[:, 2] > 0) & (wo[:, 2] > 0), wi[:, 2] / np.pi, 0.0)

    def sample(self, wo, u):
        r, phi = np.sqrt(u[:, 0]), 2 * np.pi * u[:, 1]
        wi = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - u[:, 0])], axis=1)
        return wi, self.pdf(wi, wo)


def test_a_minimal_model_is_lambertian(rng):
    m, lam = bbm.as_bsdf(Minimal()), bbm.parse("Lambertian(albedo = 0.5)")
    wi, wo = random_directions(100, rng), random_directions(100, rng)
    np.testing.assert_allclose(m.eval(wi, wo), lam.eval(wi, wo), rtol=1e-14)
    np.testing.assert_allclose(m.reflectance(wo), lam.reflectance(wo), rtol=1e-12)
    assert bbm.check(Minimal(), "all").passed


class Failing(NumpyGGX):
    def __init__(self, after, **kw):
        super().__init__(**kw)
        self.after = after

    def eval(self, wi, wo, component="all", unit="radiance"):
        if self.calls["eval"] >= self.after:
            self.calls["eval"] += 1
            raise ZeroDivisionError("planted")
        return super().eval(wi, wo, component, unit)


def test_a_callback_exception_surfaces_from_the_call():
    m = Failing(after=2)
    with pytest.raises(ZeroDivisionError, match="planted") as e:
        bbm.check(m, "reciprocity", samples=100000)
    assert any("during check" in n for n in getattr(e.value, "__notes__", []))
    # After the first failure no more Python calls are made (one in flight per thread).
    assert m.calls["eval"] <= 3 + bbm.get_num_threads()
    with pytest.raises(ZeroDivisionError):
        bbm.render_sphere(Failing(after=0), width=8, height=8)
    with pytest.raises(ZeroDivisionError):
        bbm.Aggregate(Failing(after=0), bbm.parse("Lambertian()")).eval([0, 0, 1], [0, 0, 1])
    agg = bbm.Aggregate(Failing(after=1), bbm.parse("Lambertian()"))
    agg.eval([0, 0, 1], [0, 0, 1])  # the first call works, the next fails, every time
    with pytest.raises(ZeroDivisionError):
        agg.eval([0, 0, 1], [0, 0, 1])


class WrongShape(NumpyGGX):
    # Its own sample calls pdf, so the wrong shape is planted in eval (which nothing else calls).
    def eval(self, wi, wo, component="all", unit="radiance"):
        return np.zeros((len(wi), 2))


def test_a_wrong_result_shape_is_a_value_error():
    with pytest.raises(ValueError, match=r"eval returned an array of shape \(\d+, 2\)"):
        bbm.check(WrongShape(), "reciprocity", samples=100)


def test_not_a_bsdf():
    with pytest.raises(TypeError, match="has no pdf, sample"):
        bbm.as_bsdf(type("OnlyEval", (), {"eval": lambda self, a, b: a})())
