"""bbm models as differentiable PyTorch functions (``torch.autograd.Function``), with the exact
derivatives of bbm's forward-mode autodiff::

    import torch, bbm.torch
    m = bbm.torch.Model("GGX(roughness = 0.3)")
    x = m.params.clone().requires_grad_()        # float64, names in m.names
    loss = ((m.eval(x, wi, wo) - target) ** 2).sum()
    loss.backward()                               # x.grad: d loss / d parameters

``eval(x, wi, wo)`` is (N, 3) and ``pdf(x, wi, wo)`` is (N,), for float64 tensors: a parameter
vector ``x`` and (N, 3) directions; gradients flow to all three. Values are computed on the
CPU by bbm; tensors on another device are moved for the call and the results moved back.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from ._autodiff import Host, Kind

__all__ = ["Model"]


def _numpy(t: torch.Tensor) -> np.ndarray:
    return t.detach().to("cpu", torch.float64).numpy()


class _Apply(torch.autograd.Function):
    @staticmethod
    def forward(ctx: Any, host: Host, kind: Kind, x: torch.Tensor, wi: torch.Tensor,
                wo: torch.Tensor) -> torch.Tensor:
        a = (_numpy(x), _numpy(wi), _numpy(wo))
        if any(ctx.needs_input_grad[2:]):
            v, d = host.derivatives(kind, *a)
            ctx.save_for_backward(torch.from_numpy(d).to(x.device))
        else:
            v = host.values(kind, *a)
        ctx.p, ctx.kind = host.size, kind
        return torch.from_numpy(np.ascontiguousarray(v)).to(x.device)

    @staticmethod
    def backward(ctx: Any, g: torch.Tensor):
        (d,) = ctx.saved_tensors
        p = ctx.p
        if ctx.kind == "pdf":
            g, d = g[:, None], d[..., None]
        gx = torch.einsum("nc,npc->p", g, d[:, :p])
        gwi = torch.einsum("nc,nkc->nk", g, d[:, p:p + 3])
        gwo = torch.einsum("nc,nkc->nk", g, d[:, p + 3:])
        return None, None, gx, gwi, gwo


class Model:
    """A bbm model (string, ``bbm.Bsdf``) as PyTorch functions of its parameter vector."""

    def __init__(self, bsdf: object, component: str = "all", unit: str = "radiance") -> None:
        self._host = Host(bsdf, component, unit)
        #: The parameter names, in the order of the vector.
        self.names: list[str] = self._host.names
        #: The model's own parameter vector (float64; a start for an optimisation).
        self.params: torch.Tensor = torch.from_numpy(self._host.start.copy())

    def eval(self, x: torch.Tensor, wi: torch.Tensor, wo: torch.Tensor) -> torch.Tensor:
        """(N, 3): eval at parameter vector x, differentiable in x, wi and wo."""
        return _Apply.apply(self._host, "eval", x, wi, wo)

    def pdf(self, x: torch.Tensor, wi: torch.Tensor, wo: torch.Tensor) -> torch.Tensor:
        """(N,): the pdf, differentiable in x, wi and wo."""
        return _Apply.apply(self._host, "pdf", x, wi, wo)

    def bsdf(self, x: torch.Tensor):
        """The ``bbm.Bsdf`` at parameter vector ``x``."""
        return self._host.at(_numpy(x))
