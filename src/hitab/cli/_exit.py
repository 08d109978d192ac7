"""How a run of the ``hitab`` command ends: 0 when it worked, one line on stderr and 1 when it failed.

Shared by ``hitab`` itself and by ``python -m hitab.web`` so both report a
failure the same way: ``hitab: error: FILE: what is wrong; what to do``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from hitab.errors import HitabError

__all__ = ["run_command"]


def run_command(fn: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """``fn(args)``'s exit status; a HitabError or a failed file operation is one line and 1, Ctrl-C 130."""
    try:
        return fn(args)
    except HitabError as e:
        print(f"hitab: error: {_one_line(str(e))}", file=sys.stderr)
        return 1
    except OSError as e:  # a file the command reads or writes itself (an output file, a folder)
        where = f"{e.filename}: " if e.filename else ""
        print(f"hitab: error: {where}{e.strerror or e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


def _one_line(message: str) -> str:
    return " ".join(message.split())
