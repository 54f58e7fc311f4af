"""Numbers and counts as a reader expects them: no negative zero, no "1 actions"."""

from __future__ import annotations


def number(x: float, digits: int = 3) -> str:
    """``x`` with ``digits`` decimals; a value that rounds to zero is ``0.000``, never ``-0.000``."""
    text = f"{x:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def plural(n: int, word: str) -> str:
    """``1 action``, ``2 actions``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"
