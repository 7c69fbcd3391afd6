"""bbm models as differentiable JAX functions (``jax.custom_vjp``), with the exact derivatives
of bbm's forward-mode autodiff::

    import jax, jax.numpy as jnp, bbm.jax
    jax.config.update("jax_enable_x64", True)     # bbm computes in float64
    m = bbm.jax.Model("Aggregate(Lambertian(), GGX(roughness = 0.3))")
    m.names                                       # ['Lambertian.albedo[r]', ..., 'GGX.eta']
    loss = lambda x: jnp.sum((m.eval(x, wi, wo) - target) ** 2)
    g = jax.grad(loss)(m.params)                  # d loss / d parameters

``eval(x, wi, wo)`` is (N, 3) and ``pdf(x, wi, wo)`` is (N,), for a parameter vector ``x``
(the numbers `bbm fit` moves, named by ``names``) and (N, 3) direction arrays; gradients flow
to ``x``, ``wi`` and ``wo``. The values are computed on the host (``jax.pure_callback``), so
these functions run under ``jit`` and ``vmap`` of the surrounding code but not on an
accelerator. Parameters must stay within their bounds (a ValueError otherwise).
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from ._autodiff import Host, Kind

__all__ = ["Model"]


def _function(host: Host, kind: Kind) -> Callable[..., jax.Array]:
    p = host.size

    def shapes(wi: jax.Array) -> tuple[jax.ShapeDtypeStruct, jax.ShapeDtypeStruct]:
        n = wi.shape[0]
        value = (n, 3) if kind == "eval" else (n,)
        deriv = (n, p + 6, 3) if kind == "eval" else (n, p + 6)
        return (jax.ShapeDtypeStruct(value, jnp.float64),
                jax.ShapeDtypeStruct(deriv, jnp.float64))

    def values(x, wi, wo):
        return jax.pure_callback(lambda *a: host.values(kind, *a), shapes(wi)[0], x, wi, wo)

    @jax.custom_vjp
    def f(x, wi, wo):
        return values(x, wi, wo)

    def forward(x, wi, wo):
        v, d = jax.pure_callback(lambda *a: host.derivatives(kind, *a), shapes(wi), x, wi, wo)
        return v, d

    def backward(d, g):
        # g: the cotangent of the values; d: their derivatives per input.
        if kind == "pdf":
            g, d = g[:, None], d[..., None]
        gx = jnp.einsum("nc,npc->p", g, d[:, :p])
        gwi = jnp.einsum("nc,nkc->nk", g, d[:, p:p + 3])
        gwo = jnp.einsum("nc,nkc->nk", g, d[:, p + 3:])
        return gx, gwi, gwo

    f.defvjp(forward, backward)
    return f


class Model:
    """A bbm model (string, ``bbm.Bsdf``) as JAX functions of its parameter vector."""

    def __init__(self, bsdf: object, component: str = "all", unit: str = "radiance") -> None:
        if not jax.config.jax_enable_x64:
            raise RuntimeError(
                "bbm.jax computes in float64: call jax.config.update('jax_enable_x64', True) first")
        self._host = Host(bsdf, component, unit)
        #: The parameter names, in the order of the vector.
        self.names: list[str] = self._host.names
        #: The model's own parameter vector (a start for an optimisation).
        self.params: jax.Array = jnp.asarray(self._host.start)
        #: eval(x, wi, wo) -> (N, 3)
        self.eval: Callable[..., jax.Array] = _function(self._host, "eval")
        #: pdf(x, wi, wo) -> (N,)
        self.pdf: Callable[..., jax.Array] = _function(self._host, "pdf")

    def bsdf(self, x: jax.Array | np.ndarray):
        """The ``bbm.Bsdf`` at parameter vector ``x``."""
        return self._host.at(np.asarray(x))
