"""A project's settings: its named values (``meta``: scenario, basics, episode count) and each HFA's classifier."""

from __future__ import annotations

from hitab.store._core import ProjectFile, check_name

__all__ = ["Settings"]

_OLD_CLASSIFIER_KEY = "classifier:"
"""How files before schema version 4 named an HFA's classifier in ``meta``; carried to ``classifiers`` since."""


class Settings:
    """The tables ``meta`` and ``classifiers`` of one project file."""

    def __init__(self, file: ProjectFile) -> None:
        self._file = file

    def meta(self, key: str) -> str | None:
        """The project's value for ``key`` (e.g. its scenario name), or None."""
        with self._file.read(f"read {key!r}") as db:
            row = db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else str(row[0])

    def set_meta(self, key: str, value: str) -> None:
        """Set the project's value for ``key``."""
        check_name("meta key", key)
        if key.startswith(_OLD_CLASSIFIER_KEY):
            raise ValueError(
                f"An HFA's classifier is not a meta value: call set_classifier(hfa, name). Got key {key!r}."
            )
        if not isinstance(value, str):
            raise ValueError(f"Meta values must be strings. Got {type(value).__name__} instead.")
        with self._file.write(f"set {key!r}") as db:
            db.execute(
                "INSERT INTO meta (key, value) VALUES (?, ?) "
                "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
                (key, value),
            )

    def classifier(self, hfa: str) -> str | None:
        """The name of the classifier chosen to learn ``hfa``, or None if none was chosen."""
        with self._file.read(f"read the classifier of {hfa!r}") as db:
            row = db.execute("SELECT classifier FROM classifiers WHERE hfa = ?", (hfa,)).fetchone()
        return None if row is None else str(row[0])

    def set_classifier(self, hfa: str, name: str) -> None:
        """Learn ``hfa`` with the classifier registered as ``name`` from now on (the caller has checked it exists)."""
        check_name("HFA name", hfa)
        check_name("classifier name", name)
        with self._file.write(f"choose the classifier of {hfa!r}") as db:
            db.execute(
                "INSERT INTO classifiers (hfa, classifier) VALUES (?, ?) "
                "ON CONFLICT (hfa) DO UPDATE SET classifier = excluded.classifier",
                (hfa, name),
            )

    def classifiers(self) -> dict[str, str]:
        """Every HFA with a chosen classifier: HFA name → classifier name (sorted by HFA)."""
        with self._file.read("read the chosen classifiers") as db:
            rows = db.execute("SELECT hfa, classifier FROM classifiers ORDER BY hfa").fetchall()
        return {str(h): str(c) for h, c in rows}
