"""The teaching session: modes, choices, corrections, undo, save."""

from hitab.teach import session
from hitab.teach.session import *  # noqa: F403  (the session's public names are the package's)

__all__: list[str] = []
__all__ += session.__all__
