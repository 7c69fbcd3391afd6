"""bbm inside JAX's and PyTorch's autodiff: bbm.jax (jax.custom_vjp) and bbm.torch
(torch.autograd.Function) give the exact derivatives of bbm's models to the framework, checked
by the frameworks' own gradient checkers in float64, an optimisation that recovers a known
roughness, and clear errors. CI sets BBM_REQUIRE_JAX=1, so a missing JAX fails instead of
skipping; PyTorch is optional (BBM_REQUIRE_TORCH=1 makes it required)."""

import os

import numpy as np
import pytest

import bbm
from conftest import ConstantBsdf

MODEL = "Aggregate(Lambertian(albedo = [0.2, 0.3, 0.4]), GGX(roughness = 0.3, eta = 1.5))"


def framework(name):
    if os.environ.get(f"BBM_REQUIRE_{name.upper()}") == "1":
        return __import__(name)
    return pytest.importorskip(name)


def directions(n, seed):
    rng = np.random.default_rng(seed)
    theta, phi = rng.uniform(0.2, 1.2, n), rng.uniform(0.0, 2 * np.pi, n)
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)


@pytest.fixture
def jax():
    jax = framework("jax")
    jax.config.update("jax_enable_x64", True)
    return jax


def test_jax_gradients_pass_check_grads_for_parameters_and_directions(jax):
    import bbm.jax as bj
    from jax.test_util import check_grads
    m = bj.Model(MODEL)
    assert m.names[:3] == ["Lambertian.albedo[r]", "Lambertian.albedo[g]", "Lambertian.albedo[b]"]
    assert "GGX.roughness" in m.names and m.params.dtype == np.float64
    wi, wo = directions(8, 1), directions(8, 2)
    np.testing.assert_array_equal(m.eval(m.params, wi, wo), bbm.parse(MODEL).eval(wi, wo))
    check_grads(m.eval, (m.params, wi, wo), order=1, modes=["rev"], eps=1e-6, rtol=1e-5)
    check_grads(m.pdf, (m.params, wi, wo), order=1, modes=["rev"], eps=1e-6, rtol=1e-5)


def test_jax_grad_of_a_loss_is_the_chain_rule_over_eval_grad(jax):
    import jax.numpy as jnp
    import bbm.jax as bj
    m = bj.Model("GGX(roughness = 0.4)")
    wi, wo = directions(32, 3), directions(32, 4)
    target = bbm.parse("GGX(roughness = 0.3)").eval(wi, wo)
    loss = lambda x: jnp.sum((m.eval(x, wi, wo) - target) ** 2)
    g = np.asarray(jax.jit(jax.grad(loss))(m.params))
    f, df, names = bbm.parse("GGX(roughness = 0.4)").eval_grad(wi, wo)
    want = np.einsum("nc,npc->p", 2 * (f - target), df[:, :len(m.names)])
    np.testing.assert_allclose(g, want, rtol=1e-13)


def test_jax_adam_recovers_a_roughness(jax):
    import jax.numpy as jnp
    import bbm.jax as bj
    m = bj.Model("GGX(roughness = 0.6)")
    k = m.names.index("GGX.roughness")
    wi, wo = directions(256, 5), directions(256, 6)
    target = bbm.parse("GGX(roughness = 0.3)").eval(wi, wo)
    loss = lambda x: jnp.mean((jnp.log1p(m.eval(x, wi, wo)) - jnp.log1p(target)) ** 2)
    grad = jax.jit(jax.grad(loss))
    x, mom, vel = m.params, jnp.zeros_like(m.params), jnp.zeros_like(m.params)
    mask = jnp.zeros_like(x).at[k].set(1.0)  # move the roughness only
    for t in range(1, 301):
        g = grad(x) * mask
        mom, vel = 0.9 * mom + 0.1 * g, 0.999 * vel + 0.001 * g * g
        step = 0.01 * (mom / (1 - 0.9 ** t)) / (jnp.sqrt(vel / (1 - 0.999 ** t)) + 1e-12)
        x = x - step
    assert abs(float(x[k]) - 0.3) < 0.005, float(x[k])


def test_jax_errors_are_clear(jax):
    import bbm.jax as bj

    with pytest.raises((TypeError, ValueError)):
        bj.Model(ConstantBsdf())
    m = bj.Model("GGX()")
    with pytest.raises(Exception, match="outside its bounds"):
        m.eval(m.params.at[0].set(-1.0), directions(2, 1), directions(2, 2)).block_until_ready()
    with pytest.raises(Exception, match="shape"):
        m.eval(m.params, directions(2, 1), directions(3, 2)).block_until_ready()
    jax.config.update("jax_enable_x64", False)
    try:
        with pytest.raises(RuntimeError, match="float64"):
            bj.Model("GGX()")
    finally:
        jax.config.update("jax_enable_x64", True)


def test_parameter_vectors_round_trip_and_are_validated():
    b = bbm.parse(MODEL)
    names, x = b.parameter_vector()
    _, _, grad_names = b.eval_grad(directions(1, 1), directions(1, 2))
    assert names == grad_names[:len(names)]
    x2 = x.copy()
    x2[names.index("GGX.roughness")] = 0.5
    c = b.with_parameter_vector(x2)
    assert "roughness = 0.5" in str(c)
    np.testing.assert_array_equal(c.parameter_vector()[1], x2)
    with pytest.raises(ValueError, match="numbers where the model has"):
        b.with_parameter_vector(x[:-1])
    x2[0] = np.nan
    with pytest.raises(ValueError, match="outside its bounds"):
        b.with_parameter_vector(x2)


def test_torch_gradcheck_in_float64():
    torch = framework("torch")
    import bbm.torch as bt
    m = bt.Model(MODEL)
    wi = torch.tensor(directions(6, 1), requires_grad=True)
    wo = torch.tensor(directions(6, 2), requires_grad=True)
    x = m.params.clone().requires_grad_()
    assert torch.autograd.gradcheck(m.eval, (x, wi, wo), eps=1e-6, atol=1e-8, rtol=1e-5)
    assert torch.autograd.gradcheck(m.pdf, (x, wi, wo), eps=1e-6, atol=1e-8, rtol=1e-5)
