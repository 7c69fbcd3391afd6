"""The package's own surface: parsing, vectorised queries, introspection, errors, threads."""

import json
import pickle
import threading
import warnings

import numpy as np
import pytest

import bbm
from conftest import random_directions



def unit(d):
    """Rows of d normalised (the API refuses non-unit directions)."""
    return d / np.linalg.norm(d, axis=1, keepdims=True)

def test_parse_string_json_file_and_fit(tmp_path):
    b = bbm.parse("GGX(roughness = 0.2)")
    assert b.name == "GGX" and b.params["roughness"].value == 0.2
    j = bbm.parse('{"model": "GGX", "roughness": 0.2}', importer="json")
    assert str(j) == str(b)
    f = tmp_path / "m.txt"
    f.write_text("Aggregate(Lambertian(albedo = 0.3),\n  GGX(roughness = 0.25))")
    a = bbm.parse(f"@{f}")
    assert a.name == "Aggregate" and len(a.children) == 2
    fit = bbm.parse("ngan_ward:alum-bronze")
    assert fit.name and str(bbm.parse(str(fit))) == str(fit)


def test_syntax_error_has_the_cli_caret_text():
    with pytest.raises(bbm.BsdfSyntaxError) as e:
        bbm.parse("Aggregate(\n  GGX(roughnes = 0.2))")
    expected = (
        "error: unknown parameter `roughnes` for model `GGX`\n"
        " --> 2:7\n"
        "  |\n"
        "2 |   GGX(roughnes = 0.2))\n"
        "  |       ^^^^^^^^\n"
        "  = help: did you mean `roughness`?\n"
        "  = help: valid parameters: albedo, roughness, eta"
    )
    assert str(e.value) == expected
    assert (e.value.line, e.value.column) == (2, 7)
    assert e.value.help[0] == "did you mean `roughness`?"
    assert isinstance(e.value, ValueError) and isinstance(e.value, bbm.BsdfError)


def test_syntax_error_text_is_the_cli_stderr(cli):
    for text in ["GGX(roughnes = 0.2)", "Lambertian(albedo = [1, 2])", "GGX(roughness = 0.2, roughness = 0.3)", "GGX(0.1,"]:
        r = cli("eval", text, stdin="", check=False)
        assert r.returncode == 2
        with pytest.raises(bbm.BsdfSyntaxError) as e:
            bbm.parse(text)
        assert str(e.value) + "\n" == r.stderr


def test_missing_file_is_file_not_found():
    with pytest.raises(FileNotFoundError) as e:
        bbm.parse("@/nonexistent/model.txt")
    assert e.value.filename == "/nonexistent/model.txt"


def test_unknown_importer():
    with pytest.raises(ValueError, match="yaml"):
        bbm.parse("GGX()", importer="yaml")


def test_out_of_bounds_value_warns():
    with pytest.warns(bbm.BsdfWarning, match="outside its bounds"):
        b = bbm.parse("GGX(roughness = 2)")
    assert b.params["roughness"].value == 2.0


def test_eval_pdf_agree_with_the_cli(cli, rng):
    b = "Aggregate(Lambertian(albedo = [0.1, 0.2, 0.3]), GGX(roughness = 0.25, eta = 1.5))"
    wi, wo = random_directions(50, rng), random_directions(50, rng)
    wi[:5, 2] *= -1  # below the horizon too
    lines = "".join(" ".join(repr(float(x)) for x in (*i, *o)) + "\n" for i, o in zip(wi, wo))
    ref = np.loadtxt(cli("eval", b, stdin=lines).stdout.splitlines())
    m = bbm.parse(b)
    np.testing.assert_array_equal(m.eval(wi, wo), ref[:, :3])
    np.testing.assert_array_equal(m.pdf(wi, wo), ref[:, 3])
    np.testing.assert_array_equal(m.reflectance(wo), ref[:, 4:7])


