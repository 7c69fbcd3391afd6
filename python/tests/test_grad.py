"""Exact derivatives from Python: Bsdf.eval_grad / pdf_grad against central differences of
the values, the names of the inputs, and clear errors for what has no derivatives."""

import numpy as np
import pytest

import bbm
from conftest import ConstantBsdf


def directions(n, seed):
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0.2, 1.2, n)
    phi = rng.uniform(0.0, 2 * np.pi, n)
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)


def test_eval_and_pdf_derivatives_match_differences_in_roughness_and_directions():
    wi, wo = directions(16, 1), directions(16, 2)
    b = bbm.parse("GGX(roughness = 0.3, eta = 1.5)")
    f, df, names = b.eval_grad(wi, wo)
    p, dp, pnames = b.pdf_grad(wi, wo)
    assert names == pnames
    assert names[-6:] == ["wi.x", "wi.y", "wi.z", "wo.x", "wo.y", "wo.z"]
    assert df.shape == (16, len(names), 3) and dp.shape == (16, len(names))
    np.testing.assert_array_equal(f, b.eval(wi, wo))
    np.testing.assert_array_equal(p, b.pdf(wi, wo))
    k = names.index("GGX.roughness")
    at = lambda a: bbm.parse(f"GGX(roughness = {a!r}, eta = 1.5)")
    h = 1e-6
    num_f = (at(0.3 + h).eval(wi, wo) - at(0.3 - h).eval(wi, wo)) / (2 * h)
    num_p = (at(0.3 + h).pdf(wi, wo) - at(0.3 - h).pdf(wi, wo)) / (2 * h)
    np.testing.assert_allclose(df[:, k, :], num_f, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(dp[:, k], num_p, rtol=1e-5, atol=1e-9)
    j = names.index("wo.z")
    e = np.zeros(3)
    e[2] = h
    num = (b.eval(wi, wo + e) - b.eval(wi, wo - e)) / (2 * h)
    np.testing.assert_allclose(df[:, j, :], num, rtol=1e-5, atol=1e-9)


def test_aggregate_names_its_childrens_parameters_like_fit():
    b = bbm.parse("Aggregate(Lambertian(albedo = [0.2, 0.3, 0.4]), GGX())")
    _, df, names = b.eval_grad(directions(3, 3), directions(3, 4))
    assert "Lambertian.albedo[g]" in names and "GGX.roughness" in names
    g = names.index("Lambertian.albedo[g]")
    # d eval / d albedo[g] is 1/π in the green channel only.
    np.testing.assert_allclose(df[:, g, 1], 1 / np.pi, rtol=1e-15)
    np.testing.assert_array_equal(df[:, g, [0, 2]], 0.0)


def test_models_without_derivatives_and_bad_shapes_raise_value_errors(tmp_path):
    # Measured data has no parameters to differentiate: a constant MERL table.
    merl = tmp_path / "flat.binary"
    with open(merl, "wb") as f:
        np.array([90, 90, 180], dtype=np.int32).tofile(f)
        np.full(3 * 90 * 90 * 180, 0.5).tofile(f)
    with pytest.raises(ValueError, match="has no derivatives"):
        bbm.parse(f'Merl("{merl}")').eval_grad([0, 0, 1], [0, 0, 1])

    with pytest.raises(ValueError, match="no derivatives"):
        bbm.Aggregate(ConstantBsdf(), bbm.parse("GGX()")).pdf_grad([0, 0, 1], [0, 0, 1])
    with pytest.raises(ValueError):
        bbm.parse("GGX()").eval_grad(np.zeros((2, 3)), np.zeros((3, 3)))
