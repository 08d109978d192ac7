"""The teaching session: modes, choices, corrections, undo, save."""

from hitab.teach.session import (
    EpisodeReset,
    ExamplesChanged,
    ExamplesRecorded,
    Learned,
    Mode,
    ModeChanged,
    Saved,
    Session,
    SessionEvent,
)

__all__ = [
    "EpisodeReset",
    "ExamplesChanged",
    "ExamplesRecorded",
    "Learned",
    "Mode",
    "ModeChanged",
    "Saved",
    "Session",
    "SessionEvent",
]
