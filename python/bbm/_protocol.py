"""The protocol of a Python-defined BSDF, and how bbm inspects an object for it.

Any object with these methods (bbm's conventions: local frame, normal +z, directions away from
the surface, transport from -wi to wo; float64 arrays) can be used wherever bbm expects a BSDF:
in ``bbm.check``, ``bbm.plot``, ``bbm.render_sphere``, ``bbm.Aggregate`` and ``bbm.as_bsdf``::

    eval(wi, wo, component="all", unit="radiance")  -> (N, 3) or (N,)  BSDF value, no cosine
    pdf(wi, wo, component="all", unit="radiance")   -> (N,)            solid-angle density of wi
    sample(wo, u, component="all", unit="radiance") -> (wi (N, 3), pdf (N,)[, component (N,)])
    reflectance(wo, component="all", unit="radiance") -> (N, 3) or (N,)   optional

``wi``, ``wo`` are (N, 3) arrays, ``u`` is (N, 2) in [0, 1]. ``component`` is "all", "diffuse"
or "specular", ``unit`` "radiance" or "importance"; a method whose signature has no
``component`` (or ``unit``) parameter is called without it (it answers every query as "all"
lobes, radiance). ``sample`` reports a failed draw as wi = (0, 0, 0); its optional third
array gives the lobe of each draw (1 diffuse, 2 specular); without it the lobe is the queried
component. Without ``reflectance``, bbm derives it from ``eval``: π times the mean of
eval(ωₖ, wo) over the centres of a fixed 32 × 32 stratification of the cosine-weighted
hemisphere (deterministic; ``bbm.DERIVED_REFLECTANCE_STRATA``).

bbm calls each method once per batch of up to ``bbm.WORK_UNIT`` queries, from several threads
(each holding the GIL during the call). An exception raised by a method stops the calls and is
re-raised by the bbm function that triggered it.
"""

from __future__ import annotations

import inspect
from typing import Any

REQUIRED = ("eval", "pdf", "sample")
OPTIONAL = ("reflectance",)


def _takes(fn: Any, name: str) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return True
    ps = sig.parameters.values()
    return name in sig.parameters or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in ps)


def describe(obj: Any) -> dict:
    """What bbm needs to know about a Python-defined BSDF (TypeError if it is not one)."""
    missing = [m for m in REQUIRED if not callable(getattr(obj, m, None))]
    if missing:
        raise TypeError(
            f"expected a bbm.Bsdf or an object with eval, sample and pdf methods; "
            f"{type(obj).__name__} has no {', '.join(missing)}"
        )
    out: dict = {"label": _label(obj)}
    for m in REQUIRED + OPTIONAL:
        fn = getattr(obj, m, None)
        out[m] = (_takes(fn, "component"), _takes(fn, "unit")) if callable(fn) else None
    return out


def _label(obj: Any) -> str:
    try:
        r = repr(obj)
    except Exception:  # a broken __repr__ must not break bbm
        r = f"<{type(obj).__name__}>"
    return r if len(r) <= 200 else r[:197] + "..."
