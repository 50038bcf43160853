"""Numbers written as text: ASCII decimal numerals only.

Python's ``float()`` and ``int()`` (and ``\\d`` in a regular expression) accept every
Unicode decimal digit, so ``float("١")`` is 1.0 and ``int("１２")`` is 12; they also take
``"1_000"`` and ``"nan"``. The URDF and CSV specifications, like every other tool that
reads these files, mean ASCII numerals: a number in a URDF, a run file, a robot file or a
command-line option is read by :func:`ascii_float` / :func:`ascii_int`, which accept
exactly the text :data:`NUMBER_RE` / :data:`INTEGER_RE` match.

>>> ascii_float(" -1.5e3 ")
-1500.0
>>> ascii_float("\\u0661")
Traceback (most recent call last):
...
ValueError: '١' is not a number (ASCII digits, an optional sign, point and exponent)
>>> ascii_int("12"), is_number("1_000")
(12, False)
"""
from __future__ import annotations

import re

__all__ = ["NUMBER_RE", "INTEGER_RE", "is_number", "ascii_float", "ascii_int"]

#: a decimal number: optional sign, ASCII digits with an optional point, optional exponent
NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
#: a decimal integer: optional sign, ASCII digits
INTEGER_RE = re.compile(r"[+-]?[0-9]+", re.ASCII)


def is_number(text: str) -> bool:
    """True if *text* is a decimal number in ASCII (:data:`NUMBER_RE`, nothing around it)."""
    return isinstance(text, str) and NUMBER_RE.fullmatch(text) is not None


def ascii_float(text: str) -> float:
    """*text* (surrounding whitespace allowed) as a float; :class:`ValueError` unless it is
    an ASCII decimal number. The result may still be infinite (``1e999``): check it."""
    word = text.strip() if isinstance(text, str) else text
    if not is_number(word):
        raise ValueError(f"{_short(word)!r} is not a number (ASCII digits, an optional sign, point and exponent)")
    return float(word)


def ascii_int(text: str) -> int:
    """*text* (surrounding whitespace allowed) as an int; :class:`ValueError` unless it is an
    ASCII decimal integer of at most 40 digits."""
    word = text.strip() if isinstance(text, str) else text
    if not (isinstance(word, str) and INTEGER_RE.fullmatch(word) and len(word) <= 41):
        raise ValueError(f"{_short(word)!r} is not an integer (ASCII digits, an optional sign)")
    return int(word, 10)


def _short(text) -> str:
    text = str(text)
    return text if len(text) <= 40 else text[:37] + "..."
