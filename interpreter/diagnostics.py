"""Diagnostics: a problem in a program, as a value, and its human-readable form.

A :class:`Diagnostic` names the file, the 1-based line and column, and what is wrong. Its
:meth:`Diagnostic.format` gives ``FILE:LINE:COL: error: message`` followed by the source
line and a caret under the column, the form `workbench check` prints.
"""

from __future__ import annotations

from dataclasses import dataclass

SOURCE_WINDOW = 100
"""Most characters of a source line shown under a diagnostic (long lines are clipped)."""


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One problem: ``filename``, ``line`` and ``col`` (both 1-based), ``message``."""

    filename: str
    line: int
    col: int
    message: str

    def headline(self) -> str:
        """``FILE:LINE:COL: error: message`` on one line."""
        return f"{self.filename}:{self.line}:{self.col}: error: {self.message}"

    def format(self, source: str | None = None) -> str:
        """The headline, then (when ``source`` is the program text) the line and a caret."""
        head = self.headline()
        if source is None:
            return head
        text = source_line(source, self.line)
        if text is None:
            return head
        shown, caret_col = _clip(text, self.col)
        # Tabs before the column are kept so the caret lines up in a terminal.
        pad = "".join("\t" if ch == "\t" else " " for ch in shown[: caret_col - 1])
        return f"{head}\n    {shown}\n    {pad}^"


def source_line(source: str, line: int) -> str | None:
    """Line ``line`` (1-based) of ``source`` without its line ending, or None if absent."""
    if line < 1:
        return None
    start = 0
    for _ in range(line - 1):
        nl = source.find("\n", start)
        if nl < 0:
            return None
        start = nl + 1
    end = source.find("\n", start)
    text = source[start:] if end < 0 else source[start:end]
    text = text.rstrip("\r")
    # Control characters would garble the terminal; show them as '?'.
    return "".join(ch if ch == "\t" or ch.isprintable() else "?" for ch in text[:100_000])


def _clip(text: str, col: int) -> tuple[str, int]:
    """A window of at most SOURCE_WINDOW characters of ``text`` around ``col``."""
    if len(text) <= SOURCE_WINDOW:
        return text, max(1, min(col, len(text) + 1))
    start = max(0, col - 1 - SOURCE_WINDOW // 2)
    shown = text[start : start + SOURCE_WINDOW]
    prefix = "..." if start > 0 else ""
    suffix = "..." if start + SOURCE_WINDOW < len(text) else ""
    return prefix + shown + suffix, col - start + len(prefix)


def format_all(diagnostics: list[Diagnostic] | tuple[Diagnostic, ...], source: str | None) -> str:
    """Every diagnostic formatted, one after the other."""
    return "\n".join(d.format(source) for d in diagnostics)
