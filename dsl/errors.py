"""The one exception type of the policy language."""
from __future__ import annotations

from typing import cast


class DslError(Exception):
    """A malformed, ill-typed or unknown-name program.

    `str(err)` is the full message (with the source line and a caret where a
    position is known); `err.one_line()` is the same without the excerpt, for a
    command line's stderr.
    """

    def __init__(self, message: str, *, source: str | None = None,
                 line: int | None = None, col: int | None = None,
                 origin: str = "program"):
        self.message = message
        self.source = source
        self.line = line
        self.col = col
        self.origin = origin
        super().__init__(self._full())

    def _where(self) -> str:
        if self.line is None:
            return self.origin
        return f"{self.origin}:{self.line}:{self.col}"

    def one_line(self) -> str:
        return f"{self._where()}: {self.message}"

    def _full(self) -> str:
        text = self.one_line()
        if self.source is not None and self.line is not None:
            lines = self.source.splitlines() or [""]
            if 1 <= self.line <= len(lines):
                src = lines[self.line - 1]
                col = cast(int, self.col)        # callers that give a line give its column too
                text += f"\n  {src}\n  {' ' * (col - 1)}^"
        return text


def not_utf8(exc: UnicodeDecodeError, skipped: int = 0) -> str:
    """Text that is not UTF-8, in one line (`skipped`: bytes before the
    decoded part, so that the offset is the file's)."""
    return f"not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start + skipped})"
