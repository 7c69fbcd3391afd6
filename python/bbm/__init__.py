"""bbm: analytic BSDF models, numpy-vectorised, with bbm's checks, plots and renders.

A thin binding of the bbm Rust library (the one implementation of every model and tool)::

    import numpy as np, bbm
    b = bbm.parse("GGX(roughness = 0.2)")
    f = b.eval(wi, wo)                  # (N, 3) for (N, 3) float64 directions
    wi, pdf, lobe = b.sample(wo, u)     # u of shape (N, 2)
    bbm.check(b, "sample").passed

Any Python object with vectorised ``eval``, ``sample`` and ``pdf`` in bbm's conventions
(see ``bbm._protocol``) can be passed wherever a BSDF is expected. ``import bbm.mitsuba``
registers the Mitsuba 3 plugin ``"bbm"``.
"""

from __future__ import annotations

from typing import Any, Union

from . import _bbm
from ._bbm import (ALL, CHECKS, DIFFUSE, NONE, PARAM_KINDS, SPECULAR, Aggregate, Bsdf, as_bsdf,
                   get_num_threads, parse, plot, render_sphere, set_num_threads)
from ._types import CheckResult, CheckSuite, Criterion, ModelInfo, Param
from .errors import BsdfError, BsdfSyntaxError, BsdfValueWarning, BsdfWarning

__all__ = [
    "Aggregate", "Bsdf", "BsdfError", "BsdfSyntaxError", "BsdfValueWarning", "BsdfWarning",
    "CheckResult",
    "CheckSuite", "Criterion", "ModelInfo", "Param", "as_bsdf", "check", "get_num_threads",
    "models", "parse", "plot", "render_sphere", "set_num_threads", "CHECKS", "NONE", "DIFFUSE",
    "SPECULAR", "ALL", "PARAM_KINDS", "WORK_UNIT", "DERIVED_REFLECTANCE_STRATA",
]

# From the library: CHECKS (the checks of ``bbm check``, in BBM's order; ``"all"`` runs them
# all), the lobe codes NONE, DIFFUSE, SPECULAR, ALL of ``Bsdf.sample``'s third result, and
# PARAM_KINDS (the values of ``Param.kind``).

#: Queries per work unit (one call of a Python-defined model's method).
WORK_UNIT: int = _bbm.WORK_UNIT
#: Strata per axis of the reflectance derived for a Python model without ``reflectance``.
DERIVED_REFLECTANCE_STRATA: int = _bbm.DERIVED_REFLECTANCE_STRATA


def models() -> list[ModelInfo]:
    """Every registered model (name, description, citation, parameter table), by name."""
    return [ModelInfo._from(d) for d in _bbm.models()]


def check(bsdf: Any, test: str, **options: Any) -> Union[CheckResult, CheckSuite]:
    """Run one of bbm's checks (``bbm check TEST``) on a BSDF or a Python-defined model.

    ``test`` is one of ``CHECKS`` or ``"all"``. Options are the CLI's, with Python names:
    ``samples``, ``theta``, ``phi``, ``trials``, ``pdf_samples``, ``max_error``,
    ``importance_sampling``, ``check_below_horizon``, ``sample_sphere``,
    ``include_zero_pdf_samples``, ``significance`` (0.01), ``seed`` (1, as the CLI),
    ``plot`` (a file for the sample check's histograms) and ``reciprocal`` (override the
    model's declared reciprocity). A test ignores the options it does not use.

    Returns a ``CheckResult`` (``.passed``, ``.criteria``, ``.figures``, ``.json()``: the same
    data as ``--json``), or a ``CheckSuite`` for ``"all"``.
    """
    from ._types import _check_result

    return _check_result(_bbm.check(bsdf, test, **options))
