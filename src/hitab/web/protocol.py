"""The trainer's WebSocket protocol: the commands a page may send, their schema, and the connection's states.

Every message a page sends is one JSON object naming its command in
``"cmd"``; ``parse`` validates it against ``Command`` (a discriminated union
of pydantic models, one per command, extra fields refused) and raises
``ProtocolError`` with "expected X, got Y" when it does not fit. A message may
carry an ``"id"``; the reply echoes it.

A connection is a small state machine (``Peer``)::

    new ──hello──▶ watching ──take_control──▶ driving
                      ▲                          │
                      └────────release───────────┘   (or another page takes control)

A page says ``hello`` first; watching pages may only ``ping`` and
``take_control``; only the driving page may change the session. Replies are
``{"type": "ok", "cmd": ..., "id": ...}`` or
``{"type": "error", "cmd": ..., "id": ..., "error": "..."}``; after an error
the connection and the session go on.
"""

from __future__ import annotations

import json
from enum import Enum
from typing import Annotated, Any, Literal, get_args

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from hitab.errors import HitabError

__all__ = [
    "COMMANDS",
    "DRIVER_COMMANDS",
    "MAX_MESSAGE_BYTES",
    "PROTOCOL_VERSION",
    "TRANSPORT_MAX_BYTES",
    "Command",
    "Peer",
    "Phase",
    "ProtocolError",
    "error_reply",
    "parse",
]

PROTOCOL_VERSION = 1
MAX_MESSAGE_BYTES = 64 * 1024
"""The largest message a page may send; bigger ones get an error reply (the transport cuts off at 1 MiB)."""
TRANSPORT_MAX_BYTES = 1024 * 1024
"""Uvicorn closes a WebSocket whose message exceeds this; smaller oversized messages get an error reply."""

Name = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$")]
TargetName = Annotated[str, Field(min_length=1, max_length=100)]


class ProtocolError(HitabError):
    """A message that does not fit the protocol or the connection's state; the reply names the problem."""

    def __init__(self, message: str, *, cmd: str | None = None, id: int | None = None) -> None:
        super().__init__(message)
        self.cmd = cmd
        self.id = id


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    id: int | None = None


class ParamRef(BaseModel):
    """A binding to a parameter of the HFA being defined: ``{"param": "T"}`` (a plain string is a target)."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    param: Name


Binding = TargetName | ParamRef
Bindings = Annotated[dict[Name, Binding], Field(max_length=16)]


class RoleSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    behaviour: Name
    bindings: Bindings = {}


class StateSpec(BaseModel):
    """A state of a new HFA: its name and the library behaviour it runs, with that behaviour's bindings."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    name: Name
    behaviour: Name | None = None
    bindings: Bindings = {}
    roles: Annotated[dict[Name, RoleSpec], Field(max_length=16)] = {}


class FeatureSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    feature: Name
    bindings: Bindings = {}


class Hello(_Message):
    """The first message of every page: the protocol it speaks, and whether it wants to drive."""

    cmd: Literal["hello"]
    protocol: int = PROTOCOL_VERSION
    client: Annotated[str, Field(max_length=100)] = "page"
    drive: bool = False
    """Take control at once if no page is driving."""


class Ping(_Message):
    cmd: Literal["ping"]


class TakeControl(_Message):
    cmd: Literal["take_control"]
    force: bool = False
    """Take control even from another page (it is told and goes on watching)."""


class Release(_Message):
    cmd: Literal["release"]


class Choose(_Message):
    cmd: Literal["choose"]
    state: Name


class Correct(_Message):
    """While testing: correct the trained agent, at ``level`` of its stack (0: the HFA trained; 1: the sub-HFA its
    state runs; ...), where ``state`` is a state of the HFA at that level; ``at_start``: correct how it started.

    With ``propose`` (a key pressed for the trained HFA), a correction whose fault is a sub-HFA's is not
    recorded: the world pauses and the reply carries the proposal (``Propose``) for the person to decide."""

    cmd: Literal["correct"]
    state: Name
    level: Annotated[int, Field(ge=0, le=32)] = 0
    at_start: bool = False
    propose: bool = False


class Propose(_Message):
    """Which level a correction to ``state`` (a state of the trained HFA) belongs to, and why; nothing is recorded."""

    cmd: Literal["propose"]
    state: Name


class SetMode(_Message):
    cmd: Literal["mode"]
    mode: Literal["training", "testing"]


class Toggle(_Message):
    cmd: Literal["toggle"]


class Undo(_Message):
    cmd: Literal["undo"]


class Redo(_Message):
    cmd: Literal["redo"]


class Pause(_Message):
    cmd: Literal["pause"]


class Resume(_Message):
    cmd: Literal["resume"]


class Step(_Message):
    cmd: Literal["step"]
    n: Annotated[int, Field(ge=1, le=1000)] = 1


class Speed(_Message):
    cmd: Literal["speed"]
    tps: Annotated[float, Field(ge=0.5, le=1000)]
    """Ticks per second."""