def test_shapes_and_broadcasting(rng):
    b = bbm.parse("GGX(roughness = 0.3)")
    wo = random_directions(10, rng)
    n = np.array([0.0, 0.0, 1.0])
    assert b.eval(n, wo).shape == (10, 3)
    assert b.eval(wo, n).shape == (10, 3)
    assert b.eval(n, n).shape == (3,)
    assert isinstance(b.pdf(n, n), float)
    np.testing.assert_array_equal(b.eval(np.tile(n, (10, 1)), wo), b.eval(n, wo))
    np.testing.assert_array_equal(b.eval(wo[3], wo[5]), b.eval(wo, wo[5])[3])
    assert b.eval(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0, 3)
    wi, pdf, comp = b.sample(wo, rng.random((10, 2)))
    assert wi.shape == (10, 3) and pdf.shape == (10,) and comp.dtype == np.uint8
    wi1, pdf1, c1 = b.sample(n, [0.3, 0.6])
    assert wi1.shape == (3,) and isinstance(pdf1, float) and c1 == bbm.SPECULAR
    # integers and float32 are real numbers; a (N, 3) view with strides works
    big = np.asfortranarray(random_directions(7, rng))
    np.testing.assert_array_equal(b.eval(big, n), b.eval(np.ascontiguousarray(big), n))
    assert b.eval(np.array([0, 0, 1]), n.astype(np.float32)).shape == (3,)


@pytest.mark.parametrize("bad, exc, msg", [
    (np.zeros((4, 2)), ValueError, r"shape \(N, 3\)"),
    (np.zeros((2, 2, 3)), ValueError, "shape"),
    (np.zeros((4, 3), dtype=complex), TypeError, "complex"),
    (np.array([["a", "b", "c"]]), TypeError, "real numbers"),
    (np.zeros((4, 3), dtype=bool), TypeError, "bool"),
    ("xyz", TypeError, "real numbers"),
])
def test_bad_arrays_raise(bad, exc, msg):
    b = bbm.parse("Lambertian()")
    with pytest.raises(exc, match=msg):
        b.eval(bad, np.array([0.0, 0.0, 1.0]))


def test_mismatched_lengths_and_bad_options_raise(rng):
    b = bbm.parse("Lambertian()")
    with pytest.raises(ValueError, match="broadcast"):
        b.eval(random_directions(3, rng), random_directions(4, rng))
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        b.sample(random_directions(3, rng), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="component"):
        b.eval([0, 0, 1], [0, 0, 1], component="glossy")
    with pytest.raises(ValueError, match="unit"):
        b.pdf([0, 0, 1], [0, 0, 1], unit="photons")


def test_sampled_pdf_is_pdf_and_components(rng):
    b = bbm.parse("Aggregate(Lambertian(albedo = 0.5), GGX(roughness = 0.2, albedo = 0.5))")
    wo = random_directions(2000, rng)
    wi, pdf, comp = b.sample(wo, rng.random((2000, 2)))
    ok = comp != 0
    np.testing.assert_allclose(b.pdf(wi[ok], wo[ok]), pdf[ok], rtol=1e-12)
    assert set(np.unique(comp[ok])) == {bbm.DIFFUSE, bbm.SPECULAR}
    d = b.eval(wi, wo, component="diffuse")
    s = b.eval(wi, wo, component="specular")
    np.testing.assert_allclose(d + s, b.eval(wi, wo), rtol=1e-12)


def test_results_do_not_depend_on_the_thread_count(rng):
    b = bbm.parse("Aggregate(Lambertian(), GGX(roughness = 0.2))")
    n = 3 * bbm.WORK_UNIT + 17
    wi, wo, u = random_directions(n, rng), random_directions(n, rng), rng.random((n, 2))
    out = []
    for threads in (1, 2, 3):
        bbm.set_num_threads(threads)
        assert bbm.get_num_threads() == threads
        out.append((b.eval(wi, wo), b.pdf(wi, wo), *b.sample(wo, u),
                    bbm.plot(b, "sample", width=32, height=16, samples=64)))
    bbm.set_num_threads(0)
    for other in out[1:]:
        for x, y in zip(out[0], other):
            assert np.array_equal(x, y)


def test_the_gil_is_released_during_work(rng):
    b = bbm.parse("GGX(roughness = 0.2)")
    wi, wo = random_directions(1_000_000, rng), random_directions(1_000_000, rng)
    done = threading.Event()
    ticks = 0

    def work():
        for _ in range(3):
            b.eval(wi, wo)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks += 1  # only runs while the worker thread does not hold the GIL
    t.join()
    assert ticks > 1000


def test_models_and_params():
    ms = {m.name: m for m in bbm.models()}
    g = ms["GGX"]
    assert "Walter" in g.citation and g.description
    names = [p.name for p in g.params]
    assert names == ["albedo", "roughness", "eta"]
    r = g.params[1]
    assert (r.kind, r.default, r.upper) == ("scalar", 0.1, 1.0)
    assert "roughness" in r.flags
    assert ms["Aggregate"].takes_models
    p = bbm.parse("GGX(roughness = 0.4)").params
    assert list(p) == names
    assert p["roughness"].value == 0.4 and p["roughness"].default == 0.1
    assert p["albedo"].value == (0.5, 0.5, 0.5) and p["albedo"].lower == (0.0, 0.0, 0.0)


