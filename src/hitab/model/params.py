"""Parameters and their bindings: how ``goto(A)`` learns what ``A`` is."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hitab.errors import DefinitionError

__all__ = ["Binding", "Param", "Target", "as_binding", "binding_from_json", "binding_text"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
# A target is a world object ("ball") or a selector over a kind of object ("nearest(intruder)").
_TARGET = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*(\([A-Za-z_][A-Za-z0-9_\-]*\))?$")


@dataclass(frozen=True, slots=True)
class Target:
    """A parameter bound to a named world object or a selector such as ``nearest(intruder)``."""

    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _TARGET.match(self.name):
            raise DefinitionError(
                f"a target must be a name such as 'ball' or a selector such as "
                f"'nearest(intruder)'. Got {self.name!r} instead."
            )

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True, slots=True)
class Param:
    """A parameter bound to a parameter of the enclosing HFA."""

    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise DefinitionError(f"a parameter name must be an identifier. Got {self.name!r} instead.")

    def __str__(self) -> str:
        return self.name


Binding = Target | Param


def valid_name(name: object) -> bool:
    return isinstance(name, str) and bool(_NAME.match(name))


def as_binding(value: Binding | str) -> Binding:
    """A binding from its Python shorthand: a plain string is a target."""
    if isinstance(value, Target | Param):
        return value
    if isinstance(value, str):
        return Target(value)
    raise DefinitionError(f"a binding must be a Target, a Param or a target name. Got {value!r} instead.")


def binding_text(bindings: Mapping[str, Binding], order: tuple[str, ...]) -> str:
    """``(ball, A)``: the bindings in parameter order, as shown in names and renderings."""
    if not order:
        return ""
    return "(" + ", ".join(str(bindings[p]) if p in bindings else "?" for p in order) + ")"


def binding_to_json(b: Binding) -> dict[str, str]:
    return {"param": b.name} if isinstance(b, Param) else {"target": b.name}


def binding_from_json(doc: Any) -> Binding:
    """Inverse of ``binding_to_json``; raises ``DefinitionError`` (the JSON layer adds the path)."""
    if isinstance(doc, dict) and len(doc) == 1:
        ((k, v),) = doc.items()
        if k == "target" and isinstance(v, str):
            return Target(v)
        if k == "param" and isinstance(v, str):
            return Param(v)
    raise DefinitionError(f'expected {{"target": NAME}} or {{"param": NAME}}, got {doc!r}')
