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
    """One judged (``pass``/``fail``/``inconclusive``) or reported (``info``) criterion of a
    check. Its line and verdict are the library's (as ``bbm check`` prints them)."""

    name: str
    status: str
    rule: str
    measured: str
    value: Optional[float] = None
    _line: str = field(repr=False, compare=False, default="")
    _passed: bool = field(repr=False, compare=False, default=False)

    @staticmethod
    def _from(d: dict, verdict: dict) -> "Criterion":
        return Criterion(**d, _line=verdict["line"], _passed=verdict["passed"])

    @property
    def passed(self) -> bool:
        """Passed or only reported (an inconclusive criterion has not passed)."""
        return self._passed

    def line(self) -> str:
        """The CLI's line: ``STATUS name: rule; measured value``."""
        return self._line


@dataclass(frozen=True)
class CheckResult:
    """The result of one check: the same data as ``bbm check TEST BSDF --json``, with the
    CLI's text and verdict."""

    check: str
    bsdf: str
    passed: bool
    criteria: tuple[Criterion, ...]
    lines: tuple[str, ...]
    summary: str
    figures: Any
    raw: dict = field(repr=False, compare=False, default_factory=dict)
    #: ``"pass"``, ``"fail"`` or ``"inconclusive"`` (the CLI's exit codes 0, 1, 3).
    outcome: str = "pass"
    _text: str = field(repr=False, compare=False, default="")

    @staticmethod
    def _from(env: dict) -> "CheckResult":
        d = env["json"]
        return CheckResult(
            check=d["check"],
            bsdf=d["bsdf"],
            passed=bool(d["passed"]),
            criteria=tuple(Criterion._from(c, v) for c, v in zip(d["criteria"], env["criteria"])),
            lines=tuple(d["lines"]),
            summary=d["summary"],
            figures=d["figures"],
            raw=d,
            outcome=d["outcome"],
            _text=env["text"],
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
        """The CLI's text (after its ``Using BSDF`` line): figures, one line per criterion,
        the verdict."""
        return self._text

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
    #: ``"pass"``, ``"fail"`` or ``"inconclusive"``.
    outcome: str = "pass"
    _text: str = field(repr=False, compare=False, default="")

    @staticmethod
    def _from(env: dict) -> "CheckSuite":
        d = env["json"]
        return CheckSuite(d["bsdf"], bool(d["passed"]),
                          tuple(CheckResult._from(c) for c in env["checks"]), d,
                          d["outcome"], env["text"])

    def __getitem__(self, key: Union[str, int]) -> CheckResult:
        """The check of that name (``suite["pdf"]``, any case), or the ``key``-th in BBM's
        order (``suite[0]``)."""
        if isinstance(key, int) and not isinstance(key, bool):
            return self.checks[key]
        if not isinstance(key, str):
            raise TypeError(f"a CheckSuite is indexed by a check's name or position, "
                            f"not {type(key).__name__}")
        for c in self.checks:
            if c.check.lower() == key.lower():
                return c
        raise KeyError(f"{key!r}: the suite has " + ", ".join(c.check for c in self.checks))

    def __iter__(self):
        """The checks' results, in BBM's order."""
        return iter(self.checks)

    def __len__(self) -> int:
        return len(self.checks)

    @property
    def text(self) -> str:
        """The CLI's text of ``check all`` (after its ``Using BSDF`` line): every check's
        text under its name, then the summary table."""
        return self._text

    def json(self) -> dict:
        return self.raw

    def __str__(self) -> str:
        return self.text


def _check_result(text: str) -> Union[CheckResult, CheckSuite]:
    env = json.loads(text)
    return CheckSuite._from(env) if "checks" in env else CheckResult._from(env)
