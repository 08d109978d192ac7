"""The trainer: one ``Session`` stepped live, shown to any number of pages, driven by one.

``Trainer`` owns the session and the simulation loop: an asyncio task steps
the session at the chosen speed (ticks per second) unless it is paused and
broadcasts a binary frame (``hitab.web.frames``) to every page, at most
``max_fps`` times a second. Every call into the session, the loop's ticks,
the driving page's commands and the HTTP reads alike, runs on one worker
thread, so commands are applied between ticks and a slow relearn never
stalls the pages' sockets. Each page has its own sender: replies and events
are queued in order, frames are replaced by newer ones, so a slow page
skips frames instead of slowing the others. The HTTP reads are ``hitab.web.views``.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import logging
import math
from collections.abc import Callable, Iterable, Mapping
from typing import Any, TypeVar

from fastapi import WebSocket

from hitab.errors import HitabError
from hitab.learn.classifiers import classifier_names
from hitab.model.examples import ExampleKind, ExampleStatus
from hitab.model.features import FeatureUse
from hitab.model.hfa import State
from hitab.model.params import Param
from hitab.model.runtime import FlagRaised, StateChanged
from hitab.scenarios.base import Lesson, Scenario
from hitab.teach.checks import CheckEpisodes, Verdict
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
from hitab.teach.support import decision_support
from hitab.web import frames, views
from hitab.web import protocol as P
from hitab.web.page import Page
from hitab.web.protocol import (
    MAX_MESSAGE_BYTES,
    PROTOCOL_VERSION,
    Command,
    Peer,
    Phase,
    ProtocolError,
    error_reply,
    parse,
)

__all__ = ["Trainer"]

log = logging.getLogger("hitab.web")
T = TypeVar("T")

NEXT_EPISODE_AFTER = 1.5
"""Seconds the world holds still on a check episode's end before the next episode starts by itself."""


