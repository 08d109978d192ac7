"""Standalone export: one learned behaviour as a single Python module that needs only NumPy.

``export_python(library, "servo", bindings)`` returns the source of a module
for a robot that cannot install hitab. It holds the behaviour's whole
hierarchy (every HFA it runs, with its parameters resolved to targets), its
learned C4.5 trees written out as plain ``if``/``else`` code (unknown values
go down every branch by the training cases' shares, as in hitab), hand rules
as plain conditions, and a ``Controller`` that runs hitab's tick semantics
for one agent (DESIGN.md, Semantics)::

    ctl = Controller()
    while True:
        behaviour, targets = ctl.step(readings, raised)   # readings: {"distance_to(ball)": 1.2, ...}
        raised = run_my_basic_behaviour(behaviour, targets)  # None, "done" or "failed"

``FEATURES`` lists the readings the robot must supply (each feature with its
targets), ``BEHAVIOURS`` the basic behaviours it must be able to run.
Transition functions other than C4.5 trees and hand rules (an SVM, say)
cannot be written as plain code: exporting one is refused, naming it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from hitab.errors import DefinitionError
from hitab.model.behaviours import FLAG_BEHAVIOURS, RAISING_FLAGS
from hitab.model.hfa import HFA, Rules, TransitionFunction
from hitab.model.library import Library
from hitab.model.params import Param

if TYPE_CHECKING:
    from hitab.learn.c45 import TreeData

__all__ = ["export_python"]

# A flag state's kind is the flag it raises (start: none), as the generated module's START, DONE, FAILED say.
_KIND = {name: int(b.flag) for name, b in FLAG_BEHAVIOURS.items()}
_BASIC, _CHILD = 3, 4


@dataclass
class _Node:
    id: int
    name: str
    env: dict[str, str]
    states: list[str]
    kinds: list[int]
    basic: list[int]  # index into BEHAVIOURS, -1
    child: list[int]  # node id, -1
    columns: list[str]  # resolved reading keys, "done"/"failed" for the flags
    decide: list[str | None] = field(default_factory=list)  # function names


def _key(name: str, params: tuple[str, ...], args: Mapping[str, str]) -> str:
    return name + (f"({', '.join(args[p] for p in params)})" if params else "")


class _Writer:
    def __init__(self, lib: Library) -> None:
        self.lib = lib
        self.nodes: list[_Node] = []
        self.cache: dict[tuple[str, tuple[tuple[str, str], ...]], int] = {}
        self.behaviours: list[tuple[str, dict[str, str]]] = []
        self.features: list[str] = []
        self.code: list[str] = []

    def resolve(self, wanted: tuple[str, ...], bindings: Mapping[str, Any], env: Mapping[str, str], where: str) -> dict[str, str]:
        out: dict[str, str] = {}
        for p in wanted:
            if p not in bindings:
                raise DefinitionError(f"{where}: parameter {p!r} is not bound")
            b = bindings[p]
            if isinstance(b, Param):
                if b.name not in env:
                    raise DefinitionError(f"{where}: parameter {b.name!r} needs a target; give it with bindings")
                out[p] = env[b.name]
            else:
                out[p] = str(b)
        return out

    def node(self, name: str, env: Mapping[str, str]) -> int:
        key = (name, tuple(sorted(env.items())))
        if key in self.cache:
            return self.cache[key]
        h = self.lib.hfa(name)
        missing = [p for p in h.parameters if p not in env]
        if missing:
            raise DefinitionError(f"parameters {missing} must be bound to targets to export it", hfa=name)
        nd = _Node(len(self.nodes), name, dict(env), list(h.state_names), [], [], [], [])
        self.nodes.append(nd)
        self.cache[key] = nd.id
        for s in h.states:
            b = self.lib.get(s.behaviour)
            if s.roles:
                raise DefinitionError("a coordinator's state (one behaviour per role) cannot be exported for one robot",
                                      hfa=name, state=s.name)
            args = self.resolve(tuple(getattr(b, "parameters", ())), s.bindings, env, f"HFA {name!r}, state {s.name!r}")
            if s.behaviour in FLAG_BEHAVIOURS:
                nd.kinds.append(_KIND[s.behaviour])
                nd.basic.append(-1)
                nd.child.append(-1)
            elif isinstance(b, HFA):
                nd.kinds.append(_CHILD)
                nd.basic.append(-1)
                nd.child.append(-2)  # filled below, after this node is complete
            else:
                use = (s.behaviour, args)
                if use not in self.behaviours:
                    self.behaviours.append(use)
                nd.kinds.append(_BASIC)
                nd.basic.append(self.behaviours.index(use))
                nd.child.append(-1)
        for fu in h.features:
            f = self.lib.feature(fu.feature)
            if f.builtin:
                nd.columns.append(f.name)
                continue
            args = self.resolve(f.parameters, fu.bindings, env, f"HFA {name!r}, feature {fu.feature!r}")
            k = _key(f.name, f.parameters, args)
            nd.columns.append(k)
            if k not in self.features:
                self.features.append(k)
        for i, s in enumerate(h.states):
            if nd.kinds[i] == _CHILD:
                b = self.lib.get(s.behaviour)
                args = self.resolve(tuple(getattr(b, "parameters", ())), s.bindings, env, f"HFA {name!r}, state {s.name!r}")
                nd.child[i] = self.node(s.behaviour, args)
        nd.decide = [None] * len(h.states)
        for sname, fn in h.transitions.items():
            i = h.state_names.index(sname)
            if h.states[i].behaviour in RAISING_FLAGS:
                continue
            nd.decide[i] = self.transition(nd, h, sname, fn)
        return nd.id

    # ------------------------------------------------------------------ transition functions as code

    def transition(self, nd: _Node, h: HFA, state: str, fn: TransitionFunction) -> str:
        fname = f"_t{nd.id}_{h.state_names.index(state)}"
        cols = [fu.column(self.lib.feature(fu.feature).parameters) for fu in h.features]
        head = f"def {fname}(f):\n    \"\"\"{h.name}, state {state} ({_env_text(nd.env)}): the next state's index.\"\"\"\n"
        if isinstance(fn, Rules):
            self.code.append(head + self.rules_body(fn, cols, nd, h, state))
            return fname
        from hitab.learn.trainer import LearnedTransition

        if not isinstance(fn, LearnedTransition) or (tree := fn.classifier.tree_data()) is None:
            what = fn.classifier.name if isinstance(fn, LearnedTransition) else type(fn).__name__
            raise DefinitionError(f"its transition function ({what}) cannot be written as plain code; "
                                  f"only C4.5 trees and hand rules can (relearn it with classifier 'c45')",
                                  hfa=h.name, state=state)
        missing = [c for c in fn.feature_columns if c not in cols]
        if missing:
            raise DefinitionError(f"its tree reads features {missing} the HFA lacks", hfa=h.name, state=state)
        keys = [nd.columns[cols.index(c)] for c in fn.feature_columns]
        to_state = [h.state_names.index(s) for s in fn.class_states]
        classes = [to_state[int(c)] for c in tree.classes]
        root = self.tree(fname, tree, list(fn.feature_columns))
        lines = [f"    x = [{', '.join(_reading(k) for k in keys)}]"]
        for j, kind in enumerate(tree.feature_kinds):
            if kind == "toroidal":
                lines.append(f"    x[{j}] = _reduce(x[{j}], {float(tree.periods[j] or 0.0)!r})")
        lines.append(f"    out = [0.0] * {len(classes)}")
        lines.append(f"    {root}(x, 1.0, out)")
        lines.append(f"    return {classes!r}[_first_max(out)]")
        self.code.append(head + "\n".join(lines) + "\n")
        return fname

    def tree(self, prefix: str, c: TreeData, names: list[str]) -> str:
        """The tree as one function per node, the root's name returned."""
        from hitab.learn.c45 import NODE_KINDS

        LEAF, NUM, CATS, ARC = (NODE_KINDS.index(k) for k in ("leaf", "numeric", "categorical", "arc"))
        cats = c.categories

        def fn(q: int) -> str:
            return f"{prefix}_n{q}"

        for q in range(c.kind.size - 1, -1, -1):
            k = int(c.kind[q])
            out = [f"def {fn(q)}(x, w, out):"]
            if k == LEAF:
                adds = [f"    out[{i}] += w * {float(p)!r}" for i, p in enumerate(c.proba[q]) if p != 0.0]
                out += adds or ["    pass"]
                self.code.append("\n".join(out) + "\n")
                continue
            j = int(c.feature[q])
            first, nb = int(c.first_child[q]), int(c.n_children[q])
            out.append(f"    v = x[{j}]  # {names[j]}")
            if k == NUM:
                t = float(c.threshold[q])
                out.append(f"    if v == v:\n        if v - {t!r} < SMALL or v <= {t!r}:\n            return {fn(first)}(x, w, out)")
                out.append(f"        return {fn(first + 1)}(x, w, out)")
            elif k == ARC:
                lo, width, period = float(c.lo[q]), float(c.width[q]), float(c.period[q])
                out.append(f"    if v == v:\n        if float(np.mod(v - {lo!r}, {period!r})) < {width!r}:\n"
                           f"            return {fn(first)}(x, w, out)")
                out.append(f"        return {fn(first + 1)}(x, w, out)")
            elif k == CATS:
                values = [float(v) for v in cats[j]]  # type: ignore[union-attr]
                for b, val in enumerate(values):
                    out.append(f"    if v == {val!r}:\n        return {fn(first + b)}(x, w, out)")
            else:  # pragma: no cover - the builder makes no other kind
                raise DefinitionError(f"unknown tree node kind {k}")
            out.append("    # unknown: every branch, weighted by its share of the training cases")
            for b in range(nb):
                fr = float(c.frac[first + b])
                out.append(f"    if w * {fr!r} > 0:\n        {fn(first + b)}(x, w * {fr!r}, out)")
            self.code.append("\n".join(out) + "\n")
        return fn(0)

    def rules_body(self, fn: Rules, cols: list[str], nd: _Node, h: HFA, state: str) -> str:
        idx = {s: i for i, s in enumerate(h.state_names)}

        def cond(doc: Mapping[str, Any]) -> str:
            if "all" in doc:
                parts = [cond(x) for x in doc["all"]]
                return "(" + " and ".join(parts) + ")" if parts else "True"
            if "any" in doc:
                parts = [cond(x) for x in doc["any"]]
                return "(" + " or ".join(parts) + ")" if parts else "False"
            if "not" in doc:
                return f"(not {cond(doc['not'])})"
            col = doc["feature"]
            if col not in cols:
                raise DefinitionError(f"rule reads unknown feature {col!r}", hfa=h.name, state=state)
            x = _reading(nd.columns[cols.index(col)])
            if "op" not in doc:
                return f"_truthy({x})"
            op, v = doc["op"], doc["value"]
            if op == "in":
                return f"({x} in {[float(a) for a in v]!r})"
            return f"({x} {op} {float(v)!r})"

        lines = [f"    if {cond(c)}:\n        return {idx[t]}" for c, t in fn.rules]
        fallback = idx[state] if fn.otherwise is None else idx[fn.otherwise]
        lines.append(f"    return {fallback}")
        return "\n".join(lines) + "\n"


