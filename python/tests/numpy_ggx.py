"""A GGX written in plain numpy, in bbm's conventions: the model a researcher prototypes.

Walter et al. 2007 GGX reflection, uncorrelated Smith masking, Cook–Torrance's dielectric
Fresnel, Heitz 2018 visible-normal sampling: the same BSDF as bbm's ``GGX`` (the tests compare
them). Variants plant the defects bbm's checks must catch.
"""

from __future__ import annotations

import numpy as np


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _normalize(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def fresnel_cook(eta, c):
    """Unpolarised dielectric Fresnel reflectance (Cook & Torrance 1982)."""
    c = np.abs(c)
    g = np.sqrt(np.maximum(eta * eta + c * c - 1.0, 0.0))
    a = (g - c) / (g + c)
    b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
    return 0.5 * a * a * (1.0 + b * b)


class NumpyGGX:
    """GGX(albedo, roughness, eta) with vectorised eval / pdf / sample.

    ``defect`` plants one error: "pdf_scale" (pdf and the sampled pdf times 1.02),
    "sampling_roughness" (draws with 1.5 × roughness, reports the pdf of the true one),
    "non_reciprocal" (eval times (1 + 0.2 (wo.z - wi.z)), not symmetric in wi and wo).
    """

    def __init__(self, albedo=1.0, roughness=0.3, eta=1.5, defect=None, reflectance=False):
        self.albedo = np.broadcast_to(np.asarray(albedo, dtype=float), (3,)).copy()
        self.alpha = float(roughness)
        self.eta = float(eta)
        self.defect = defect
        self.calls = {"eval": 0, "pdf": 0, "sample": 0, "reflectance": 0}
        if reflectance:
            self.reflectance = self._reflectance

    def __repr__(self):
        d = f", defect={self.defect!r}" if self.defect else ""
        return f"NumpyGGX(roughness={self.alpha}, eta={self.eta}{d})"

    # -- microfacet pieces ----------------------------------------------------------------
    def D(self, h):
        a2 = self.alpha**2
        z2 = h[:, 2] ** 2
        d = z2 * (a2 - 1.0) + 1.0
        return np.where(h[:, 2] > 0, a2 / (np.pi * d * d), 0.0)

    def G1(self, v, h, alpha=None):
        a = self.alpha if alpha is None else alpha
        z2 = v[:, 2] ** 2
        tan2 = np.maximum(1.0 - z2, 0.0) / np.maximum(z2, 1e-300)
        g = 2.0 / (1.0 + np.sqrt(1.0 + a * a * tan2))
        return np.where(_dot(v, h) * v[:, 2] > 0, g, 0.0)

    def _half(self, wi, wo):
        h = wi + wo
        n = np.linalg.norm(h, axis=1, keepdims=True)
        return np.divide(h, n, out=np.zeros_like(h), where=n > 0)

    # -- the protocol -------------------------------------------------------------------------
    def eval(self, wi, wo, component="all", unit="radiance"):
        self.calls["eval"] += 1
        if component == "diffuse":
            return np.zeros((len(wi), 3))
        h = self._half(wi, wo)
        up = (wi[:, 2] > 0) & (wo[:, 2] > 0)
        f = self.D(h) * self.G1(wi, h) * self.G1(wo, h) * fresnel_cook(self.eta, _dot(wi, h))
        f = np.where(up, f / np.where(up, 4.0 * wi[:, 2] * wo[:, 2], 1.0), 0.0)
        if self.defect == "non_reciprocal":
            f = f * (1.0 + 0.2 * (wo[:, 2] - wi[:, 2]))
        return f[:, None] * self.albedo

    def pdf(self, wi, wo, component="all", unit="radiance"):
        self.calls["pdf"] += 1
        if component == "diffuse":
            return np.zeros(len(wi))
        h = self._half(wi, wo)
        up = (wi[:, 2] > 0) & (wo[:, 2] > 0)
        p = self.D(h) * self.G1(wo, h) / np.where(up, 4.0 * wo[:, 2], 1.0)
        p = np.where(up, p, 0.0)
        return p * 1.02 if self.defect == "pdf_scale" else p

    def sample(self, wo, u, component="all", unit="radiance"):
        self.calls["sample"] += 1
        n = len(wo)
        a = self.alpha * (1.5 if self.defect == "sampling_roughness" else 1.0)
        # Heitz 2018: sample the visible normals of the stretched configuration.
        vh = _normalize(np.stack([a * wo[:, 0], a * wo[:, 1], wo[:, 2]], axis=1))
        lensq = vh[:, 0] ** 2 + vh[:, 1] ** 2
        inv = np.where(lensq > 0, 1.0 / np.sqrt(np.where(lensq > 0, lensq, 1.0)), 0.0)
        t1v = np.where((lensq > 0)[:, None],
                       np.stack([-vh[:, 1] * inv, vh[:, 0] * inv, np.zeros(n)], axis=1),
                       np.array([1.0, 0.0, 0.0]))
        t2v = np.cross(vh, t1v)
        r = np.sqrt(u[:, 0])
        phi = 2.0 * np.pi * u[:, 1]
        t1 = r * np.cos(phi)
        t2 = r * np.sin(phi)
        s = 0.5 * (1.0 + vh[:, 2])
        t2 = (1.0 - s) * np.sqrt(np.maximum(1.0 - t1 * t1, 0.0)) + s * t2
        nh = (t1[:, None] * t1v + t2[:, None] * t2v
              + np.sqrt(np.maximum(1.0 - t1 * t1 - t2 * t2, 0.0))[:, None] * vh)
        m = _normalize(np.stack([a * nh[:, 0], a * nh[:, 1], np.maximum(nh[:, 2], 0.0)], axis=1))
        wi = 2.0 * _dot(wo, m)[:, None] * m - wo
        ok = (wo[:, 2] > 0) & (component != "diffuse")
        wi = np.where(ok[:, None], wi, 0.0)
        pdf = np.where(ok, self.pdf(wi, wo, component), 0.0)
        self.calls["pdf"] -= 1  # count only the calls bbm makes
        return wi, pdf, np.where(ok, 2, 0)

    def _reflectance(self, wo, component="all", unit="radiance"):
        self.calls["reflectance"] += 1
        return self.albedo * fresnel_cook(self.eta, wo[:, 2])[:, None]
