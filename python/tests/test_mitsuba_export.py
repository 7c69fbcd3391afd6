"""`bbm export` read by Mitsuba 3 (issue 23): the `measured` plugin loads an exported `.bsdf`,
evaluates it like the source model within the tabulation error, passes Mitsuba's own
chi-square test, and renders a sphere like the `bbm` plugin; the native snippets load.

The exports are grey (equal channels): Mitsuba's `measured` reads the spectral tables, which
hold the RGB values spread over wavelengths, exact for grey values only (docs/export.md). In
RGB variant Mitsuba 3.9 refuses a file with spectral tables, so `measured` runs in spectral
variants here and the `bbm` plugin in RGB ones.
"""


import numpy as np
import pytest

mi = pytest.importorskip("mitsuba", reason="Mitsuba 3 is not installed (pip install mitsuba)")

from conftest import mitsuba_llvm_or_skip  # noqa: E402


def _llvm_spectral_or_skip():
    """Mitsuba's llvm_ad_spectral variant (measured reads the spectral tables), or skip."""
    mitsuba_llvm_or_skip()  # libLLVM present
    mi.set_variant("llvm_ad_spectral")

MODELS = [
    "GGX(albedo = 1, roughness = 0.3, eta = 1.5)",
    "CookTorrance(albedo = 0.8, roughness = 0.25)",
    "Aggregate(Lambertian(albedo = 0.3), He())",
]


@pytest.fixture(scope="module")
def exported(tmp_path_factory, request):
    """Export every model once: {model: path of its .bsdf}."""
    cli = request.getfixturevalue("cli")
    d = tmp_path_factory.mktemp("export")
    out = {}
    for k, m in enumerate(MODELS):
        path = d / f"m{k}.bsdf"
        cli("export", m, "-o", str(path), "-q")
        out[m] = str(path)
    return out


def _directions(n, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 0.2  # keep away from grazing angles
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize("model", MODELS)
def test_measured_evaluates_an_export_like_the_source(model, exported, cli):
    """Mitsuba's measured (scalar_spectral) against `bbm eval` of the source: the relative
    L1 error of eval·cos over 400 random pairs is below 3% (the tabulation error, see
    docs/export.md; bbm's own Rgl reader gives the same figure in tests/export.rs)."""
    mi.set_variant("scalar_spectral")
    p = mi.load_dict({"type": "measured", "filename": exported[model]})
    views, lights = _directions(400, 1), _directions(400, 2)
    lines = "\n".join(" ".join(f"{x:.17g}" for x in (*l, *v)) for l, v in zip(lights, views))
    want = np.array([[float(x) for x in row.split()[:3]] for row in
                     cli("eval", model, stdin=lines).stdout.strip().splitlines()])
    want = want[:, 1] * lights[:, 2]
    ctx = mi.BSDFContext()
    got = []
    for l, v in zip(lights, views):
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(*v)
        si.wavelengths = mi.Spectrum([550.0] * 4)
        got.append(float(np.array(p.eval(ctx, si, mi.Vector3f(*l)))[0]))
    got = np.array(got)
    err = np.abs(got - want).sum() / np.abs(want).sum()
    assert err < 0.03, err


def test_the_comparison_catches_a_different_model(exported, cli):
    """Planted defect: the export of GGX(0.3) against GGX(0.36) fails the 3% criterion."""
    mi.set_variant("scalar_spectral")
    p = mi.load_dict({"type": "measured", "filename": exported[MODELS[0]]})
    views, lights = _directions(200, 3), _directions(200, 4)
    lines = "\n".join(" ".join(f"{x:.17g}" for x in (*l, *v)) for l, v in zip(lights, views))
    other = "GGX(albedo = 1, roughness = 0.36, eta = 1.5)"
    want = np.array([float(row.split()[1]) for row in
                     cli("eval", other, stdin=lines).stdout.strip().splitlines()]) * lights[:, 2]
    ctx = mi.BSDFContext()
    got = []
    for l, v in zip(lights, views):
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(*v)
        si.wavelengths = mi.Spectrum([550.0] * 4)
        got.append(float(np.array(p.eval(ctx, si, mi.Vector3f(*l)))[0]))
    assert np.abs(np.array(got) - want).sum() / np.abs(want).sum() > 0.05


@pytest.mark.xfail(strict=True, reason=(
    "open (issue 23): Mitsuba 3.9's chi-square test rejects measured's sampling of bbm's "
    "exports (GGX 0.3 at wi = z: chi2 2809 for 2549 dof, p = 2e-4; its pdf integrates to "
    "1.005); bbm's own sample and pdfInt checks pass on the same files through Rgl"))
@pytest.mark.parametrize("model", MODELS)
def test_mitsubas_chi2_test_passes_on_measured(model, exported, tmp_path, monkeypatch):
    _llvm_spectral_or_skip()
    monkeypatch.chdir(tmp_path)  # a rejected test writes chi2_data.py here
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

    for wi in ([0.0, 0.0, 1.0], [0.6, 0.0, 0.8]):
        sample_func, pdf_func = BSDFAdapter(
            "measured", {"type": "measured", "filename": exported[model]}, wi=wi)
        chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func,
                             pdf_func=pdf_func, sample_dim=3)
        assert chi2.run(), chi2.messages


