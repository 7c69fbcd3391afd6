"""The Python API is as strict as the CLI: the shared input policy (src/query.rs), the
`values` criterion of every check, the counts of renders and plots, bounded counts, and a
check that stops at the first exception or invalid batch of a Python-defined BSDF."""

import warnings

import numpy as np
import pytest

import bbm
from conftest import ConstantBsdf

N = np.array([0.0, 0.0, 1.0])
OBLIQUE = np.array([0.6, 0.0, 0.8])


class NegativeSomewhere(ConstantBsdf):
    """Negative eval and pdf where wi.x > 0.5 (planted defect)."""

    def eval(self, wi, wo, component="all", unit="radiance"):
        f = super().eval(wi, wo)
        f[wi[:, 0] > 0.5] *= -1
        return f

    def pdf(self, wi, wo, component="all", unit="radiance"):
        p = super().pdf(wi, wo)
        p[wi[:, 0] > 0.5] *= -1
        return p


class NanSomewhere(ConstantBsdf):
    """NaN eval and pdf where wi.y > 0.5 (planted defect)."""

    def eval(self, wi, wo, component="all", unit="radiance"):
        f = super().eval(wi, wo)
        f[wi[:, 1] > 0.5] = np.nan
        return f

    def pdf(self, wi, wo, component="all", unit="radiance"):
        p = super().pdf(wi, wo)
        p[wi[:, 1] > 0.5] = np.nan
        return p


class Counting(ConstantBsdf):
    """Counts its calls; raises, or returns NaN, from the first one on."""

    def __init__(self, mode):
        self.mode, self.calls = mode, 0

    def _call(self, n):
        self.calls += 1
        if self.mode == "raise":
            raise RuntimeError("planted")
        return np.full(n, np.nan)

    def eval(self, wi, wo, component="all", unit="radiance"):
        return np.repeat(self._call(len(wi))[:, None], 3, axis=1)

    def pdf(self, wi, wo, component="all", unit="radiance"):
        return self._call(len(wi))

    def sample(self, wo, u, component="all", unit="radiance"):
        return wo, self._call(len(wo))


# --- the values criterion ------------------------------------------------------------------

@pytest.mark.parametrize("defect", [NegativeSomewhere, NanSomewhere])
def test_every_check_fails_a_python_bsdf_invalid_somewhere(defect):
    clean = bbm.check(ConstantBsdf(), "all", samples=2000, trials=2)
    for r in clean:
        assert r.criterion("values").status == "pass", r.text
    suite = bbm.check(defect(), "all", samples=2000, trials=2)
    assert not suite.passed
    assert len(suite) == len(bbm.CHECKS)
    for r in suite:
        c = r.criterion("values")
        assert c.status == "fail", r.text
        assert "out = [" in c.measured, c.measured
        figures = r.figures["values"]
        assert figures["negative"] + figures["non_finite"] > 0
        assert figures["examples"][0]["out"] is not None


def test_native_models_pass_the_values_criterion():
    r = bbm.check(bbm.parse("GGX(roughness = 0.3)"), "reciprocity", samples=2000)
    assert r.criterion("values").passed and r.passed


@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_sample_check_stops_at_the_first_exception_or_invalid_batch(mode):
    b = Counting(mode)
    if mode == "raise":
        with pytest.raises(RuntimeError, match="planted"):
            bbm.check(b, "sample")
    else:
        r = bbm.check(b, "sample")
        assert r.criterion("values").status == "fail"
        assert r.figures["values"]["stopped"]
    assert b.calls == 1


# --- renders and plots ---------------------------------------------------------------------

@pytest.mark.parametrize("defect, what", [(NegativeSomewhere, "negative"),
                                          (NanSomewhere, "non-finite")])