def _reading(key: str) -> str:
    return f"f[{key!r}]"


def _env_text(env: Mapping[str, str]) -> str:
    return ", ".join(f"{k}={v}" for k, v in sorted(env.items())) or "no parameters"


_RUNTIME = '''
SMALL = 1e-6


def _first_max(p):
    """The first class beating every earlier one by more than 1e-6 (J48's rule, as hitab has it)."""
    best, out = -1.0, 0
    for c, v in enumerate(p):
        if v > best + 1e-6:
            best, out = v, c
    return out


def _reduce(v, period):
    """An angle into [-period/2, period/2)."""
    half = period / 2
    r = float(np.mod(v + half, period)) - half
    return r - period if r >= half else r


def _truthy(v):
    return v == v and v != 0


START, DONE, FAILED, BASIC, CHILD = 0, 1, 2, 3, 4
FLAGS = {None: 0, "done": 1, "failed": 2}


class Controller:
    """Runs the behaviour for one agent, one tick per ``step`` (hitab's semantics: see the module)."""

    def __init__(self):
        self.reset()

    def reset(self):
        """Back to the start: the top HFA in its start state."""
        self.node = [0]
        self.state = [0]
        self.raised = [0]
        self.top_raised = None
        """The flag the top HFA raised at the last tick it raised one: None, "done" or "failed"."""

    def stack(self):
        """(HFA, state) at every level, from the top down."""
        return [(NODES[n]["name"], NODES[n]["states"][s]) for n, s in zip(self.node, self.state)]

    def _features(self, level, f):
        nd = NODES[self.node[level]]
        row = {}
        for c in nd["columns"]:
            if c == "done":
                row[c] = float(self.raised[level] == 1)
            elif c == "failed":
                row[c] = float(self.raised[level] == 2)
            else:
                row[c] = float(f[c])
        return row

    def _stop_below(self, level):
        del self.node[level:], self.state[level:], self.raised[level:]

    def _change(self, level, new):
        nd = NODES[self.node[level]]
        self._stop_below(level + 1)
        self.raised[level] = 0
        self.state[level] = new
        kind = nd["kinds"][new]
        if kind in (DONE, FAILED):
            if level == 0:
                self.top_raised = "done" if kind == DONE else "failed"
            else:
                self.raised[level - 1] = kind
            self.state[level] = 0
        elif kind == CHILD:
            self.node.append(nd["child"][new])
            self.state.append(0)
            self.raised.append(0)

    def step(self, readings, raised=None):
        """One tick: the basic behaviour to run now and its targets.

        ``readings`` maps every name in ``FEATURES`` the current HFAs read to
        its value now; ``raised`` is the flag ("done", "failed" or None) the
        basic behaviour run since the last step raised.
        """
        if raised not in FLAGS:
            raise ValueError(f"raised must be None, 'done' or 'failed'. Got {raised!r}.")
        if raised is not None:
            self.raised[len(self.node) - 1] = FLAGS[raised]
        level = 0
        while level < len(self.node):
            nd = NODES[self.node[level]]
            s = self.state[level]
            fn = nd["decide"][s]
            if fn is not None:
                new = fn(self._features(level, readings))
                if new != s:
                    self._change(level, new)
            level += 1
        nd = NODES[self.node[-1]]
        s = self.state[-1]
        if nd["kinds"][s] != BASIC:
            return None, {}
        name, targets = BEHAVIOURS[nd["basic"][s]]
        return name, dict(targets)
'''


