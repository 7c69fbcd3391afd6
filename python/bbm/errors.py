"""bbm's exceptions and warnings.

``BsdfError`` is the base of bbm's own errors. ``BsdfSyntaxError`` (also a ``ValueError``) is
raised for a BSDF description that does not import; its message is the CLI's rustc-style text
with a caret under the culprit, and its attributes give the parts. Invalid arguments raise
``ValueError`` / ``TypeError``, unreadable files ``OSError`` (e.g. ``FileNotFoundError``).
"""

from __future__ import annotations


class BsdfError(Exception):
    """An error reported by bbm."""


class BsdfSyntaxError(BsdfError, ValueError):
    """A BSDF description (string, JSON or file) that does not import.

    ``str(e)`` is the same text the ``bbm`` CLI prints, e.g.::

        error: unknown parameter `roughnes` for model `GGX`
         --> 1:5
          |
        1 | GGX(roughnes = 0.2)
          |     ^^^^^^^^
          = help: did you mean `roughness`?
    """

    def __init__(
        self,
        text: str,
        *,
        message: str = "",
        source: str = "",
        origin: str | None = None,
        line: int | None = None,
        column: int | None = None,
        help: list[str] | None = None,
    ) -> None:
        super().__init__(text)
        self.message = message or text
        self.source = source
        self.origin = origin
        self.line = line
        self.column = column
        self.help = list(help or [])


class BsdfWarning(UserWarning):
    """A remark of the importer, e.g. a parameter value outside its bounds (used as given)."""


class BsdfValueWarning(BsdfWarning):
    """A render or plot whose BSDF gave negative or non-finite values: the message counts
    them and names the first offending directions (``strict=True`` makes it a ValueError)."""
