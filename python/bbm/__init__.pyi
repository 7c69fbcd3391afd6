from os import PathLike
from typing import Any, Literal, Protocol, Union, overload

import numpy as np
import numpy.typing as npt

from ._types import CheckResult as CheckResult
from ._types import CheckSuite as CheckSuite
from ._types import Criterion as Criterion
from ._types import ModelInfo as ModelInfo
from ._types import Param as Param
from .errors import BsdfError as BsdfError
from .errors import BsdfSyntaxError as BsdfSyntaxError
from .errors import BsdfValueWarning as BsdfValueWarning
from .errors import BsdfWarning as BsdfWarning

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
ComponentName = Literal["all", "diffuse", "specular"]
UnitName = Literal["radiance", "importance"]

CHECKS: tuple[str, ...]
NONE: int
DIFFUSE: int
SPECULAR: int
ALL: int
PARAM_KINDS: tuple[str, ...]
WORK_UNIT: int
DERIVED_REFLECTANCE_STRATA: int

class PythonBsdf(Protocol):
    """A Python-defined BSDF (see bbm._protocol): vectorised eval, pdf, sample."""

    def eval(self, wi: F64, wo: F64, /, *args: Any, **kwargs: Any) -> ArrayLike: ...
    def pdf(self, wi: F64, wo: F64, /, *args: Any, **kwargs: Any) -> ArrayLike: ...
    def sample(self, wo: F64, u: F64, /, *args: Any, **kwargs: Any) -> tuple[ArrayLike, ...]: ...

BsdfLike = Union["Bsdf", PythonBsdf]

class Bsdf:
    """A BSDF. Its query methods (eval, pdf, sample, reflectance, eval_grad, pdf_grad) share
    the input policy of `bbm eval` (docs/python.md, "Inputs"): every direction must be finite
    and of unit length within 1e-3 (it is used as given; a unit vector with a tiny or
    subnormal z is valid), else ValueError naming the first bad row (`wi[k]`, `wo[k]`); the
    random numbers `u` of sample must lie in [0, 1] (1 is taken as the largest float below
    1, so u = (1, 1) is a proper draw), else ValueError (NaN too)."""

    @property
    def name(self) -> str: ...
    @property
    def params(self) -> dict[str, Param]: ...
    @property
    def children(self) -> tuple[Any, ...]: ...
    @property
    def python_defined(self) -> bool: ...
    def eval(self, wi: ArrayLike, wo: ArrayLike, component: ComponentName = "all",
             unit: UnitName = "radiance") -> F64: ...
    def pdf(self, wi: ArrayLike, wo: ArrayLike, component: ComponentName = "all",
            unit: UnitName = "radiance") -> Union[F64, float]: ...
    def sample(self, wo: ArrayLike, u: ArrayLike, component: ComponentName = "all",
               unit: UnitName = "radiance"
               ) -> tuple[F64, Union[F64, float], Union[npt.NDArray[np.uint8], int]]: ...
    def reflectance(self, wo: ArrayLike, component: ComponentName = "all",
                    unit: UnitName = "radiance") -> F64: ...
    def eval_grad(self, wi: ArrayLike, wo: ArrayLike, component: ComponentName = "all",
                  unit: UnitName = "radiance") -> tuple[F64, F64, list[str]]:
        """eval and its exact derivatives: values (N, 3), derivatives (N, P, 3) and the names
        of the P inputs (the parameters `bbm fit` moves, e.g. "GGX.roughness",
        "Lambertian.albedo[r]", then "wi.x" .. "wo.z"). ValueError for a model without
        derivatives (docs/gradients.md lists them; Python-defined models have none)."""
        ...
    def pdf_grad(self, wi: ArrayLike, wo: ArrayLike, component: ComponentName = "all",
                 unit: UnitName = "radiance") -> tuple[F64, F64, list[str]]:
        """The pdf and its exact derivatives: values (N,), derivatives (N, P), input names
        as for `eval_grad`."""
        ...
    def with_params(self, **changes: Any) -> "Bsdf": ...
    def parameter_vector(self) -> tuple[list[str], F64]:
        """The numbers the derivatives are taken with respect to (the numbers `bbm fit`
        moves), with their values: the P parameter inputs of `eval_grad`/`pdf_grad`."""
        ...
    def parameter_bounds(self) -> tuple[F64, F64]:
        """(lower, upper) bounds of the numbers of `parameter_vector`."""
        ...
    def with_parameter_vector(self, values: ArrayLike) -> "Bsdf":
        """A copy with those numbers set (order of `parameter_vector`); ValueError for a
        wrong length, a non-finite number or one outside its bounds."""
        ...
    def __reduce__(self) -> Any: ...

def parse(text: str, importer: Literal["string", "json"] | None = None) -> Bsdf: ...
def Aggregate(*models: BsdfLike) -> Bsdf: ...
def as_bsdf(obj: BsdfLike) -> Bsdf: ...
def models() -> list[ModelInfo]: ...
def set_num_threads(n: int) -> None:
    """Use n threads (0: one per core); at most 512, as the CLI's --threads. ValueError for a
    negative or larger n."""
    ...
def get_num_threads() -> int: ...
def render_sphere(bsdf: BsdfLike, width: int = 512, height: int = 512,
                  light: ArrayLike | None = None, strict: bool = False) -> F64:
    """The render-sphere image. Negative or non-finite BSDF values give a BsdfValueWarning
    with their count and first directions; strict=True makes them a ValueError."""
    ...
def plot(bsdf: BsdfLike, kind: Literal["eval", "pdf", "sample"], width: int = 512,
         height: int = 256, view: ArrayLike | None = None, samples: int = 1,
         scale: float = 1.0, mask_zero: bool = False, seed: int = 1,
         strict: bool = False) -> F64:
    """The plot image; negative or non-finite BSDF values as in render_sphere."""
    ...
@overload
def check(bsdf: BsdfLike, test: Literal["all"], *, samples: int | None = ...,
          theta: int | None = ..., phi: int | None = ..., trials: int | None = ...,
          pdf_samples: int | None = ..., max_error: int | None = ...,
          importance_sampling: bool = ..., check_below_horizon: bool = ...,
          sample_sphere: bool = ..., include_zero_pdf_samples: bool = ...,
          significance: float = ..., seed: int = ..., plot: str | PathLike[str] | None = ...,
          reciprocal: bool | None = ...) -> CheckSuite: ...
@overload
def check(bsdf: BsdfLike, test: str, *, samples: int | None = ...,
          theta: int | None = ..., phi: int | None = ..., trials: int | None = ...,
          pdf_samples: int | None = ..., max_error: int | None = ...,
          importance_sampling: bool = ..., check_below_horizon: bool = ...,
          sample_sphere: bool = ..., include_zero_pdf_samples: bool = ...,
          significance: float = ..., seed: int = ..., plot: str | PathLike[str] | None = ...,
          reciprocal: bool | None = ...) -> Union[CheckResult, CheckSuite]: ...
