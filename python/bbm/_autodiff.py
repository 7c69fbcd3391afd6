"""What bbm.jax and bbm.torch share: a library model at a parameter vector, and its values
and exact derivatives (from ``Bsdf.eval_grad``/``pdf_grad``) as numpy arrays."""

from __future__ import annotations

from typing import Literal

import numpy as np

from ._bbm import Bsdf, as_bsdf, parse

Kind = Literal["eval", "pdf"]


class Host:
    """A model whose parameter vector and directions come from an autodiff framework."""

    def __init__(self, bsdf: object, component: str = "all", unit: str = "radiance") -> None:
        # A string is a BSDF description (as bbm.parse), anything else a BSDF object.
        self.bsdf: Bsdf = parse(bsdf) if isinstance(bsdf, str) else as_bsdf(bsdf)
        names, values = self.bsdf.parameter_vector()
        self.names: list[str] = list(names)
        self.start = np.asarray(values, dtype=np.float64)
        self.component, self.unit = component, unit
        # Fail here, not inside a traced function, for a model without derivatives.
        one = np.array([[0.0, 0.0, 1.0]])
        self.bsdf.eval_grad(one, one, component, unit)

    @property
    def size(self) -> int:
        return len(self.names)

    def at(self, x: np.ndarray) -> Bsdf:
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        return self.bsdf.with_parameter_vector(x)

    @staticmethod
    def pairs(wi: np.ndarray, wo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        if wi.ndim != 2 or wi.shape[1] != 3 or wo.shape != wi.shape:
            raise ValueError(f"wi and wo must both have shape (N, 3), not {wi.shape} and {wo.shape}")
        return wi, wo

    def values(self, kind: Kind, x: np.ndarray, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        b, (wi, wo) = self.at(x), self.pairs(wi, wo)
        if kind == "eval":
            return np.asarray(b.eval(wi, wo, self.component, self.unit)).reshape(len(wi), 3)
        return np.asarray(b.pdf(wi, wo, self.component, self.unit)).reshape(len(wi))

    def derivatives(self, kind: Kind, x: np.ndarray, wi: np.ndarray,
                    wo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values and derivatives with respect to (parameters..., wi.x..wo.z):
        (N, 3) and (N, P + 6, 3) for eval, (N,) and (N, P + 6) for pdf."""
        b, (wi, wo) = self.at(x), self.pairs(wi, wo)
        grad = b.eval_grad if kind == "eval" else b.pdf_grad
        v, d, _ = grad(wi, wo, self.component, self.unit)
        return np.asarray(v), np.asarray(d)
