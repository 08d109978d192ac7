"""Argument types of the ``hitab`` command: a bad value is a usage error (exit status 2) before anything runs.

Each is an ``argparse`` ``type=``: it returns the value or raises
``ArgumentTypeError`` with what was expected and what was given, which
argparse prints as ``hitab CMD: error: argument --port: ...``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from hitab.errors import unknown_name

__all__ = ["names_of", "port", "positive_float", "positive_int"]


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def port(text: str) -> int:
    """A TCP port to serve on: 1 to 65535."""
    n = _int(text)
    if not 1 <= n <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port from 1 to 65535, got {n}")
    return n


def positive_int(text: str) -> int:
    """A whole number of at least 1 (agents, episodes, ticks)."""
    n = _int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, got {n}")
    return n



def positive_float(text: str) -> float:
    """A finite number above 0 (a speed)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"expected a number above 0, got {text}")
    return x


def names_of(what: str, known: Callable[[], list[str]]) -> Callable[[str], str]:
    """A name from a registry read only when the argument is parsed (``known()``), e.g. a scenario."""

    def check(text: str) -> str:
        names = known()
        if text not in names:
            raise argparse.ArgumentTypeError(unknown_name(what, text, names))
        return text

    check.__name__ = what  # argparse names the type in some messages
    return check