class AutoNext(_Message):
    """After a check episode ends, start the next episode by itself ``seconds`` later (None: never; R does)."""

    cmd: Literal["auto_next"]
    seconds: Annotated[float, Field(ge=0, le=60)] | None


class Reset(_Message):
    cmd: Literal["reset"]
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] | None = None


class UseWorld(_Message):
    """Teach in the trained lesson's own world (``own``) or in the scenario's whole world; the HFA trained stays."""

    cmd: Literal["world"]
    own: bool


class Select(_Message):
    """Train agent ``index`` of ``level`` (0: the world's agents, 1 and up: coordinators)."""

    cmd: Literal["select"]
    level: Annotated[int, Field(ge=0, le=32)] = 0
    index: Annotated[int, Field(ge=0)]


class NewHFA(_Message):
    cmd: Literal["new_hfa"]
    name: Name
    states: Annotated[list[StateSpec], Field(min_length=1, max_length=32)]
    features: Annotated[list[FeatureSpec], Field(max_length=64)] = []
    parameters: Annotated[list[Name], Field(max_length=16)] = []
    bindings: Annotated[dict[Name, TargetName], Field(max_length=16)] = {}
    doc: Annotated[str, Field(max_length=2000)] = ""
    lesson: Name | None = None
    """The scenario lesson this HFA comes from (its level, its bindings)."""
    own_world: bool = False
    """Teach it in the lesson's own world (it must have one); else in the world shown, or the whole world
    when the world shown is another lesson's own."""


class Train(_Message):
    cmd: Literal["train"]
    name: Name
    bindings: Annotated[dict[Name, TargetName], Field(max_length=16)] = {}
    lesson: Name | None = None
    own_world: bool = False
    """As ``NewHFA.own_world``."""


class Save(_Message):
    cmd: Literal["save"]
    name: Name | None = None
    parameters: Annotated[dict[TargetName, Name], Field(max_length=16)] = {}
    """Targets the HFA is bound to, each turned into a new parameter: ``{"ball": "T"}``."""


class DeleteExample(_Message):
    cmd: Literal["delete_example"]
    example: Annotated[int, Field(ge=1)]


class SetClassifier(_Message):
    cmd: Literal["classifier"]
    name: Name
    """A registered classifier (``c45``, ``oc1``, ``hmm`` …) to learn the trained HFA with."""


class Unlearn(_Message):
    """Unlearn what a correction blames (default: the trained HFA's latest correction)."""

    cmd: Literal["unlearn"]
    correction: Annotated[int, Field(ge=1)] | None = None
    confirm: Annotated[list[Annotated[int, Field(ge=1)]], Field(max_length=1000)] | None = None
    """Examples the person confirms to take out: legitimate exceptions the evidence alone keeps."""


class Restore(_Message):
    """Bring back every unlearned example of the trained HFA (or of the given ids)."""

    cmd: Literal["restore"]
    examples: Annotated[list[Annotated[int, Field(ge=1)]], Field(max_length=1000)] | None = None


_MODELS: tuple[type[_Message], ...] = (
    Hello, Ping, TakeControl, Release, Choose, Correct, Propose, SetMode, Toggle, Undo, Redo, Pause, Resume,
    Step, Speed, AutoNext, Reset, UseWorld, Select, NewHFA, Train, Save, DeleteExample, SetClassifier, Unlearn, Restore,
)
_BY_CMD: dict[str, type[_Message]] = {get_args(m.model_fields["cmd"].annotation)[0]: m for m in _MODELS}

Command = Annotated[
    Hello | Ping | TakeControl | Release | Choose | Correct | Propose | SetMode | Toggle | Undo | Redo | Pause
    | Resume | Step | Speed | AutoNext | Reset | UseWorld | Select | NewHFA | Train | Save | DeleteExample | SetClassifier
    | Unlearn | Restore,
    Field(discriminator="cmd"),
]
_ADAPTER: TypeAdapter[Command] = TypeAdapter(Command)

COMMANDS: tuple[str, ...] = tuple(_BY_CMD)
DRIVER_COMMANDS = frozenset(COMMANDS) - {"hello", "ping", "take_control", "release"}
"""The commands that change the session: only the driving page may send them."""