def test_every_default_model_round_trips_through_str():
    for m in bbm.models():
        if m.takes_models or any(p.default is None for p in m.params):
            continue
        b = bbm.parse(f"{m.name}()")
        again = bbm.parse(str(b))
        assert str(again) == str(b)
        assert repr(b) == f"bbm.parse({str(b)!r})"
        d = unit(np.array([[0.3, 0.2, 0.9], [0.0, 0.6, 0.8]]))
        np.testing.assert_array_equal(again.eval(d, d[::-1]), b.eval(d, d[::-1]))


def test_with_params():
    b = bbm.parse("GGX(roughness = 0.2)")
    c = b.with_params(roughness=0.5, albedo=[0.1, 0.2, 0.3])
    assert str(c) == "GGX(albedo = [0.1, 0.2, 0.3], roughness = 0.5, eta = 1.3)"
    assert b.params["roughness"].value == 0.2  # a copy
    assert b.with_params(albedo=np.float64(0.25)).params["albedo"].value == (0.25,) * 3
    with pytest.raises(bbm.BsdfSyntaxError, match="did you mean `roughness`"):
        b.with_params(roughnes=0.3)
    with pytest.raises(bbm.BsdfSyntaxError, match="takes 3 numbers"):
        b.with_params(albedo=[1, 2])
    with pytest.raises(bbm.BsdfSyntaxError, match="takes a number"):
        b.with_params(roughness="rough")
    with pytest.warns(bbm.BsdfWarning, match="outside its bounds"):
        b.with_params(eta=7)
    with pytest.raises(TypeError):
        b.with_params(roughness=True)
    with pytest.raises(TypeError, match="takes models"):
        bbm.parse("Aggregate(Lambertian())").with_params(albedo=0.1)


def test_pickle_round_trip():
    b = bbm.parse("Aggregate(Lambertian(albedo = 0.2), GGX(roughness = 0.3))")
    c = pickle.loads(pickle.dumps(b))
    assert str(c) == str(b)


def test_render_sphere_lambertian_is_albedo_over_pi_times_cos():
    b = bbm.parse("Lambertian(albedo = [0.8, 0.5, 0.2])")
    img = bbm.render_sphere(b, width=16, height=16)
    assert img.shape == (16, 16, 3) and img.dtype == np.float64
    y, x = np.mgrid[0:16, 0:16]
    nx, ny = (x - 8) / 8, (8 - y) / 8
    inside = nx**2 + ny**2 < 1
    nz = np.sqrt(np.where(inside, 1 - nx**2 - ny**2, 0))
    want = np.where(inside[..., None], np.array([0.8, 0.5, 0.2]) / np.pi * nz[..., None], 0)
    np.testing.assert_allclose(img, want, atol=1e-12)
    lit = bbm.render_sphere(b, width=16, height=16, light=[1, 0, 0])
    assert lit[8, 13, 0] > 0.05 and lit[8, 3, 0] == 0


def test_render_and_plot_validate_like_the_cli():
    b = bbm.parse("GGX()")
    with pytest.raises(ValueError, match="positive"):
        bbm.render_sphere(b, width=0)
    with pytest.raises(ValueError, match="exceeds"):
        bbm.render_sphere(b, width=1 << 20, height=1 << 20)
    with pytest.raises(ValueError, match="non-zero"):
        bbm.render_sphere(b, light=[0, 0, 0])
    with pytest.raises(ValueError, match="samples"):
        bbm.plot(b, "pdf", samples=0)
    with pytest.raises(ValueError, match="finite"):
        bbm.plot(b, "pdf", scale=float("nan"))
    with pytest.raises(ValueError, match="plot kind"):
        bbm.plot(b, "histogram")
    with pytest.raises(ValueError, match="BSDF queries, more than"):
        bbm.plot(b, "sample", samples=1 << 40)


def test_pdf_and_sample_plots_agree():
    b = bbm.parse("GGX(roughness = 0.3)")
    view = [0.6, 0.0, 0.8]
    p = bbm.plot(b, "pdf", width=32, height=16, view=view, samples=16)
    s = bbm.plot(b, "sample", width=32, height=16, view=view, samples=4096, mask_zero=True)
    assert p.shape == (16, 32, 3)
    assert abs(p.sum() - s.sum()) < 0.02 and np.abs(p - s).max() < 0.01


