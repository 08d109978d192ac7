"""Recording whole demonstration episodes: every tick of the trained HFA, its features and the chosen state.

``Session.record_episodes()`` turns it on: an :class:`EpisodeRecorder`
listens to the session's events. Each tick of the trained agent (before the
world moves, :class:`~hitab.teach.events.Ticking`) stores the features its
HFA observes and the state chosen for that tick (by the demonstrator in
training mode, by the learned HFA in testing mode); a new episode, another
HFA or another agent starts a new recorded episode, which ends
(:class:`~hitab.teach.events.EpisodeEnding`) with the features observed at
its end. Ticks are written in batches of ``batch`` (and whenever an episode
ends), so recording costs one transaction per batch, not per tick.

:func:`replayed_examples` goes the other way: a recorded episode back into
the examples a demonstrator pressing the same keys would have recorded.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hitab.model.behaviours import RAISING_FLAGS
from hitab.model.examples import Example, ExampleKind, Mode
from hitab.model.hfa import HFA
from hitab.model.library import Library
from hitab.model.runtime import Runtime
from hitab.store.project import EpisodeRecord, Project
from hitab.teach.events import EpisodeEnding, SessionEvent, Ticking

__all__ = ["EpisodeRecorder", "replayed_examples"]


@dataclass
class EpisodeRecorder:
    """Records the trained agent tick by tick into ``project`` (see the module); a session listener."""

    project: Project
    library: Library
    """The session's library: what the recorded HFAs' states are."""
    batch: int = 200
    current: int | None = None
    """The recorded episode being written (its id in the project), if any."""
    _key: tuple[str, int, int, int] | None = None
    _rows: list[tuple[int, str, str, list[float]]] = field(default_factory=list)
    _columns: list[str] = field(default_factory=list)

    def __call__(self, event: SessionEvent) -> None:
        if isinstance(event, Ticking):
            self.tick(event)
        elif isinstance(event, EpisodeEnding):
            self.end(event.runtime, event.agent)

    def tick(self, t: Ticking) -> None:
        """Record the tick about to run."""
        rt = t.runtime
        if t.hfa is None:
            self.end(rt, t.agent)
            return
        key = (t.hfa, t.level, t.agent, t.episode)
        if key != self._key:
            self.end(rt, t.agent)
            self._columns = rt.columns(t.agent)
            self.current = self.project.begin_episode(
                t.hfa, columns=self._columns, states=self.library.hfa(t.hfa).state_names, agent=t.agent,
                level=t.level, episode=t.episode, seed=t.seed,
            )
            self._key = key
        f = rt.features(t.agent)
        state = rt.peek(t.agent) if t.mode is Mode.TESTING else rt.state_of(t.agent)
        assert state is not None
        self._rows.append((int(t.tick), t.mode.value, state, [f[c] for c in self._columns]))
        if len(self._rows) >= self.batch:
            self.flush()

    def flush(self) -> None:
        if self.current is not None and self._rows:
            self.project.add_ticks(self.current, self._rows)
        self._rows = []

    def end(self, runtime: Runtime | None = None, agent: int = 0) -> None:
        """End the episode being recorded, with what ``agent`` of ``runtime`` observes now as its final observation."""
        if self.current is None:
            return
        self.flush()
        final = None
        try:
            if runtime is not None:
                f = runtime.features(agent)
                if list(f) == self._columns:
                    final = [f[c] for c in self._columns]
        except Exception:  # the world may already be gone: the end is then unknown
            final = None
        self.project.end_episode(self.current, final)
        self.current = None
        self._key = None


def replayed_examples(record: EpisodeRecord, hfa: HFA) -> list[list[Example]]:
    """The example pairs a demonstrator of ``hfa`` pressing the keys of ``record`` would have recorded.

    Every tick whose chosen state differs from the previous tick's gives
    ⟨previous, features, chosen⟩ and its default example; nothing is
    recorded from a flag state.
    """
    out: list[list[Example]] = []
    prev = hfa.states[0].name
    for i, state in enumerate(record.states):
        if state != prev and hfa.state(prev).behaviour not in RAISING_FLAGS:
            f = {c: float(v) for c, v in zip(record.columns, record.features[i], strict=True)}
            agent, tick, episode = record.agent, int(record.ticks[i]), record.episode
            out.append([
                Example(hfa.name, prev, state, f, ExampleKind.DEMONSTRATION, agent, tick, episode),
                Example(hfa.name, state, state, f, ExampleKind.DEFAULT, agent, tick, episode),
            ])
        prev = state
    return out