def _type_name(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


_UNION_TAGS = {"constrained-str", "str", "ParamRef", "function-after"}


def _explain(cmd: str, err: ValidationError) -> str:
    """The first validation error as "cmd: field 'x' expected ..., got ..."."""
    first = err.errors(include_url=False)[0]
    raw_loc = [str(p) for p in first["loc"]]
    in_union = any(p in _UNION_TAGS for p in raw_loc)
    loc = [p for p in raw_loc if p not in _UNION_TAGS]
    if loc and loc[0] == cmd:
        loc = loc[1:]
    where = ".".join(loc)
    kind = first["type"]
    got = first.get("input")
    shown = json.dumps(got)[:60] if not isinstance(got, dict | list) else _type_name(got)
    if kind == "missing":
        return f"{cmd}: expected a field '{where}', got none"
    if kind == "extra_forbidden":
        return f"{cmd}: expected no field '{where}', got one (the fields of {cmd} are {', '.join(_fields(cmd))})"
    if in_union:
        return f"{cmd}: field '{where}' expected a target name or {{\"param\": NAME}}, got {shown}"
    if kind == "string_pattern_mismatch":
        return f"{cmd}: field '{where}' expected a name (letters, digits, _ and -, not starting with a digit), got {shown}"
    msg = first["msg"]
    msg = (msg[:1].lower() + msg[1:]).removeprefix("input should be ")
    if kind in ("greater_than_equal", "less_than_equal", "greater_than", "less_than"):
        msg = "a number " + msg
    return f"{cmd}: field '{where}' expected {msg}, got {shown}"


def _fields(cmd: str) -> list[str]:
    return [f for f in _BY_CMD[cmd].model_fields if f != "cmd"]


def parse(raw: str | bytes) -> Command:
    """One message from a page as a command; ``ProtocolError`` naming what was expected and what came."""
    size = len(raw.encode("utf-8") if isinstance(raw, str) else raw)
    if size > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"expected a message of at most {MAX_MESSAGE_BYTES} bytes, got {size} bytes")
    if isinstance(raw, bytes):
        raise ProtocolError("expected a JSON text message, got a binary one")
    try:
        doc = json.loads(raw)
    except json.JSONDecodeError as e:
        raise ProtocolError(f"expected JSON, got malformed text: {e.msg} at line {e.lineno} column {e.colno}") from None
    except RecursionError:
        raise ProtocolError("expected a JSON command, got arrays or objects nested too deep to read") from None
    if not isinstance(doc, dict):
        raise ProtocolError(f"expected a JSON object with a 'cmd' field, got {_type_name(doc)}")
    mid = doc.get("id")
    mid = mid if isinstance(mid, int) and not isinstance(mid, bool) else None
    cmd = doc.get("cmd")
    if cmd is None:
        raise ProtocolError("expected a 'cmd' field naming the command, got none", id=mid)
    if not isinstance(cmd, str):
        raise ProtocolError(f"expected 'cmd' to be a command name, got {_type_name(cmd)}", id=mid)
    if cmd not in COMMANDS:
        raise ProtocolError(f"expected a command ({', '.join(COMMANDS)}), got unknown command {cmd[:40]!r}",
                            cmd=cmd[:40], id=mid)
    try:
        return _ADAPTER.validate_python(doc)
    except ValidationError as e:
        raise ProtocolError(_explain(cmd, e), cmd=cmd, id=mid) from None
    except RecursionError:
        raise ProtocolError(f"{cmd}: expected its fields, got values nested too deep to read", cmd=cmd, id=mid) from None


def error_reply(error: ProtocolError | str, *, cmd: str | None = None, id: int | None = None) -> dict[str, Any]:
    """The reply to a message that failed: ``{"type": "error", "error": ...}`` with its command and id."""
    if isinstance(error, ProtocolError):
        cmd = error.cmd if cmd is None else cmd
        id = error.id if id is None else id
    out: dict[str, Any] = {"type": "error", "error": str(error)}
    if cmd is not None:
        out["cmd"] = cmd
    if id is not None:
        out["id"] = id
    return out


class Phase(str, Enum):
    """Where a connection is in the protocol."""

    NEW = "new"
    """Connected; must say hello."""
    WATCHING = "watching"
    """Receives frames and events; may take control."""
    DRIVING = "driving"
    """The one page whose commands change the session."""


class Peer:
    """One page's connection state; ``check`` refuses a command that does not fit it (no I/O here)."""

    def __init__(self, id: int) -> None:
        self.id = id
        self.phase = Phase.NEW
        self.client = ""

    def check(self, command: Command) -> None:
        cmd = command.cmd
        if self.phase is Phase.NEW:
            if cmd != "hello":
                raise ProtocolError(f"expected hello first, got {cmd}", cmd=cmd, id=command.id)
            if command.protocol != PROTOCOL_VERSION:  # type: ignore[union-attr]
                raise ProtocolError(
                    f"expected protocol {PROTOCOL_VERSION}, got {command.protocol}",  # type: ignore[union-attr]
                    cmd=cmd, id=command.id,
                )
            return
        if cmd == "hello":
            raise ProtocolError("expected a command, got a second hello (this page already said hello)",
                                cmd=cmd, id=command.id)
        if cmd == "release" and self.phase is not Phase.DRIVING:
            raise ProtocolError("expected take_control before release, got release (this page is not driving)",
                                cmd=cmd, id=command.id)
        if cmd in DRIVER_COMMANDS and self.phase is not Phase.DRIVING:
            raise ProtocolError(
                f"expected take_control first, got {cmd} (only the driving page may change the session; "
                "this page is watching)", cmd=cmd, id=command.id,
            )