def test_check_matches_the_cli_json(cli):
    b = "GGX(roughness = 0.3)"
    for test, opts, args in [("pdf", {"samples": 2000}, ["--samples", "2000"]),
                             ("sample", {"samples": 5000, "trials": 2},
                              ["--samples", "5000", "--trials", "2"])]:
        got = bbm.check(bbm.parse(b), test, **opts)
        ref = json.loads(cli("check", test, b, "--json", *args).stdout)
        assert got.json() == ref
        assert got.passed and got.check == test
        assert got.text == cli("check", test, b, *args).stdout.split("\n", 1)[1]


def test_check_results_and_options():
    r = bbm.check(bbm.parse("GGX(roughness = 0.3)"), "pdfInt", samples=4000, trials=2)
    assert r.passed and r.criteria and all(c.status in ("pass", "info") for c in r.criteria)
    assert r.criterion(r.criteria[0].name) is r.criteria[0]
    assert isinstance(r.figures, dict)
    with pytest.raises(ValueError, match="did you mean `pdf`"):
        bbm.check(bbm.parse("GGX()"), "pdff")
    with pytest.raises(ValueError, match="at least 1"):
        bbm.check(bbm.parse("GGX()"), "pdf", samples=0)
    with pytest.raises(ValueError, match="significance"):
        bbm.check(bbm.parse("GGX()"), "pdf", significance=2)
    with pytest.raises(TypeError):
        bbm.check(bbm.parse("GGX()"), "pdf", sampels=10)
    with pytest.raises(TypeError, match="eval, sample and pdf"):
        bbm.check(object(), "pdf")


def test_computed_dependents_are_none_and_stay_computed():
    # Bagher's K, Lambda, c, theta0, k are computed from alpha and p when not given: their
    # value is None, they are not printed, and with_params keeps them computed.
    b = bbm.parse("Bagher(alpha = 0.4)")
    k = b.params["K"]
    assert k.value is None and k.default is None and "dependent" in k.flags
    assert "K =" not in str(b) and "alpha = [0.4, 0.4, 0.4]" in str(b)
    c = b.with_params(alpha=0.2)
    assert "K =" not in str(c) and c.params["K"].value is None
    d = unit(np.array([[0.3, 0.2, 0.9], [0.0, 0.6, 0.8]]))
    np.testing.assert_array_equal(bbm.parse(str(b)).eval(d, d[::-1]), b.eval(d, d[::-1]))
    given = bbm.parse("Bagher(alpha = 0.4, K = 3)")
    assert given.params["K"].value == (3.0, 3.0, 3.0)


def test_check_result_prints_and_judges_as_the_cli(cli):
    # The same BSDF, seed and options through the package and through `bbm check`: the same
    # text, verdict, exit code and JSON, INCONCLUSIVE included (100 samples are too few for
    # the Monte Carlo criteria to judge).
    b = "GGX(roughness = 0.3)"
    exit_codes = {"pass": 0, "fail": 1, "inconclusive": 3}
    for test, opts, args, expected in [
        ("reflectance", {"samples": 100}, ["--samples", "100"], "inconclusive"),
        ("pdf", {"samples": 2000}, ["--samples", "2000"], "pass"),
        ("all", {"samples": 100, "trials": 2}, ["--samples", "100", "--trials", "2"],
         "inconclusive"),
    ]:
        got = bbm.check(bbm.parse(b), test, **opts)
        shown = cli("check", test, b, *args, check=False)
        assert got.outcome == expected
        assert shown.returncode == exit_codes[got.outcome]
        assert got.passed == (shown.returncode == 0)
        assert got.text == shown.stdout.split("\n", 1)[1]
        assert str(got) == got.text
        assert got.json() == json.loads(cli("check", test, b, "--json", *args, check=False).stdout)
        results = got.checks if isinstance(got, bbm.CheckSuite) else (got,)
        for r in results:
            assert r.text in shown.stdout
            for c in r.criteria:
                assert c.line() in r.text.splitlines()
                # A criterion is judged as its check is: inconclusive has not passed.
                assert c.passed == (c.status in ("pass", "info"))
        if expected == "inconclusive":
            assert any(c.status == "inconclusive" and not c.passed
                       for r in results for c in r.criteria)


def test_constants_come_from_the_library():
    assert bbm.CHECKS == ("reflectance", "reciprocity", "adjoint", "pdf", "pdfInt", "sample")
    assert (bbm.NONE, bbm.DIFFUSE, bbm.SPECULAR, bbm.ALL) == (0, 1, 2, 3)
    kinds = {p.kind for m in bbm.models() for p in m.params}
    assert kinds <= set(bbm.PARAM_KINDS) and "scalar" in kinds