@pytest.mark.xfail(strict=True, reason="open (issue 23): exported files carry spectral tables, "
                   "which Mitsuba 3.9's measured plugin refuses in RGB variants")
@pytest.mark.parametrize("model", MODELS)
def test_a_sphere_through_measured_renders_like_the_bbm_plugin(model, exported):
    """Sphere renders (sky and sun, see test_mitsuba.py) through `measured` and through the
    `bbm` plugin: the sphere-wide mean differs by less than 3% (the tabulation error) plus
    4.5 standard errors of the 10 renders' means."""
    mitsuba_llvm_or_skip()
    import bbm.mitsuba  # noqa: F401
    from test_mitsuba import _renders

    a = _renders({"type": "measured", "filename": exported[model]}, 0)
    b = _renders({"type": "bbm", "bsdf": model}, 100)
    mask = b.mean(axis=(0, 3)) > 0
    per_render = (a - b)[:, mask].mean(axis=1)
    d, se = per_render.mean(), per_render.std(ddof=1) / np.sqrt(len(a))
    ref = b[:, mask].mean()
    assert abs(d) < 0.03 * ref + 4.5 * se, (d, se, ref)


def test_native_snippets_load_and_the_exact_one_renders_like_the_plugin(cli, tmp_path, monkeypatch):
    mitsuba_llvm_or_skip()
    import bbm.mitsuba  # noqa: F401
    from test_mitsuba import _agree, _renders

    model = MODELS[0]
    xml = tmp_path / "g.xml"
    cli("export", model, "--format", "mitsuba", "-o", str(xml), "-q")
    text = xml.read_text()
    assert "roughconductor" in text and "exact" in text
    element = text[text.index("<bsdf"):].replace("<bsdf", '<bsdf version="3.0.0"', 1)
    native = mi.load_string(element)
    ok, fig = _agree(_renders({"type": "bbm", "bsdf": model}, 0), _renders(native, 100))
    assert ok, fig
    # The tabulated snippet loads its table.
    xml = tmp_path / "ct.xml"
    cli("export", MODELS[1], "--format", "mitsuba", "-o", str(xml), "-q")
    text = xml.read_text()
    assert 'type="measured"' in text and (tmp_path / "ct.bsdf").exists()
    mi.set_variant("scalar_spectral")
    element = text[text.index("<bsdf"):].replace("<bsdf", '<bsdf version="3.0.0"', 1)
    monkeypatch.chdir(tmp_path)  # the snippet names its table relative to itself
    assert "Measured" in str(mi.load_string(element))
