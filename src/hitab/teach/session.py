"""The teaching session: the one API the web trainer, the CLI and scripted demonstrators all use.

A session ties a project (every example, the library), a world and a
runtime together. The demonstrator picks an HFA to train and an agent to
train it on; in training mode ``choose(state)`` moves that agent and records
⟨s, f, s'⟩ with its default example ⟨s', f, s'⟩; switching to testing
relearns the states whose examples changed and lets the agent run; a
``correct(state)`` while testing goes back to training and records the
correction. ``undo``/``redo`` take back or restore the last pair. ``save``
puts the trained HFA into the library under a name, its targets turned into
parameters, ready to be a state of the next HFA.

What happens is told to listeners (``subscribe``, with the events of
``hitab.teach.events``): the episode recorder and the trace that finds the
level at fault listen like any other observer.

A correction can go to the level at fault (``correct(state, level=L)``;
``propose_level`` says which level and why: ``hitab.teach.levels``), undo and
redo follow the lesson across levels, and every start of a sub-HFA is kept as
an entry, to check it where its parents enter it (``hitab.teach.entries``).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hitab.errors import SessionError
from hitab.learn.classifiers import DEFAULT_CLASSIFIER, ClassifierChoice
from hitab.learn.trainer import ExampleCache, LearnReport
from hitab.model.behaviours import RAISING_FLAGS
from hitab.model.examples import Example, ExampleKind, ExampleStatus, Mode
from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, State
from hitab.model.jsonfmt import hfa_to_json
from hitab.model.library import Library
from hitab.model.params import Param, Target
from hitab.model.runtime import Entered, Runtime
from hitab.model.runtime import Event as RuntimeEvent
from hitab.model.world import World
from hitab.store.project import EpisodeRecord, Project
from hitab.teach.entries import Entry, EntryBook
from hitab.teach.events import (
    ChildEvent,
    EpisodeEnding,
    EpisodeReset,
    ExamplesChanged,
    ExamplesRecorded,
    Learned,
    ModeChanged,
    Saved,
    SessionEvent,
    Ticking,
)
from hitab.teach.levels import LevelProposal, propose_level, record_at
from hitab.teach.projectlib import (
    classifier_of,
    load_project_library,
    project_basics,
    relearn,
    save_with_parameters,
)
from hitab.teach.recorder import EpisodeRecorder, replayed_examples
from hitab.teach.teamlike import TeamLike
from hitab.teach.unlearning import Trace, UnlearnReport, Why

__all__ = [
    "ChildEvent",
    "EpisodeEnding",
    "EpisodeReset",
    "ExamplesChanged",
    "ExamplesRecorded",
    "Learned",
    "Mode",
    "ModeChanged",
    "Saved",
    "Session",
    "SessionEvent",
    "Ticking",
]


@dataclass
class _Training:
    hfa: str
    bindings: dict[str, str] = field(default_factory=dict)


class Session:
    """A teaching session over one project and one world.

    ``basics`` names the registered basic behaviours and features (or is a
    ``Library`` of them); a new project remembers it, an existing one
    supplies its own. Every call is thread-safe.
    """

    def __init__(
        self,
        project: Project,
        world: World,
        *,
        basics: str | Library | None = None,
        seed: int = 0,
        agent: int = 0,
        classifier: str | ClassifierChoice = DEFAULT_CLASSIFIER,
        history: int = 0,
    ) -> None:
        self.default_classifier = _choice(classifier)
        """What learns an HFA for which the project names no classifier."""
        if isinstance(history, bool) or not isinstance(history, int) or history < 0:
            raise SessionError(f"history must be a number of ticks >= 0; got {history!r}")
        self.project = project
        self.world = world
        self._lock = threading.RLock()
        self._listeners: list[Callable[[SessionEvent], None]] = []
        self.library = load_project_library(project, project_basics(project, basics))
        self.history = history
        """Past ticks recorded with every example whatever the classifier (more if the classifier reads more)."""
        self.seed = seed
        self.episode = int(project.meta("episodes") or 0)
        self._episode_seed: int | None = seed
        world.reset(seed)
        self.runtime = Runtime(self.library, world, behaviour="idle", seed=seed)
        """The runtime of the level being trained (the world's agents, or a layer of coordinators)."""
        self.agents_runtime = self.runtime
        self.runtime.subscribe(self._forwarder(self.runtime))
        self.team: TeamLike | None = None
        self.team_factory: Callable[[Session], TeamLike] | None = None
        """Builds the agent hierarchy again whenever the session moves to a new world."""
        self.level = 0
        self.agent = agent
        self.mode = Mode.TRAINING
        self.paused = False
        self._training: _Training | None = None
        self._redo: list[list[int]] = []
        self._correcting = False
        self.last_unlearn: UnlearnReport | None = None
        self._examples = ExampleCache()
        self.recorder: EpisodeRecorder | None = None
        """Records whole episodes when on (``record_episodes``)."""
        self._stop_recording: Callable[[], None] | None = None
        self.trace = Trace()
        """The trained agent's last ticks (states at each level, features, flags), for finding the level at fault."""
        self.subscribe(self.trace.observe)
        self.entry_book = EntryBook()
        """Where the trained agent's HFAs started their sub-HFAs (``entries``)."""
        self.subscribe(self._keep_entry)

    # ------------------------------------------------------------------ events

    def subscribe(self, listener: Callable[[SessionEvent], None]) -> Callable[[], None]:
        """Call ``listener`` with every session event (``hitab.teach.events``); returns what unsubscribes it."""
        with self._lock:
            self._listeners.append(listener)

        def unsubscribe() -> None:
            with self._lock:
                if listener in self._listeners:
                    self._listeners.remove(listener)

        return unsubscribe

    def _emit(self, event: SessionEvent) -> None:
        for fn in list(self._listeners):
            fn(event)

    def _forwarder(self, runtime: Runtime) -> Callable[[RuntimeEvent], None]:
        def forward(event: RuntimeEvent) -> None:
            if runtime is self.runtime and event.agent == self.agent:
                self._emit(event)
            elif self.level > 0 and self.team is not None and runtime is self.team.layer(self.level - 1):
                self._emit(ChildEvent(runtime, event))

        return forward

    def _keep_entry(self, event: SessionEvent) -> None:
        """Keep where the trained agent's HFAs start their sub-HFAs (a coordinator's entries are not kept)."""
        if isinstance(event, Entered) and self.level == 0:
            self.entry_book.record(event, self.runtime, lesson=self.hfa, episode=self.episode)

    def _episode_ends(self) -> None:
        """Tell listeners, before anything changes, that what the trained agent was doing ends."""
        self._emit(EpisodeEnding(self.runtime, self.agent, self.episode))

    # ------------------------------------------------------------------ teams

    def attach_team(self, team: TeamLike) -> None:
        """Run an agent hierarchy over this session's agents; coordinators can then be trained."""
        with self._lock:
            if team.layer(0) is not self.agents_runtime:
                raise SessionError("the team must be built on this session's runtime (session.agents_runtime)")
            self.team = team
            for level in range(1, team.levels):
                team.layer(level).subscribe(self._forwarder(team.layer(level)))

    def select(self, level: int, index: int) -> None:
        """Train agent ``index`` of ``level``: 0 for the world's agents, 1 and up for coordinators."""
        with self._lock:
            if level and self.team is None:
                raise SessionError("there are no coordinators: attach a team first")
            if self.team is not None and not 0 <= level < self.team.levels:
                raise SessionError(f"there is no level {level}; levels are 0..{self.team.levels - 1}")
            rt = self.team.layer(level) if self.team is not None else self.runtime
            if not 0 <= index < rt.n:
                raise SessionError(f"there is no agent {index} at level {level}; it has 0..{rt.n - 1}")
            self.runtime.hold([self.agent], False)
            self.runtime, self.level, self.agent = rt, level, index
            t = self._training
            if t is not None and self.runtime.behaviour_of(index) != t.hfa:
                self._training = None
            self.runtime.hold([index], self._training is not None and self.mode is Mode.TRAINING)

    # ------------------------------------------------------------------ what is being trained

    @property
    def hfa(self) -> str | None:
        """The name of the HFA being trained (None before ``new_hfa`` or ``train``)."""
        return self._training.hfa if self._training else None

    @property
    def bindings(self) -> dict[str, str]:
        return dict(self._training.bindings) if self._training else {}

    def _need_hfa(self) -> _Training:
        if self._training is None:
            raise SessionError("no HFA is being trained: call new_hfa(...) or train(name) first")
        return self._training

    def new_hfa(
        self,
        name: str,
        states: Sequence[State | tuple[Any, ...] | str],
        features: Sequence[FeatureUse | str] = (),
        *,
        parameters: Sequence[str] = (),
        bindings: Mapping[str, str] | None = None,
        classifier: str | ClassifierChoice | None = None,
        doc: str = "",
    ) -> HFA:
        """Define a new HFA from library behaviours and features, and start training it."""
        choice = None if classifier is None else _choice(classifier)
        with self._lock:
            if name in self.library:
                raise SessionError(f"{name!r} is already in the library; train({name!r}) continues training it")
            sts = [s if isinstance(s, State) else State(s) if isinstance(s, str) else State(*s) for s in states]
            feats = tuple(f if isinstance(f, FeatureUse) else FeatureUse(f) for f in features)
            h = HFA(name, tuple(sts), feats, tuple(parameters), {}, doc)
            self.library.add(h)
            self.project.put_definition(name, hfa_to_json(h))
            if choice is not None:
                self.project.set_classifier(name, choice.name)
            self.train(name, bindings)
            return h

    def train(self, name: str, bindings: Mapping[str, str] | None = None) -> None:
        """Train (or go on training) HFA ``name`` on the selected agent, in training mode."""
        with self._lock:
            self.library.hfa(name)
            self._episode_ends()
            self._training = _Training(name, dict(bindings or {}))
            self._redo.clear()
            self.runtime.assign([self.agent], name, bindings)
            self._set_mode(Mode.TRAINING)

    def stop_training(self) -> None:
        """Stop training: the trained agent goes idle and no HFA is being trained."""
        with self._lock:
            self._episode_ends()
            if self._training is not None:
                self.runtime.hold([self.agent], False)
                self.runtime.assign([self.agent], "idle")
            self._training = None
            self._redo.clear()

    def select_agent(self, agent: int) -> None:
        """Train on ``agent`` (of the current level) from now on; the one trained before goes on with what it runs."""
        with self._lock:
            if not 0 <= agent < self.runtime.n:
                raise SessionError(f"there is no agent {agent}; agents are 0..{self.runtime.n - 1}")
            self.runtime.hold([self.agent], False)
            self.runtime.watch([self.agent], 0)
            self.agent = agent
            t = self._training
            if t is not None and self.runtime.behaviour_of(agent) != t.hfa:
                self.runtime.assign([agent], t.hfa, t.bindings)
            self.runtime.hold([agent], self.mode is Mode.TRAINING)
            self._watch_history()

    def assign(self, agents: Iterable[int], behaviour: str, bindings: Mapping[str, str] | None = None) -> None:
        """Give other agents a behaviour to run (they are not trained)."""
        with self._lock:
            agents = list(agents)
            if self.agent in agents and self._training is not None:
                raise SessionError(f"agent {self.agent} is being trained on {self._training.hfa!r}; select another agent first")
            self.runtime.assign(agents, behaviour, bindings)
            self.runtime.hold(agents, False)

    def classifier_for(self, hfa: str) -> str:
        """The name of the classifier that learns ``hfa``."""
        return self._classifier(hfa).name

    def _classifier(self, hfa: str) -> ClassifierChoice:
        return classifier_of(self.project, hfa, self.default_classifier)

    def set_classifier(self, name: str | ClassifierChoice, hfa: str | None = None) -> None:
        """Learn ``hfa`` (default: the trained one) with classifier ``name`` from now on."""
        choice = _choice(name)  # unknown names fail here, not at the next switch to testing
        with self._lock:
            target = hfa or self._need_hfa().hfa
            self.project.set_classifier(target, choice.name)
            if self._training is not None:
                self._watch_history()

    # ------------------------------------------------------------------ modes

    def _set_mode(self, mode: Mode) -> None:
        changed = mode is not self.mode
        self.mode = mode
        self.runtime.hold([self.agent], mode is Mode.TRAINING)
        self._watch_history()
        if changed:
            self._emit(ModeChanged(mode))

    def training(self) -> None:
        """Switch to training mode: the demonstrator drives the trained agent's top level."""
        with self._lock:
            self._need_hfa()
            self._set_mode(Mode.TRAINING)

    def testing(self) -> LearnReport:
        """Relearn what changed and switch to testing mode: the learned HFA runs on its own."""
        with self._lock:
            t = self._need_hfa()
            report = self.learn(t.hfa)
            self._correcting = False
            self._set_mode(Mode.TESTING)
            return report

    def set_mode(self, mode: Mode | str) -> LearnReport | None:
        mode = Mode(mode)
        if mode is Mode.TESTING:
            return self.testing()
        self.training()
        return None

    def toggle(self) -> LearnReport | None:
        return self.set_mode(Mode.TESTING if self.mode is Mode.TRAINING else Mode.TRAINING)

    # ------------------------------------------------------------------ demonstrating

    def state(self) -> str:
        """The trained agent's current top-level state."""
        s = self.runtime.state_of(self.agent)
        assert s is not None
        return s

    def next_state(self) -> str:
        """The state the trained HFA's learned function would move the agent to now."""
        with self._lock:
            nxt = self.runtime.peek(self.agent)
            assert nxt is not None
            return nxt

    def choose(self, state: str) -> list[Example]:
        """In training mode: move the trained agent to ``state`` now and record the example pair."""
        with self._lock:
            t = self._need_hfa()
            if self.mode is not Mode.TRAINING:
                raise SessionError("choose() works in training mode; correct() switches to it while testing")
            h = self.library.hfa(t.hfa)
            h.state(state)  # unknown state: DefinitionError naming the HFA
            cur = self.state()
            kind = ExampleKind.CORRECTION if self._correcting else ExampleKind.DEMONSTRATION
            # A classifier that reads history learns from what the agent saw in this state before now.
            lagged = {
                f"{c}@-{k}": v
                for k, row in enumerate(self.runtime.past_features(self.agent, self._history_ticks()), start=1)
                for c, v in row.items()
                if not math.isnan(v)
            }
            rows = self._pair(h, cur, state, self.runtime.features(self.agent), kind, lagged)
            recorded = self.project.add_examples(rows)  # durably committed before we report it
            self._redo.clear()
            self.runtime.switch([self.agent], state)
            self._emit(ExamplesRecorded(tuple(recorded)))
            return recorded

    def _history_ticks(self) -> int:
        """Past ticks the trained HFA's classifier reads (0 for a memoryless one such as C4.5)."""
        t = self._training
        if t is None:
            return self.history
        return max(self.history, self._classifier(t.hfa).history)

    def _watch_history(self) -> None:
        self.runtime.watch([self.agent], self._history_ticks())

    def _pair(self, h: HFA, old: str, new: str, features: dict[str, float], kind: ExampleKind,
              lagged: Mapping[str, float]) -> list[Example]:
        """The examples a move of ``h`` from ``old`` to ``new`` at ``features`` records: it, and its default.

        ``lagged`` (past ticks' features) goes with the move only. Nothing is
        recorded as the default of a flag state.
        """
        agent, tick, episode = self.agent, self.runtime.tick, self.episode
        rows = [Example(h.name, old, new, {**features, **lagged}, kind, agent, tick, episode)]
        if new != old and h.state(new).behaviour not in RAISING_FLAGS:
            # The default describes the moment after the change: the world as it is, but the new
            # state has raised no flag yet (flags are cleared on every change of state).
            after = {**features, **dict.fromkeys(self._flag_columns(h), 0.0)}
            rows.append(Example(h.name, new, new, after, ExampleKind.DEFAULT, agent, tick, episode))
        return rows

    def _flag_columns(self, h: HFA) -> list[str]:
        return [fu.column(()) for fu in h.features if self.library.feature(fu.feature).builtin]

    def correct(self, state: str, *, level: int = 0, at_start: bool = False, unlearn: bool = False) -> list[Example]:
        """While testing: switch to training at this tick and record ``state`` as a correction.

        ``level``: where it goes in the trained agent's stack (0: the trained
        HFA; 1: the sub-HFA its state runs; ...; ``propose_level`` says which is
        at fault). Below the top, ``state`` is a state of that sub-HFA: it is
        recorded there with the features it sees and the lesson it came from,
        the sub-HFA is relearned and saved, and its users run it at once. With
        ``at_start`` it corrects how that HFA started (``hitab.teach.levels``).

        With ``unlearn=True`` the examples behind the wrong decision are then
        found and, if they are mistakes, unlearned (:meth:`unlearn`); the
        report is in ``last_unlearn``.
        """
        with self._lock:
            t = self._need_hfa()
            if isinstance(level, bool) or not isinstance(level, int) or level < 0:
                raise SessionError(f"a correction's level must be a depth >= 0 in the agent's stack; got {level!r}")
            if level == 0 and not at_start:
                self._correcting = True
                self._set_mode(Mode.TRAINING)
                recorded = self.choose(state)
            else:
                stack = self.runtime.stack(self.agent)
                recorded, live = record_at(self, t.hfa, state, level, at_start=at_start)
                self._redo.clear()
                # A sub-HFA corrected while the demonstrator drives the top level leaves its presses demonstrations.
                if level == 0 or self.mode is Mode.TESTING:
                    self._correcting = True
                self._set_mode(Mode.TRAINING)
                if level:
                    self.learn(recorded[0].hfa)
                if live and level < len(stack) and self.runtime.behaviour_of(self.agent, level) == recorded[0].hfa:
                    self.runtime.switch([self.agent], state, level=level)
                self._emit(ExamplesRecorded(tuple(recorded)))
            if unlearn:
                self.unlearn(recorded[0].id)
            return recorded

    def propose_level(self, state: str) -> LevelProposal:
        """Which level of the trained agent's stack a correction to ``state`` belongs to, and why.

        ``state`` is the key pressed for the trained HFA. When its decision
        turns on a flag that a sub-HFA raised too early or never raised, the
        proposal is that sub-HFA (or one further down, by the same rule), with
        the state to record there; otherwise the trained HFA itself. Nothing
        is recorded: ``correct(proposal.state, level=proposal.level)`` accepts it.
        """
        with self._lock:
            self._need_hfa()
            return propose_level(self, state)

    def entries(self, hfa: str) -> list[Entry]:
        """Where the trained agent's HFAs started sub-HFA ``hfa`` lately, oldest first (``hitab.teach.entries``)."""
        with self._lock:
            return self.entry_book.of(hfa)

    def use_entry(self, entry: Entry) -> None:
        """Start an episode where a parent entered the trained HFA: the world as it was then, bound as it was bound.

        The trained HFA must be ``entry.hfa``; it starts from ``start`` with
        its parameters bound to the entry's targets. Success is judged on what
        happens from then on (the world's records start again).
        """
        with self._lock:
            t = self._need_hfa()
            if entry.hfa != t.hfa:
                raise SessionError(f"the entry is of {entry.hfa!r}; the trained HFA is {t.hfa!r}")
            t.bindings = dict(entry.bindings)
            self.use_world(entry.world.snapshot(), seed=None)

    def unlearn(self, correction: int | None = None, *, apply: bool = True, confirm: Sequence[int] = ()) -> UnlearnReport:
        """Find the examples (and the level) behind the decision a correction contradicts; unlearn the mistakes.

        ``correction`` is the id of a correction example (default: the trained
        HFA's latest active one). The HFA at fault is relearned; the report
        says what was found and done. ``apply=False`` only reports.
        ``confirm`` lists examples the person confirms to take out: legitimate
        exceptions that the evidence alone keeps.
        """
        from hitab.teach.unlearning import unlearn_correction

        with self._lock:
            t = self._need_hfa()
            if correction is None:
                found = self.project.examples(t.hfa, kinds=(ExampleKind.CORRECTION,))
                if not found:
                    raise SessionError(f"{t.hfa!r} has no active correction to unlearn from")
                ex = found[-1]
            else:
                ex = self.project.example(correction)
            report = unlearn_correction(self, ex, apply=apply, confirm=confirm)
            self.last_unlearn = report
            if report.applied and report.unlearned:
                self._emit(ExamplesChanged(report.unlearned, ExampleStatus.UNLEARNED, report.summary()))
            if report.applied and report.restored:
                self._emit(ExamplesChanged(report.restored, ExampleStatus.ACTIVE, "restored after unlearning"))
            return report

    def restore(self, ids: Sequence[int] | None = None, *, hfa: str | None = None) -> list[int]:
        """Make unlearned examples active again (``ids``, or all of ``hfa``'s, or all) and relearn."""
        from hitab.teach.unlearning import restore

        with self._lock:
            got = restore(self, ids, hfa=hfa)
            if got:
                self._emit(ExamplesChanged(tuple(got), ExampleStatus.ACTIVE, "restored after unlearning"))
            return got

    def why(self) -> Why:
        """Why the trained agent's HFA would decide what it decides now: the examples behind the choice."""
        from hitab.teach.unlearning import why

        with self._lock:
            t = self._need_hfa()
            return why(self, hfa=t.hfa, state=self.state(), features=self.runtime.features(self.agent),
                       stack=self.runtime.stack(self.agent))

    def undo(self) -> list[Example]:
        """Take back the last example pair recorded in this lesson (the agent goes back where it was).

        The pair may be the trained HFA's own or a correction recorded in a
        sub-HFA at fault while it was tested; that sub-HFA is then relearned
        at once.
        """
        with self._lock:
            t = self._need_hfa()
            pair = self.project.last_pair(t.hfa, status=ExampleStatus.ACTIVE, lesson=True)
            if not pair:
                raise SessionError(f"nothing to undo: {t.hfa!r} has no active examples")
            ids = [e.id for e in pair if e.id is not None]
            self.project.set_status(ids, ExampleStatus.UNDONE, reason="undo")
            self._redo.append(ids)
            main = next((e for e in pair if e.kind is not ExampleKind.DEFAULT), pair[0])
            if main.hfa != t.hfa:
                self.learn(main.hfa)
            elif self.mode is Mode.TRAINING and self.state() == main.to_state and main.from_state != main.to_state:
                self.runtime.switch([self.agent], main.from_state)
            self._emit(ExamplesChanged(tuple(ids), ExampleStatus.UNDONE, "undo"))
            return [e.with_status(ExampleStatus.UNDONE) for e in pair]

    def redo(self) -> list[Example]:
        """Restore the pair the last ``undo`` took back (until a new example is recorded)."""
        with self._lock:
            self._need_hfa()
            if not self._redo:
                raise SessionError("nothing to redo")
            ids = self._redo.pop()
            # Only what undo took back comes back: an example deleted (or unlearned) since stays so.
            back = [e.id for e in self.project.examples_by_id(ids) if e.status is ExampleStatus.UNDONE and e.id is not None]
            if back:
                self.project.set_status(back, ExampleStatus.ACTIVE, reason="redo")
            rows = self.project.examples_by_id(ids)
            main = next((e for e in rows if e.kind is not ExampleKind.DEFAULT), rows[0])
            if main.hfa != self._need_hfa().hfa:
                if back:
                    self.learn(main.hfa)
            elif (self.mode is Mode.TRAINING and main.id in back and self.state() == main.from_state
                    and main.from_state != main.to_state):
                self.runtime.switch([self.agent], main.to_state)
            if back:
                self._emit(ExamplesChanged(tuple(back), ExampleStatus.ACTIVE, "redo"))
            return rows

    def examples(self, state: str | None = None, *, hfa: str | None = None, all_statuses: bool = False) -> list[Example]:
        """The examples of the trained HFA (or ``hfa``), optionally only those from ``state``."""
        name = hfa or self._need_hfa().hfa
        return self.project.examples(name, state=state, statuses=None if all_statuses else (ExampleStatus.ACTIVE,))

    def delete_example(self, id: int, *, reason: str = "deleted by the demonstrator") -> Example:
        """Take one example out of learning (it stays in the file, marked deleted)."""
        with self._lock:
            e = self.project.example(id)
            self.project.set_status([id], ExampleStatus.DELETED, reason=reason)
            self._emit(ExamplesChanged((id,), ExampleStatus.DELETED, reason))
            return e.with_status(ExampleStatus.DELETED)

    # ------------------------------------------------------------------ learning

    def learn(self, hfa: str | None = None, *, classifier: str | ClassifierChoice | None = None,
              force: bool = False) -> LearnReport:
        """Rebuild the transition functions of the states of ``hfa`` whose examples changed."""
        with self._lock:
            name = hfa or self._need_hfa().hfa
            if classifier is not None:
                self.set_classifier(classifier, name)
            report = relearn(self.project, self.library, name, classifier=self._classifier(name),
                             seed=self.seed, force=force, cache=self._examples)
            if report.learned or report.staying:
                # Every level runs the new version at once: a coordinator's children may run the HFA relearned.
                layers = [self.team.layer(k) for k in range(self.team.levels)] if self.team is not None else []
                for rt in {id(r): r for r in [self.runtime, *layers]}.values():
                    rt.refresh([name])
            self._emit(Learned(report))
            return report

    def describe(self, state: str, hfa: str | None = None) -> str:
        """The transition function of ``state`` as readable rules."""
        h = self.library.hfa(hfa or self._need_hfa().hfa)
        fn = h.transitions.get(h.state(state).name)
        return fn.describe() if fn is not None else "stays (no examples that leave it)"

    # ------------------------------------------------------------------ saving

    def save(self, name: str | None = None, parameters: Mapping[str, str] | None = None) -> HFA:
        """Put the trained HFA into the library as ``name``, its targets turned into parameters.

        ``parameters`` maps targets the HFA's states and features are bound
        to (``"ball"``) to names of new parameters of the HFA (``"T"``). The
        examples are carried over with their feature columns renamed; the
        originals stay in the project.
        """
        with self._lock:
            t = self._need_hfa()
            name = name or t.hfa
            params = dict(parameters or {})
            if name != t.hfa and name in self.library:
                raise SessionError(f"{name!r} is already in the library; choose another name")
            old = self.library.hfa(t.hfa)
            for target, p in params.items():
                if p in old.parameters:
                    raise SessionError(f"{name!r} already has a parameter {p!r}")
                Target(target)
                Param(p)
            # Everything saving writes is one transaction: a failure half-way leaves the file as it was.
            with self.project.transaction(f"save {name!r}"):
                saved = self._save(t, name, params)
            self._emit(Saved(name, saved.parameters))
            return saved

    def _save(self, t: _Training, name: str, params: dict[str, str]) -> HFA:
        self.learn(t.hfa)
        old = self.library.hfa(t.hfa)
        if not params and name == t.hfa:
            self.project.put_definition(name, hfa_to_json(old))
            return old
        save_with_parameters(self.project, self.library, old, name, params)
        bindings = {**t.bindings, **{p: target for target, p in params.items()}}
        self._training = _Training(name, bindings)
        self._redo.clear()
        self.runtime.assign([self.agent], name, bindings)
        self.runtime.hold([self.agent], self.mode is Mode.TRAINING)
        self.learn(name)
        return self.library.hfa(name)

    # ------------------------------------------------------------------ the world

    def step(self, n: int = 1, *, force: bool = False) -> int:
        """Advance ``n`` ticks (none while paused, unless ``force``); returns the ticks run."""
        with self._lock:
            if self.paused and not force:
                return 0
            for _ in range(n):
                t = self._training
                self._emit(Ticking(self.runtime.tick, self.runtime, self.agent, self.level,
                                   None if t is None else t.hfa, self.mode, self.episode, self._episode_seed))
                if self.team is not None:
                    self.team.step(1)
                else:
                    self.runtime.step(1)
            return n

    def pause(self) -> None:
        self.paused = True

    def resume(self) -> None:
        self.paused = False

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode: the world from ``seed``, every agent back at its start."""
        with self._lock:
            self._next_episode(seed)
            if self.team is not None:
                self.team.reset(seed)
            else:
                self.runtime.reset(seed)
            self.runtime.hold([self.agent], self._training is not None and self.mode is Mode.TRAINING)
            self._emit(EpisodeReset(self.episode, seed))

    def _next_episode(self, seed: int | None) -> None:
        """End this episode and count the next one (its number is saved in the project)."""
        self._episode_ends()
        self._episode_seed = seed
        self.episode += 1
        self.project.set_meta("episodes", str(self.episode))

    def use_world(self, world: World, *, seed: int | None = None) -> None:
        """Go on in another world (a new episode in a lesson's own world): same library, fresh runtime.

        The trained agent restarts the trained HFA; other agents start idle.
        A team built by ``team_factory`` is rebuilt over the new agents.
        """
        with self._lock:
            self._next_episode(seed)
            self.world = world
            if seed is not None:
                world.reset(seed)
            self.runtime = Runtime(self.library, world, behaviour="idle", seed=self.seed if seed is None else seed)
            self.agents_runtime = self.runtime
            self.runtime.subscribe(self._forwarder(self.runtime))
            self.team = None
            level, self.level = self.level, 0
            if self.team_factory is not None:
                self.attach_team(self.team_factory(self))
            # The selected level stays selected in the new world, training or not.
            rt = self.team.layer(level) if self.team is not None and level < self.team.levels else self.runtime
            self.runtime, self.level = rt, (level if rt is not self.agents_runtime else 0)
            if self.agent >= self.runtime.n:
                self.agent = 0
            t = self._training
            if t is not None:
                self.runtime.assign([self.agent], t.hfa, t.bindings)
                self.runtime.hold([self.agent], self.mode is Mode.TRAINING)
            self._emit(EpisodeReset(self.episode, seed))

    def record_episodes(self, on: bool = True) -> None:
        """Record every tick of the trained agent from now on (or stop): see ``hitab.teach.recorder``."""
        with self._lock:
            if on and self.recorder is None:
                self.recorder = EpisodeRecorder(self.project, self.library)
                self._stop_recording = self.subscribe(self.recorder)
            elif not on and self.recorder is not None:
                self.recorder.end(self.runtime, self.agent)
                if self._stop_recording is not None:
                    self._stop_recording()
                self.recorder = self._stop_recording = None

    def replay(self, episode: EpisodeRecord | int) -> list[Example]:
        """Record a recorded (or imported) episode's transitions as demonstrations of the HFA being trained.

        ``episode`` is an ``EpisodeRecord`` or its id in this project. Every
        tick whose chosen state differs from the previous tick's gives
        ⟨previous, features, chosen⟩ and its default example, as if the
        demonstrator had pressed the key then. The episode's HFA, states and
        feature columns must be the trained HFA's.
        """
        with self._lock:
            t = self._need_hfa()
            rec = self.project.recorded_episode(int(episode)) if isinstance(episode, int) else episode
            h = self.library.hfa(t.hfa)
            cols = self.runtime.columns(self.agent)
            if rec.hfa != t.hfa or tuple(rec.state_names) != tuple(h.state_names) or tuple(rec.columns) != tuple(cols):
                raise SessionError(
                    f"episode {rec.id} is of {rec.hfa!r} with states {list(rec.state_names)} and features "
                    f"{list(rec.columns)}; the trained HFA is {t.hfa!r} with states {list(h.state_names)} and "
                    f"features {cols}"
                )
            out: list[Example] = []
            for pair in replayed_examples(rec, h):
                out += self.project.add_examples(pair)
            if out:
                self._emit(ExamplesRecorded(tuple(out)))
            return out

    def close(self) -> None:
        """End the episode (a recording ends with it) and close the project."""
        self._episode_ends()
        self.project.close()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _choice(classifier: str | ClassifierChoice) -> ClassifierChoice:
    return classifier if isinstance(classifier, ClassifierChoice) else ClassifierChoice(classifier)
