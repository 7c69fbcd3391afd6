"""Plain data classes returned by bbm: model and parameter descriptions, check results."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Optional, Union

Value = Union[float, tuple, str, None]


@dataclass(frozen=True)
class Param:
    """One entry of a model's parameter table (and its value, for ``Bsdf.params``)."""

    name: str
    kind: str
    value: Value
    default: Value
    lower: Value
    upper: Value
    flags: tuple[str, ...]
    typical: Optional[tuple[float, float]]
    description: str


@dataclass(frozen=True)
class ModelInfo:
    """A registered model, as ``bbm list NAME`` describes it."""

    name: str
    description: str
    citation: str
    params: tuple[Param, ...]
    takes_models: bool
    reciprocal: bool
    importance_samples_eval: bool
    anisotropic: bool
    transmission: bool = False

    @staticmethod
    def _from(d: dict) -> "ModelInfo":
        d = dict(d)
        d["params"] = tuple(Param(**p) for p in d["params"])
        return ModelInfo(**d)


@dataclass(frozen=True)
class Criterion:
    """One judged (``pass``/``fail``) or reported (``info``) criterion of a check."""

    name: str
    status: str
    rule: str
    measured: str
    value: Optional[float] = None

    @property
    def passed(self) -> bool:
        return self.status != "fail"

    def line(self) -> str:
        return f"{self.status.upper()} {self.name}: {self.rule}; measured {self.measured}"


@dataclass(frozen=True)
class CheckResult:
    """The result of one check: the same data as ``bbm check TEST BSDF --json``."""

    check: str
    bsdf: str
    passed: bool
    criteria: tuple[Criterion, ...]
    lines: tuple[str, ...]
    summary: str
    figures: Any
    raw: dict = field(repr=False, compare=False, default_factory=dict)

    @staticmethod
    def _from(d: dict) -> "CheckResult":
        return CheckResult(
            check=d["check"],
            bsdf=d["bsdf"],
            passed=bool(d["passed"]),
            criteria=tuple(Criterion(**c) for c in d["criteria"]),
            lines=tuple(d["lines"]),
            summary=d["summary"],
            figures=d["figures"],
            raw=d,
        )

    def criterion(self, name: str) -> Criterion:
        """The criterion of that name (KeyError if the check has none)."""
        for c in self.criteria:
            if c.name == name:
                return c
        raise KeyError(f"{self.check} has no criterion {name!r}; it has "
                       + ", ".join(c.name for c in self.criteria))

    @property
    def failures(self) -> tuple[Criterion, ...]:
        return tuple(c for c in self.criteria if c.status == "fail")

    @property
    def text(self) -> str:
        """The CLI's text: figures, one line per criterion, the verdict."""
        out = [*self.lines, *(c.line() for c in self.criteria)]
        out.append(f"{'PASS' if self.passed else 'FAIL'} {self.check}")
        return "\n".join(out) + "\n"

    def json(self) -> dict:
        """The ``--json`` object."""
        return self.raw

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True)
class CheckSuite:
    """``bbm.check(b, "all")``: every check on one model (``bbm check all --json``)."""

    bsdf: str
    passed: bool
    checks: tuple[CheckResult, ...]
    raw: dict = field(repr=False, compare=False, default_factory=dict)

    @staticmethod
    def _from(d: dict) -> "CheckSuite":
        return CheckSuite(d["bsdf"], bool(d["passed"]),
                          tuple(CheckResult._from(c) for c in d["checks"]), d)

    def __getitem__(self, name: str) -> CheckResult:
        for c in self.checks:
            if c.check.lower() == name.lower():
                return c
        raise KeyError(name)

    def json(self) -> dict:
        return self.raw

    def __str__(self) -> str:
        return "".join(f"== {c.check} ==\n{c.text}" for c in self.checks)


def _check_result(text: str) -> Union[CheckResult, CheckSuite]:
    d = json.loads(text)
    return CheckSuite._from(d) if "checks" in d else CheckResult._from(d)