def export_python(library: Library, behaviour: str, bindings: Mapping[str, str] | None = None, *,
                  source: str = "") -> str:
    """The source of a NumPy-only module running ``behaviour`` (an HFA of ``library``) for one agent."""
    if not library.is_hfa(behaviour):
        raise DefinitionError(f"{behaviour!r} is not an HFA of the library; HFAs are {sorted(library.hfas)}")
    w = _Writer(library)
    w.node(behaviour, dict(bindings or {}))
    nodes = []
    for nd in w.nodes:
        nodes.append("    {" + f'"name": {nd.name!r}, "states": {nd.states!r}, "kinds": {nd.kinds!r}, '
                     f'"basic": {nd.basic!r}, "child": {nd.child!r}, "columns": {nd.columns!r}, '
                     f'"decide": [{", ".join(d or "None" for d in nd.decide)}]' + "},")
    top = library.hfa(behaviour)
    about = f"\n{top.doc}\n" if top.doc else ""
    doc = (f'"""{behaviour}: a behaviour trained with hitab, as plain code for one robot (needs only NumPy).\n'
           f"{about}\nBound to: {_env_text(dict(bindings or {}))}.{(' From ' + source + '.') if source else ''}\n\n"
           "    ctl = Controller()\n"
           "    behaviour, targets = ctl.step(readings, raised)  # each tick\n\n"
           "FEATURES: the readings ``step`` needs (feature(targets)); BEHAVIOURS: the basic behaviours it runs.\n"
           '"""\n')
    parts = [
        doc,
        "import numpy as np\n",
        f"FEATURES = {json.dumps(w.features)}\n",
        "BEHAVIOURS = [\n" + "".join(f"    ({n!r}, {dict(a)!r}),\n" for n, a in w.behaviours) + "]\n",
        _RUNTIME,
        "\n# ----------------------------------------------------------------------------- transition functions\n",
        "\n\n".join(w.code),
        "\nNODES = [\n" + "\n".join(nodes) + "\n]\n",
    ]
    text = "\n".join(parts)
    compile(text, f"<export of {behaviour}>", "exec")  # a bug here is hitab's, caught before the file is written
    return text