class Trainer:
    """A teaching session served live: the simulation loop, the pages watching it, the one driving it."""

    def __init__(
        self,
        session: Session,
        *,
        scenario: Scenario,
        lessons: Iterable[Lesson] | None = None,
        tps: float = 10.0,
        max_fps: float = 60.0,
        seed: int = 0,
        title: str = "",
        project_path: str = "",
        make_world: Callable[[int], Any] | None = None,
        lesson_worlds: bool = True,
        next_episode_after: float | None = NEXT_EPISODE_AFTER,
    ) -> None:
        self.session = session
        self.scenario = scenario
        self.lessons = {les.name: les for les in (scenario.curriculum if lessons is None else lessons)}
        """The lessons offered as ready "new HFA"s, by name (default: the scenario's curriculum)."""
        self.tps = float(tps)
        self.max_fps = float(max_fps)
        self.title = title or scenario.name or "hitab"
        self.project_path = project_path or str(session.project.path)
        self.make_world = make_world
        self._seed = seed
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="hitab-session")
        self._pages: dict[int, Page] = {}
        self._next_peer = 1
        self.driver: int | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._task: asyncio.Task[None] | None = None
        self._wake: asyncio.Event | None = None
        self._scene: dict[str, Any] = frames.scene(session.world)
        self.lesson_worlds = lesson_worlds
        self.next_episode_after = next_episode_after
        """Seconds after a check episode ends before the next episode starts by itself (None: only R starts it)."""
        self._ended: Verdict | None = None
        """The check episode that just ended and whose next episode has not started yet."""
        self._world_lesson: str | None = None
        """The lesson whose own world the session is in (None: the scenario's world)."""
        self.opening = ""
        """What the page says first (the whole task tested at the start, ``test_whole_task``)."""
        self._last_frame = b""
        self._team_key: tuple[Any, bytes] | None = None
        self._team_revs = 0
        self.ticks = 0
        self.frames = 0
        self._events = 0
        """Session events broadcast so far (a reply says how many its command caused)."""
        self._unsubscribe = session.subscribe(self._on_event)
        self.checks = CheckEpisodes(session, scenario, self.lessons, on_verdict=self._on_verdict)
        """The check episodes of the lesson taught (``hitab.teach.checks``)."""
        self._unsubscribe_checks = session.subscribe(self.checks.observe)

    # ------------------------------------------------------------------ lifecycle

    async def start(self) -> None:
        """Start the simulation loop on the running event loop."""
        self._loop = asyncio.get_running_loop()
        self._wake = asyncio.Event()
        self._last_frame = await self.call(self._frame)
        self._task = asyncio.create_task(self._run(), name="hitab-simulation")

    async def stop(self) -> None:
        """Stop the loop and close every page (the session stays open; its owner closes it)."""
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None
        for page in list(self._pages.values()):
            page.closed = True
            page.wake.set()
            with contextlib.suppress(Exception):
                await page.ws.close(code=1001)
        self._pages.clear()
        self._unsubscribe()
        self._unsubscribe_checks()
        self._pool.shutdown(wait=True)

    async def call(self, fn: Callable[..., T], *args: Any) -> T:
        """Run ``fn(*args)`` on the session's thread, between ticks."""
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(self._pool, fn, *args)

    # ------------------------------------------------------------------ the loop

    def _wakeup(self) -> None:
        if self._wake is not None:
            self._wake.set()

    async def _run(self) -> None:
        assert self._wake is not None
        loop = asyncio.get_running_loop()
        due = last_tick = loop.time()
        last_frame = 0.0
        while True:
            if self.session.paused:
                self._wake.clear()
                await self._wake.wait()
                due = loop.time()
                continue
            now = loop.time()
            if now < due:
                self._wake.clear()
                try:
                    await asyncio.wait_for(self._wake.wait(), due - now)
                except TimeoutError:
                    pass
                else:  # woken early by a change of speed or a pause: take the new pace from the last tick
                    due = min(due, last_tick + 1.0 / self.tps)
                    continue
            want_frame = loop.time() - last_frame >= 1.0 / self.max_fps - 0.002
            ticks = self.ticks
            try:
                data = await self.call(self._tick, want_frame)
            except Exception as e:
                log.exception("a tick failed")
                self.session.pause()
                self._broadcast({"type": "event", "event": "error", "text": f"the simulation stopped: {e}"})
                continue
            last_tick = loop.time()
            if data is not None:
                last_frame = last_tick
                self._broadcast_frame(data)
            if self._ended is not None:
                ended, self._ended = self._ended, None
                if self.next_episode_after is not None:
                    # The world holds still on the episode's end for a moment (every page sees that last
                    # tick, whatever the frame rate), then the next episode begins.
                    if data is None:
                        self._broadcast_frame(await self.call(self._frame))
                    await asyncio.sleep(self.next_episode_after)
                    data = await self.call(self._next_after, ended)
                    if data is not None:
                        self._broadcast_frame(data)
                    due = last_tick = loop.time()
                    continue
            interval = 1.0 / self.tps
            due += interval
            if due < last_tick - interval:
                due = last_tick  # fell behind (a slow relearn, a loaded machine): no burst to catch up
            if data is None and self.ticks != ticks and last_frame + 1.0 / self.max_fps - 0.002 <= due:
                # A tick run without a frame (it came soon after the last one, catching up) and the world now
                # waits for the next: the pages see where it stands, within the frame rate, not a tick behind.
                data = await self.call(self._frame)
                last_frame = loop.time()
                self._broadcast_frame(data)

    def _next_after(self, ended: Verdict) -> bytes | None:
        """Start the episode after a check episode's end, unless the person already did or stopped testing."""
        s = self.session
        if (self.next_episode_after is None or s.paused or s.mode is not Mode.TESTING or s.hfa != ended.hfa
                or s.episode != ended.episode):
            return None
        s.reset(self._next_seed())
        self.spread()
        return self._frame()

    def _tick(self, want_frame: bool) -> bytes | None:
        if not self.session.step(1):
            return None
        self.ticks += 1
        self.checks.after_tick()
        return self._frame() if want_frame else None

    # ------------------------------------------------------------------ frames

    def _frame(self) -> bytes:
        """The current frame (on the session's thread)."""
        s = self.session
        rt = s.runtime
        header: dict[str, Any] = {
            "episode": s.episode,
            "mode": s.mode.value,
            "paused": s.paused,
            "tps": self.tps,
            "auto_next": self.next_episode_after,
            "hfa": s.hfa,
            "classifier": s.classifier_for(s.hfa) if s.hfa else s.default_classifier.name,
            "agent": s.agent,
            "level": s.level,
            "stack": [list(x) for x in rt.stack(s.agent)] if 0 <= s.agent < rt.n else [],
            "features": {k: (round(v, 3) if math.isfinite(v) else None)
                         for k, v in (rt.features(s.agent).items() if 0 <= s.agent < rt.n else ())},
        }
        if s.hfa and s.mode is Mode.TESTING:  # where to teach: what stands behind the running state's decision
            support = decision_support(s.library, rt, s.agent)
            if support is not None:
                header["support"] = support.to_json()
        header["world"] = self._world_facts()
        # Its check episodes: how many in a row, whether one is under way (they are judged for the world's own
        # agents, level 0: a coordinator's lesson has none here, and the page says nothing of them).
        if s.hfa in self.lessons and s.level == 0:
            header["checks"] = {**self.checks.count(s.hfa).to_json(self.checks.needed),
                                "running": self.checks.running == s.hfa}
        team = s.team
        if team is not None:
            levels = []
            for lv in range(1, team.levels):
                layer = team.layer(lv)
                table, index = frames.labels(layer)
                levels.append({"n": layer.n, "labels": table, "index": index.tolist()})
            header["levels"] = levels
            # Who is whose (roles, coordinators) changes rarely: a frame says only which version it is, and the
            # page reads it (/api/team) when that changes, so a swarm's frames stay small.
            header["team_rev"] = self._team_rev()
        data = frames.encode_frame(s.world, s.agents_runtime, header)
        self.frames += 1
        self._last_frame = data
        return data

    def _broadcast_frame(self, data: bytes) -> None:
        for page in list(self._pages.values()):
            page.send_frame(data)

    def _broadcast(self, message: Mapping[str, Any]) -> None:
        for page in list(self._pages.values()):
            if page.peer.phase is not Phase.NEW:
                page.send(message)

    def _from_thread(self, message: Mapping[str, Any]) -> None:
        """Broadcast from the session's thread."""
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._broadcast, dict(message))

    # ------------------------------------------------------------------ session events

    def _on_verdict(self, v: Verdict) -> None:
        """A check episode ended (on the session's thread): every page hears how, and the counts."""
        self._events += 1
        after = self.next_episode_after
        if not self.session.paused:  # stepping tick by tick, the person starts the next episode
            self._ended = v
        self._from_thread({"type": "event", "event": "check", "text": v.describe(self.checks.needed),
                           "hfa": v.hfa, "succeeded": v.succeeded, "why": v.why,
                           "checks": v.count.to_json(self.checks.needed), "next_in": after})

    def _on_event(self, event: SessionEvent) -> None:
        msg = self._event_message(event)
        if msg is not None:
            self._events += 1
            self._from_thread(msg)

    def _event_message(self, event: SessionEvent) -> dict[str, Any] | None:
        s = self.session
        if isinstance(event, ExamplesRecorded):
            return {"type": "event", "event": "recorded", "text": event.describe(),
                    "ids": [e.id for e in event.examples]}
        if isinstance(event, ExamplesChanged):
            # The same words as the reply to the command that caused it, so the page says it once.
            if event.status is ExampleStatus.UNLEARNED or event.why == "restored after unlearning":
                n = len(event.ids)
                what = f"{n} example{'s' if n != 1 else ''}"
                text = (f"unlearned {what}: {event.why}" if event.status is ExampleStatus.UNLEARNED
                        else f"restored {what} after unlearning")
                return {"type": "event", "event": "examples", "text": text, "ids": list(event.ids),
                        "status": event.status.value}
            verb = {"undo": "undid", "redo": "redid"}.get(event.why, "deleted")
            text = verb
            with contextlib.suppress(HitabError):
                rows = [s.project.example(i) for i in event.ids]
                if verb == "deleted":
                    e = rows[0]
                    text = f"deleted example #{e.id} ({e.from_state} → {e.to_state})"
                else:
                    text = f"{verb} " + _pair_text([r.with_status(ExampleStatus.ACTIVE) for r in rows], verb="")
            return {"type": "event", "event": "examples", "text": text, "ids": list(event.ids),
                    "status": event.status.value}
        if isinstance(event, ModeChanged):
            text = ("testing: the learned HFA runs on its own" if event.mode is Mode.TESTING
                    else "training: choose its states")
            return {"type": "event", "event": "mode", "mode": event.mode.value, "text": text}
        if isinstance(event, Learned):
            r = event.report
            return {"type": "event", "event": "learned", "text": r.summary(), "hfa": r.hfa,
                    "learned": list(r.learned), "staying": list(r.staying)}
        if isinstance(event, EpisodeReset):
            self._scene = frames.scene(s.world)
            self._from_thread({"type": "scene", "scene": self._scene, "lesson": self._world_lesson})
            seed = "" if event.seed is None else f" (seed {event.seed})"
            return {"type": "event", "event": "reset", "text": f"episode {event.episode}{seed}"}
        if isinstance(event, Saved):
            params = f"({', '.join(event.parameters)})" if event.parameters else ""
            return {"type": "event", "event": "saved", "text": f"saved {event.name}{params} to the library",
                    "name": event.name}
        if isinstance(event, FlagRaised) and event.level == 0:
            return {"type": "event", "event": "flag", "text": f"{event.hfa} raised {event.flag.name.lower()}",
                    "tick": event.tick}
        if isinstance(event, StateChanged):
            return None  # frames carry every agent's state
        return None

    # ------------------------------------------------------------------ pages

    def connect(self, ws: WebSocket) -> Page:
        peer = Peer(self._next_peer)
        self._next_peer += 1
        page = Page(ws, peer)
        self._pages[peer.id] = page
        return page

    def disconnect(self, page: Page) -> None:
        page.closed = True
        page.wake.set()
        self._pages.pop(page.peer.id, None)
        if self.driver == page.peer.id:
            self.driver = None
            self._control_changed()

    @property
    def pages(self) -> int:
        return len(self._pages)

    def _control_changed(self) -> None:
        for p in self._pages.values():
            if p.peer.phase is not Phase.NEW:
                p.send({"type": "control", "you_drive": p.peer.phase is Phase.DRIVING,
                        "driver": self.driver is not None})

    def _take(self, page: Page, force: bool) -> None:
        if self.driver is not None and self.driver != page.peer.id:
            if not force:
                raise ProtocolError("expected no other page driving, got one: send take_control with force to take over",
                                    cmd="take_control")
            old = self._pages.get(self.driver)
            if old is not None:
                old.peer.phase = Phase.WATCHING
                old.send({"type": "event", "event": "control", "text": "another page took control; you are watching"})
        self.driver = page.peer.id
        page.peer.phase = Phase.DRIVING
        self._control_changed()

    async def handle(self, page: Page, raw: str | bytes) -> None:
        """Answer one message from ``page``."""
        try:
            cmd = parse(raw)
            page.peer.check(cmd)
        except ProtocolError as e:
            page.send(error_reply(e))
            return
        name, mid = cmd.cmd, cmd.id
        base: dict[str, Any] = {"type": "ok", "cmd": name} | ({"id": mid} if mid is not None else {})
        try:
            if isinstance(cmd, P.Hello):
                page.peer.phase = Phase.WATCHING
                page.peer.client = cmd.client
                if cmd.drive and self.driver is None:
                    self.driver = page.peer.id
                    page.peer.phase = Phase.DRIVING
                page.send({**base, "type": "welcome", "protocol": PROTOCOL_VERSION, "peer": page.peer.id,
                           "you_drive": page.peer.phase is Phase.DRIVING, "driver": self.driver is not None,
                           "scene": self._scene, "info": self.info(), "max_message": MAX_MESSAGE_BYTES,
                           "page": frames.page_facts()})
                self._control_changed()
                page.send_frame(self._last_frame)
                return
            if name == "ping":
                page.send({**base, "type": "pong"})
                return
            if isinstance(cmd, P.TakeControl):
                self._take(page, cmd.force)
                page.send(base)
                return
            if name == "release":
                page.peer.phase = Phase.WATCHING
                self.driver = None
                page.send(base)
                self._control_changed()
                return
            result, data = await self.call(self._apply, cmd)
        except ProtocolError as e:
            page.send(error_reply(e, cmd=name, id=mid))
            return
        except (HitabError, ValueError, KeyError) as e:
            page.send(error_reply(str(e).strip("'\""), cmd=name, id=mid))
            return
        except Exception as e:
            log.exception("command %s failed", name)
            page.send(error_reply(f"internal error: {type(e).__name__}: {e}", cmd=name, id=mid))
            return
        page.send({**base, **result})
        self._broadcast_frame(data)
        if name in ("pause", "resume", "speed", "step"):
            self._wakeup()

    def _apply(self, cmd: Command) -> tuple[dict[str, Any], bytes]:
        """Apply one driver command to the session (on the session's thread); the reply and a fresh frame."""
        s = self.session
        out: dict[str, Any] = {}
        before = self._events
        match cmd:
            case P.Choose(state=state):
                out["text"] = _pair_text(s.choose(state))
            case P.Correct(state=state, level=level, at_start=at_start, propose=propose):
                proposal = s.propose_level(state) if propose and level == 0 and not at_start else None
                if proposal is not None and proposal.level:
                    # The person decides where it goes; the situation waits meanwhile.
                    out["paused"] = not s.paused
                    s.pause()
                    out["text"] = f"the mistake looks like {proposal.hfa}'s: {proposal.why}"
                    out["proposal"] = proposal.to_json()
                else:
                    recorded = s.correct(state, level=level, at_start=at_start)
                    out["text"] = _pair_text(recorded)
                    # What unlearning would take out, shown beside the correction; the page's Unlearn applies it.
                    if recorded[0].id is not None:
                        out["suspects"] = views.finite(s.unlearn(recorded[0].id, apply=False).to_json())
            case P.Propose(state=state):
                proposal = s.propose_level(state)
                out["text"] = (f"correct {proposal.hfa} at level {proposal.level}: {proposal.state} ({proposal.why})"
                               if proposal.level else f"correct {proposal.hfa} itself: {proposal.why}")
                out["proposal"] = proposal.to_json()
            case P.Unlearn(correction=correction, confirm=confirm):
                rep = s.unlearn(correction, confirm=confirm or ())
                out["text"] = rep.summary()
                out["unlearn"] = views.finite(rep.to_json())
            case P.Restore(examples=examples):
                got = s.restore(examples, hfa=None if examples else s.hfa)
                out["text"] = f"restored {len(got)} unlearned example{'s' if len(got) != 1 else ''}"
                out["restored"] = got
            case P.SetMode() | P.Toggle():
                report = s.set_mode(cmd.mode) if isinstance(cmd, P.SetMode) else s.toggle()
                out["text"] = report.summary() if report is not None else "training: choose its states"
                stuck = views.untaught_hfas(s.library, s.library.requires(s.hfa)) if report is not None and s.hfa else []
                if stuck:
                    out["text"] += (f"; {', '.join(stuck)} {'has' if len(stuck) == 1 else 'have'} no learned transition"
                                    " yet and will stay in its start state: teach it first")
            case P.Undo():
                out["text"] = "undid " + _pair_text(s.undo(), verb="")
            case P.Redo():
                out["text"] = "redid " + _pair_text(s.redo(), verb="")
            case P.Pause():
                s.pause()
                out["text"] = "paused"
            case P.Resume():
                s.resume()
                out["text"] = "running"
            case P.Step(n=n):
                for _ in range(n):
                    s.step(1, force=True)
                    self.checks.after_tick()
                self.ticks += n
                out["text"] = f"stepped {n} tick{'s' if n != 1 else ''}"
            case P.Speed(tps=tps):
                self.tps = float(tps)
                out["text"] = f"{self.tps:g} ticks/s"
            case P.AutoNext(seconds=seconds):
                self.next_episode_after = seconds
                out["text"] = ("the next episode starts by itself "
                               f"{seconds:g} s after a check episode ends" if seconds is not None
                               else "the next episode starts when you press R")
            case P.Reset(seed=seed):
                seed = seed if seed is not None else self._next_seed()
                s.reset(seed)
                out["text"] = f"episode {s.episode} (seed {seed})"
                out["seed"] = seed
            case P.Select(level=level, index=index):
                was = s.hfa
                if level == 0 and s.level == 0:
                    s.select_agent(index)
                else:
                    s.select(level, index)
                who = f"coordinator {index} of level {level}" if level else f"agent {index}"
                if s.hfa is not None:
                    out["text"] = f"training {s.hfa} on {who}"
                elif was is not None:
                    out["text"] = f"{who} selected: it does not run {was}, which is no longer trained"
                else:
                    out["text"] = f"{who} selected"
            case P.UseWorld(own=own):
                out["text"] = self._switch_world(own)
            case P.NewHFA():
                self._new_hfa(cmd)
                out["text"] = f"new HFA {cmd.name}: choose its states"
            case P.Train(name=name, bindings=bindings, lesson=lesson, own_world=own_world):
                self._use_lesson(lesson or name, own_world)
                s.train(name, dict(bindings) or self._bindings_for(lesson or name))
                views.remember_level(s, name)
                out["text"] = f"training {name}"
            case P.Save(name=name, parameters=parameters):
                h = s.save(name, dict(parameters))
                views.remember_level(s, h.name)
                params = f"({', '.join(h.parameters)})" if h.parameters else ""
                out["text"] = f"saved {h.name}{params} to the library"
                out["name"] = h.name
            case P.DeleteExample(example=example):
                e = s.delete_example(example)
                out["text"] = f"deleted example #{e.id} ({e.from_state} → {e.to_state})"
            case P.SetClassifier(name=name):
                s.set_classifier(name)
                out["text"] = f"{s.hfa} learns with {name}" + (
                    ": switch to testing to relearn" if s.mode is Mode.TRAINING else "")
                if s.mode is Mode.TESTING:
                    out["text"] += "; " + s.testing().summary()
            case _:  # pragma: no cover - the connection's own commands never get here
                raise ProtocolError(f"expected a command that changes the session, got {cmd.cmd}")
        self.spread()
        # Every page hears of these events; the driving page need not show the reply's text again.
        out["events"] = self._events - before
        return out, self._frame()

    def _next_seed(self) -> int:
        self._seed += 1
        return self._seed

    def _bindings_for(self, name: str) -> dict[str, str]:
        t = self.lessons.get(name)
        return dict(t.bindings) if t is not None else {}

    def _use_lesson(self, name: str | None, own_world: bool = False) -> None:
        """Go to the level a lesson trains, and to the world it is taught in.

        A lesson's own world is entered only when asked (``own_world``: the card's "in its own world", the
        world line's button); otherwise the lesson is taught in the world shown, unless that is another
        lesson's own world, which is left for the scenario's whole world.
        """
        s = self.session
        if own_world and not self._own_world(name):
            raise HitabError(f"{name or 'this HFA'} has no world of its own here; it is taught in the scenario's world")
        t = self.lessons.get(name) if name else None
        if t is not None and (t.level or s.level):
            s.select(t.level, t.agent)
        if own_world:
            self._enter_world(name)
        elif self._world_lesson not in (None, name):
            self._enter_world(None)

    def _own_world(self, name: str | None) -> bool:
        """Whether lesson ``name`` has a world of its own to be taught in here."""
        t = self.lessons.get(name) if name else None
        return t is not None and t.make_world is not None and self.lesson_worlds

    def _enter_world(self, lesson: str | None) -> None:
        """Go on in lesson ``lesson``'s own world (None: the scenario's whole world); the HFA trained stays."""
        if lesson == self._world_lesson:
            return  # already there: the episode goes on
        t = self.lessons.get(lesson) if lesson else None
        make = t.make_world if t is not None else self.make_world
        if make is None:
            return
        seed = self._next_seed()
        world = make(seed)
        # Said on the page with the scene that follows (the number of agents before and after).
        self._world_lesson = lesson
        self.session.use_world(world, seed=seed)

    def _switch_world(self, own: bool) -> str:
        """The ``world`` command: into the trained lesson's own world, or back to the whole world."""
        s = self.session
        if own:
            if s.hfa is None or not self._own_world(s.hfa):
                what = f"{s.hfa} has" if s.hfa else "no lesson is trained, so there is"
                raise HitabError(f"{what} no world of its own here; it is taught in the scenario's world")
            self._enter_world(s.hfa)
            return f"{s.hfa}'s own world: {_agents(s.agents_runtime.n)} (Whole field goes back)"
        self._enter_world(None)
        going = f"; {s.hfa} goes on" if s.hfa else ""
        return f"the whole field: {_agents(s.agents_runtime.n)}{going}"

    def _world_facts(self) -> dict[str, Any]:
        """Which world the page shows (a lesson's own, or the whole one) and whether the trained lesson has its own."""
        s = self.session
        return {"lesson": self._world_lesson, "own": s.hfa if self._own_world(s.hfa) else None}

    def spread(self) -> None:
        """In a team, the HFA trained at a level of coordinators runs on every coordinator of that level.

        Every unit of the trained level with the trained one's role runs it (bound as the trained one is;
        the others of the level, other roles, go on with what they run) and the levels above stand idle,
        so nothing commands over it: the whole field runs what is taught, from its level down, and
        choosing another coordinator of the level goes on training the same HFA.
        """
        s = self.session
        team = s.team
        if team is None or s.level == 0 or s.hfa is None:
            return
        rt = s.runtime
        if rt.behaviour_of(s.agent) != s.hfa:
            return
        role = team.role_of(s.level, s.agent)
        peers = [u for u in range(rt.n) if u != s.agent and rt.behaviour_of(u) != s.hfa
                 and team.role_of(s.level, u) == role]
        if peers:
            team.assign(s.level, peers, s.hfa, s.bindings)
        for lv in range(s.level + 1, team.levels):
            up = team.layer(lv)
            busy = [u for u in range(up.n) if up.behaviour_of(u) not in (None, "idle")]
            if busy:
                team.assign(lv, busy, "idle")

    def test_whole_task(self) -> str | None:
        """Test the scenario's whole task on its whole world, if the project has taught it; what to say of it.

        The whole task is the curriculum's last lesson; it is taught when it and every HFA it runs has a
        learned transition. It is then trained on the unit the lesson names, in testing mode, and
        ``spread`` gives it to every unit of its level: a project left by ``hitab demo`` opens showing
        what was learned, the whole field running.
        """
        s = self.session
        if not self.scenario.curriculum or s.hfa is not None:
            return None
        t = self.scenario.curriculum[-1]
        if t.name not in s.library or views.untaught_hfas(s.library, [t.name]):
            return None
        if t.level or s.level:
            s.select(t.level, t.agent)
        s.train(t.name, dict(t.bindings))
        s.testing()
        self.spread()
        rt = s.runtime
        running = sum(rt.behaviour_of(u) == t.name for u in range(rt.n))
        where = (f"on the whole field, every coordinator of level {t.level} runs it ({running} of {rt.n})"
                 if t.level else f"on agent {s.agent}")
        self.opening = f"{t.name}, the whole task, is taught: testing it {where}"
        self._scene = frames.scene(s.world)
        self._last_frame = self._frame()
        return self.opening

    def _new_hfa(self, cmd: P.NewHFA) -> None:
        s = self.session
        states = [
            State(
                st.name, st.behaviour, _bindings(st.bindings),
                {r: (spec.behaviour, _bindings(spec.bindings)) for r, spec in st.roles.items()} or None,
            )
            for st in cmd.states
        ]
        feats = [FeatureUse(f.feature, _bindings(f.bindings)) for f in cmd.features]
        self._use_lesson(cmd.lesson, cmd.own_world)
        bindings = dict(cmd.bindings) or (self._bindings_for(cmd.lesson) if cmd.lesson else {})
        s.new_hfa(cmd.name, states, feats, parameters=list(cmd.parameters), bindings=bindings, doc=cmd.doc)
        views.remember_level(s, cmd.name)

    # ------------------------------------------------------------------ reads (HTTP)

    def info(self) -> dict[str, Any]:
        s = self.session
        return {
            "title": self.title,
            "scenario": self.scenario.name,
            "description": self.scenario.description,
            "project": self.project_path,
            "world": self._scene.get("world"),
            "agents": s.agents_runtime.n,
            "levels": s.team.levels if s.team is not None else 1,
            "classifiers": list(classifier_names()),
            "protocol": PROTOCOL_VERSION,
            "opening": self.opening,
        }

    def library_doc(self) -> dict[str, Any]:
        doc = views.library_doc(self.session, self.lessons)
        for t in doc["templates"]:  # whether its card offers to teach it in a world of its own
            t["own_world"] = self._own_world(t["name"])
        return doc

    def hfa_doc(self, name: str) -> dict[str, Any]:
        return views.hfa_doc(self.session, name)

    def examples_doc(self, hfa: str | None, state: str | None, limit: int) -> dict[str, Any]:
        return views.examples_doc(self.session, hfa, state, limit)

    def rules_doc(self, hfa: str | None, state: str) -> dict[str, Any]:
        return views.rules_doc(self.session, hfa, state)

    def env_frame_png(self) -> bytes:
        """The environment's own picture of the world now (its ``rgb_array`` frame), as PNG."""
        import io

        from PIL import Image

        w = self.session.world
        if not w.scene().picture:
            raise HitabError(f"the world {type(w).__name__} is not an environment that draws itself")
        buf = io.BytesIO()
        Image.fromarray(w.picture()).save(buf, format="PNG", compress_level=1)
        return buf.getvalue()

    def why_doc(self) -> dict[str, Any]:
        return views.why_doc(self.session)

    def team_doc(self) -> dict[str, Any]:
        return {**views.team_doc(self.session), "rev": self._team_rev()}

    def _team_rev(self) -> int:
        """The version of who is whose in the team: it changes with the team (a new world) or its membership."""
        team = self.session.team
        parents = team.parent(0).tobytes() if team is not None else b""
        if self._team_key is None or self._team_key[0] is not team or self._team_key[1] != parents:
            self._team_key = (team, parents)
            self._team_revs += 1
        return self._team_revs


def _agents(n: int) -> str:
    return f"{n} agent{'s' if n != 1 else ''}"


def _bindings(b: Mapping[str, Any]) -> dict[str, Any]:
    return {k: (Param(v.param) if hasattr(v, "param") else v) for k, v in b.items()}


def _pair_text(rows: list[Any], verb: str = "recorded") -> str:
    if not rows:
        return verb
    main = next((e for e in rows if e.kind is not ExampleKind.DEFAULT), rows[0])
    text = f"{main.from_state} → {main.to_state}"
    if main.lesson is not None:  # recorded in a sub-HFA at fault
        text += f" in {main.hfa}"
    if main.kind is ExampleKind.CORRECTION:
        text += " (correction)"
    if main.status is not ExampleStatus.ACTIVE and verb:
        text += f" ({main.status.value})"
    return f"{verb} {text}".strip()


# ----------------------------------------------------------------------------- access