def test_renders_and_plots_count_invalid_values(defect, what):
    with pytest.warns(bbm.BsdfValueWarning, match="eval\\(in = "):
        img = bbm.render_sphere(defect(), width=16, height=16, light=OBLIQUE)
    assert img.shape == (16, 16, 3)
    with pytest.raises(ValueError, match="a strict run refuses"):
        bbm.render_sphere(defect(), width=16, height=16, light=OBLIQUE, strict=True)
    for kind in ["eval", "pdf"]:
        with pytest.warns(bbm.BsdfValueWarning):
            bbm.plot(defect(), kind, width=16, height=8, view=OBLIQUE)
        with pytest.raises(ValueError):
            bbm.plot(defect(), kind, width=16, height=8, view=OBLIQUE, strict=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bbm.render_sphere(bbm.parse("GGX()"), width=16, height=16, strict=True)
        bbm.render_sphere(ConstantBsdf(), width=16, height=16)


def test_a_negative_native_model_warns_like_the_cli():
    with pytest.warns(bbm.BsdfWarning, match="outside its bounds"):
        b = bbm.parse("Lambertian(albedo = -0.5)")
    with pytest.warns(bbm.BsdfValueWarning, match="negative"):
        bbm.render_sphere(b, width=8, height=8)


# --- the input policy shared with bbm eval -------------------------------------------------

BAD_DIRECTIONS = [
    (2 * N, "not a unit vector"),
    (np.array([0.0, 0.0, 1e-8]), "not a unit vector"),
    (np.array([0.0, 0.0, 5e-324]), "not a unit vector"),
    (np.zeros(3), "a zero vector"),
    (np.array([np.nan, 0.0, 1.0]), "not finite"),
    (np.array([0.0, np.inf, 1.0]), "not finite"),
]


@pytest.mark.parametrize("d, what", BAD_DIRECTIONS)
def test_bad_directions_are_refused_by_every_query(d, what):
    b = bbm.parse("GGX(roughness = 0.2)")
    for call in [lambda: b.eval(d, N), lambda: b.pdf(d, N), lambda: b.eval(N, d),
                 lambda: b.pdf(N, d), lambda: b.sample(d, [0.5, 0.5]),
                 lambda: b.reflectance(d)]:
        with pytest.raises(ValueError, match=what):
            call()


def test_refusals_name_the_row():
    b = bbm.parse("GGX()")
    wi = np.tile(N, (5, 1))
    wi[3] *= 2
    with pytest.raises(ValueError, match=r"wi\[3\]: the direction \[0, 0, 2\]"):
        b.eval(wi, N)
    with pytest.raises(ValueError, match=r"wo\[0\]"):
        b.eval_grad(N, 3 * N)


def test_the_cli_refuses_what_python_refuses(cli):
    b = "GGX(roughness = 0.2)"
    for d, _ in BAD_DIRECTIONS:
        line = " ".join(repr(float(x)) for x in (*d, *N)) + "\n"
        assert cli("eval", b, stdin=line, check=False).returncode == 2, line
        with pytest.raises(ValueError):
            bbm.parse(b).eval(d, N)


def test_grazing_unit_directions_are_valid_and_finite():
    b = bbm.parse("WalterDielectric()")
    wi = np.array([[1.0, 0.0, 5e-324], [0.0, -1.0, -1e-310], [0.707, 0.0, 0.707]])
    assert np.isfinite(b.eval(wi, N)).all() and np.isfinite(b.pdf(wi, N)).all()


@pytest.mark.parametrize("u", [[-0.1, 0.5], [0.5, 1.5], [np.nan, 0.5], [0.5, np.inf]])
def test_random_numbers_outside_the_unit_interval_are_refused(u):
    with pytest.raises(ValueError, match=r"u\[0\]: .* is outside \[0, 1\]"):
        bbm.parse("GGX()").sample(OBLIQUE, u)


def test_u_one_one_is_a_proper_draw():
    # u = 1 is drawn as the largest number below 1 (pbrt's OneMinusEpsilon): the same draw,
    # not an error (a microfacet reflection may still fall below the horizon: a failed draw).
    for m in ["GGX(roughness = 0.3)", "Lambertian()", "WalterDielectric()"]:
        b = bbm.parse(m)
        wi, pdf, lobe = b.sample(OBLIQUE, [1.0, 1.0])
        w2, p2, l2 = b.sample(OBLIQUE, [np.nextafter(1.0, 0.0)] * 2)
        assert np.array_equal(wi, w2) and pdf == p2 and lobe == l2, m
        if lobe != bbm.NONE:
            assert pdf == pytest.approx(b.pdf(wi, OBLIQUE), rel=1e-9)
    # A lobe that cannot miss draws at u = (1, 1).
    wi, pdf, lobe = bbm.parse("Lambertian()").sample(OBLIQUE, [1.0, 1.0])
    assert lobe != bbm.NONE and pdf > 0 and wi[2] > 0


# --- parameter values: finite or clamped ---------------------------------------------------

def test_an_unrepresentable_value_is_clamped_and_says_so():
    with pytest.warns(bbm.BsdfWarning) as w:
        b = bbm.parse("GGX(roughness = 1e-300)")
    assert any("clamped" in str(x.message) for x in w), [str(x.message) for x in w]
    assert 1e-8 < b.params["roughness"].value < 1e-6
    rng = np.random.default_rng(1)
    wi = rng.normal(size=(100, 3))
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    assert np.isfinite(b.eval(wi, OBLIQUE)).all() and np.isfinite(b.pdf(wi, OBLIQUE)).all()


def test_a_finite_value_outside_its_bounds_is_used_as_given():
    with pytest.warns(bbm.BsdfWarning, match="outside its bounds"):
        b = bbm.parse("GGX(roughness = 2)")
    assert b.params["roughness"].value == 2.0


# --- counts --------------------------------------------------------------------------------

def test_set_num_threads_is_bounded_like_the_cli():
    before = bbm.get_num_threads()
    for n, err in [(-1, ValueError), (513, ValueError), (10_000, ValueError), (2**70, ValueError),
                   (1.5, TypeError), (True, TypeError)]:
        with pytest.raises(err):
            bbm.set_num_threads(n)
    assert bbm.get_num_threads() == before
    bbm.set_num_threads(2)
    assert bbm.get_num_threads() == 2
    bbm.set_num_threads(0)


@pytest.mark.parametrize("option", ["samples", "theta", "phi", "trials", "pdf_samples",
                                    "max_error"])
def test_negative_check_counts_are_value_errors(option):
    with pytest.raises(ValueError, match=option):
        bbm.check(bbm.parse("GGX()"), "sample", **{option: -1})


def test_negative_sizes_are_value_errors():
    with pytest.raises(ValueError, match="width"):
        bbm.render_sphere(bbm.parse("GGX()"), width=-1)
    with pytest.raises(ValueError, match="samples"):
        bbm.plot(bbm.parse("GGX()"), "eval", samples=-3)


def test_a_check_suite_iterates_over_its_results():
    suite = bbm.check(bbm.parse("Lambertian()"), "all", samples=2000, trials=2)
    results = list(suite)
    assert [r.check for r in results] == list(bbm.CHECKS)
    assert suite[0] is results[0] and suite["pdfint"] is results[4]
    with pytest.raises(KeyError, match="the suite has"):
        suite["chi2"]
    with pytest.raises(TypeError):
        suite[1.5]
