"""Renderings of HFAs as strings: text, Graphviz DOT and Mermaid. Writing files is up to the caller."""

from __future__ import annotations

from hitab.model.behaviours import FLAG_BEHAVIOURS
from hitab.model.hfa import HFA
from hitab.model.library import Library
from hitab.model.params import binding_text

__all__ = ["to_dot", "to_mermaid", "to_text"]


def _signature(lib: Library, h: HFA, state_index: int) -> str:
    s = h.states[state_index]
    return s.behaviour + binding_text(s.bindings, lib.parameters_of(s.behaviour))


def _columns(lib: Library, h: HFA) -> list[str]:
    return [f.column(lib.feature(f.feature).parameters) for f in h.features]


def _subhfas(lib: Library, h: HFA) -> list[HFA]:
    """``h`` and every HFA it runs, each once, top-down."""
    out: list[HFA] = []
    seen: set[str] = set()

    def visit(x: HFA) -> None:
        if x.name in seen:
            return
        seen.add(x.name)
        out.append(x)
        for s in x.states:
            if lib.is_hfa(s.behaviour):
                visit(lib.hfa(s.behaviour))

    visit(h)
    return out


def to_text(lib: Library, name: str, *, recursive: bool = True) -> str:
    """An indented description: parameters, states and what they run, features, transitions."""
    blocks = []
    top = lib.hfa(name)
    for h in _subhfas(lib, top) if recursive else [top]:
        head = f"HFA {h.name}" + (f"({', '.join(h.parameters)})" if h.parameters else "")
        lines = [head]
        if h.doc:
            lines.append(f"  {h.doc}")
        lines.append("  states:")
        for i, s in enumerate(h.states):
            kind = "HFA" if lib.is_hfa(s.behaviour) else ("flag" if s.behaviour in FLAG_BEHAVIOURS else "basic")
            lines.append(f"    {s.name:<14} {_signature(lib, h, i)}  [{kind}]")
        cols = _columns(lib, h)
        lines.append("  features: " + (", ".join(cols) if cols else "(none)"))
        lines.append("  transitions:")
        any_t = False
        for sname in h.state_names:
            fn = h.transitions.get(sname)
            if fn is None:
                continue
            any_t = True
            lines.append(f"    from {sname}:")
            lines.extend(f"      {line}" for line in fn.describe().splitlines())
        if not any_t:
            lines.append("    (none learned yet: every state stays)")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks) + "\n"


def _q(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(lib: Library, name: str, *, recursive: bool = True) -> str:
    """Graphviz DOT: one cluster per HFA; edges are the states each transition function can reach."""
    top = lib.hfa(name)
    out = [f"digraph {_q(name)} {{", "  rankdir=LR;", '  node [shape=box, style=rounded, fontname="Helvetica"];']
    for h in _subhfas(lib, top) if recursive else [top]:
        out.append(f"  subgraph {_q('cluster_' + h.name)} {{")
        out.append(f"    label={_q(h.name + ('(' + ', '.join(h.parameters) + ')' if h.parameters else ''))};")
        for i, s in enumerate(h.states):
            shape = ", shape=circle" if s.behaviour in FLAG_BEHAVIOURS else ""
            style = ", peripheries=2" if lib.is_hfa(s.behaviour) else ""
            label = s.name if s.name == s.behaviour else f"{s.name}\\n{_signature(lib, h, i)}"
            out.append(f"    {_q(h.name + '.' + s.name)} [label={_q(label)}{shape}{style}];")
        for src, fn in h.transitions.items():
            for t in sorted(fn.targets() - {src}):
                out.append(f"    {_q(h.name + '.' + src)} -> {_q(h.name + '.' + t)};")
        out.append("  }")
    out.append("}")
    return "\n".join(out) + "\n"


def _mid(h: str, s: str) -> str:
    return f"{h}__{s}"


def to_mermaid(lib: Library, name: str, *, recursive: bool = True) -> str:
    """A Mermaid flowchart: one subgraph per HFA."""
    top = lib.hfa(name)
    out = ["flowchart LR"]
    for h in _subhfas(lib, top) if recursive else [top]:
        out.append(f"  subgraph {h.name}")
        for i, s in enumerate(h.states):
            label = s.name if s.name == s.behaviour else f"{s.name}: {_signature(lib, h, i)}"
            label = label.replace('"', "'")
            if s.behaviour in FLAG_BEHAVIOURS:
                out.append(f'    {_mid(h.name, s.name)}(("{label}"))')
            elif lib.is_hfa(s.behaviour):
                out.append(f'    {_mid(h.name, s.name)}[["{label}"]]')
            else:
                out.append(f'    {_mid(h.name, s.name)}["{label}"]')
        for src, fn in h.transitions.items():
            for t in sorted(fn.targets() - {src}):
                out.append(f"    {_mid(h.name, src)} --> {_mid(h.name, t)}")
        out.append("  end")
    return "\n".join(out) + "\n"
