"""Two rules of the house, read from the source's syntax trees: a type answers questions about itself, and a
module keeps its private names to itself."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import hitab

SRC = Path(hitab.__file__).parent
ROOTS = {"World", "TransitionClassifier", "OwnTree"}
"""The interfaces of worlds and classifiers: every class below them is a concrete world or classifier."""

SWITCHES_ON_THEIR_WAY_OUT: set[tuple[str, str]] = set()

PRIVATE_READS_ON_THEIR_WAY_OUT: set[tuple[str, str]] = set()
"""Private names still read across modules by code that is being reshaped; each entry goes with its read."""


@dataclass(frozen=True)
class Module:
    name: str
    path: Path
    tree: ast.Module

    @property
    def package(self) -> str:
        return self.name if self.path.name == "__init__.py" else self.name.rpartition(".")[0]


def _modules(root: Path = SRC, top: str = "hitab") -> dict[str, Module]:
    out = {}
    for f in sorted(root.rglob("*.py")):
        parts = [top, *f.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        name = ".".join(parts)
        out[name] = Module(name, f, ast.parse(f.read_text(encoding="utf-8")))
    return out


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _imported_from(m: Module, node: ast.ImportFrom) -> str:
    base = node.module or ""
    if node.level:
        up = m.package.split(".")[: len(m.package.split(".")) - node.level + 1]
        base = ".".join([*up, base] if base else up)
    return base


def _functions(tree: ast.AST) -> Iterator[tuple[str, ast.AST]]:
    """Every node of ``tree`` with the name of the outermost function or class it is in ("" at module level)."""
    for top in ast.iter_child_nodes(tree):
        name = top.name if isinstance(top, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef) else ""
        for node in ast.walk(top):
            yield name, node


# ----------------------------------------------------------------------------- isinstance on concrete types


def _concrete(modules: dict[str, Module]) -> dict[str, str]:
    """Every class below ``ROOTS`` (by the names its bases are written with), and the module defining it."""
    bases: dict[str, tuple[str, set[str]]] = {}
    for m in modules.values():
        for node in ast.walk(m.tree):
            if isinstance(node, ast.ClassDef):
                names = {b.attr if isinstance(b, ast.Attribute) else getattr(b, "id", "") for b in
                         (x.value if isinstance(x, ast.Subscript) else x for x in node.bases)}
                bases[node.name] = (m.name, names)
    below = set(ROOTS)
    while True:
        more = {c for c, (_, bs) in bases.items() if bs & below} - below
        if not more:
            return {c: bases[c][0] for c in below - ROOTS}
        below |= more


def _is_guard(test: ast.expr, parent: ast.AST | None) -> bool:
    """``assert isinstance(...)`` or ``if not isinstance(...): raise``: refusing a type, not choosing by it."""
    if isinstance(parent, ast.Assert) and parent.test is test:
        return True
    return (isinstance(parent, ast.UnaryOp) and isinstance(parent.op, ast.Not)
            and getattr(parent, "guard", False))


def isinstance_switches(modules: dict[str, Module]) -> list[str]:
    """Each ``isinstance``/``issubclass`` on a concrete world or classifier outside the module defining it.

    A *guard* is allowed anywhere: ``assert isinstance(world, Arena)`` or ``if not isinstance(w, Arena):
    raise ...`` refuses a world the code cannot work with (what a scenario or a basic behaviour written for
    one world does). A *switch* (any other use: ``if isinstance(w, Arena): ... else: ...``, a conditional
    expression, ``and``/``or``) chooses what to do by the concrete type; that choice belongs to the type
    itself (``World.scene``, ``TransitionClassifier.tree_data``) and is allowed only in its own module.
    """
    concrete = _concrete(modules)
    found: list[tuple[str, int, str]] = []
    for m in modules.values():
        parents: dict[ast.AST, ast.AST] = {}
        for node in ast.walk(m.tree):
            for child in ast.iter_child_nodes(node):
                parents[child] = node
            if isinstance(node, ast.If) and node.body and isinstance(node.body[-1], ast.Raise) and not node.orelse:
                node.test.guard = True  # type: ignore[attr-defined]
        for fn, node in _functions(m.tree):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in ("isinstance", "issubclass") and len(node.args) == 2):
                continue
            kinds = node.args[1].elts if isinstance(node.args[1], ast.Tuple) else [node.args[1]]
            names = [k.attr if isinstance(k, ast.Attribute) else getattr(k, "id", "") for k in kinds]
            foreign = [n for n in names if n in concrete and concrete[n] != m.name]
            if not foreign or _is_guard(node, parents.get(node)) or (m.name, fn) in SWITCHES_ON_THEIR_WAY_OUT:
                continue
            found.append((m.name, node.lineno, f"{m.name}:{node.lineno} ({fn or 'module'}): {ast.unparse(node)}"))
    return [text for _, _, text in sorted(found, key=lambda f: f[:2])]


def test_no_switch_on_a_concrete_world_or_classifier_outside_its_own_module() -> None:
    assert isinstance_switches(_modules()) == []


def test_every_switch_on_its_way_out_is_still_there() -> None:
    # When a listed switch goes, this fails: take its entry out of SWITCHES_ON_THEIR_WAY_OUT.
    modules = _modules()
    for mod, fn in SWITCHES_ON_THEIR_WAY_OUT:
        calls = [n for f, n in _functions(modules[mod].tree) if f == fn and isinstance(n, ast.Call)
                 and isinstance(n.func, ast.Name) and n.func.id == "isinstance"] if mod in modules else []
        assert calls, f"{mod}.{fn} no longer switches on classes (or has moved): remove its entry from " \
                      "SWITCHES_ON_THEIR_WAY_OUT"


# ----------------------------------------------------------------------------- private names


def private_reads(modules: dict[str, Module], *, with_allowed: bool = False) -> list[str]:
    """Each place a hitab module reads another hitab module's private name.

    A name is private when it starts with one underscore (``_x``, not ``__x__``). The rule, as the
    syntax tree can see it:

    1. ``from hitab.a import _x`` (a private function, class or variable of another module) is refused;
       so is ``from hitab.a import _m`` and ``import hitab.a._m`` (a private module) by a module outside
       the package ``hitab.a`` that holds it: a package's private modules are rooms of that package.
    2. ``from hitab.a._m import y`` likewise: only modules of ``hitab.a`` may read a private module.
    3. ``obj._x`` or ``getattr(obj, "_x")`` where ``obj`` is not ``self``, ``cls``, ``super()`` or a third
       party's module (``np._core``), and ``_x``
       is defined (a function, class, attribute or variable) in another hitab module but nowhere in this
       one: the object is another module's, and ``_x`` is its business. Names that no hitab module defines
       (a third party's) are not this rule's concern.
    """
    defined: dict[str, set[str]] = {}
    for m in modules.values():
        for node in ast.walk(m.tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                defined.setdefault(node.name, set()).add(m.name)
            elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
                defined.setdefault(node.attr, set()).add(m.name)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                defined.setdefault(node.id, set()).add(m.name)
            elif isinstance(node, ast.arg):
                defined.setdefault(node.arg, set()).add(m.name)

    def private_module(dotted: str) -> str | None:
        """The package that owns ``dotted`` if a part of it is private, else None."""
        parts = dotted.split(".")
        for i, p in enumerate(parts):
            if _private(p):
                return ".".join(parts[:i])
        return None

    def inside(m: Module, package: str) -> bool:
        return m.name == package or m.name.startswith(package + ".")

    found: list[tuple[str, int, str, str]] = []

    def outside(m: Module) -> set[str]:
        """The names this module binds to third parties' modules (``import numpy as np``)."""
        names = set()
        for node in ast.walk(m.tree):
            if isinstance(node, ast.Import):
                names |= {a.asname or a.name.partition(".")[0] for a in node.names if not a.name.startswith("hitab")}
            elif isinstance(node, ast.ImportFrom) and not _imported_from(m, node).startswith("hitab"):
                names |= {a.asname or a.name for a in node.names}
        return names

    def add(m: Module, node: ast.AST, text: str, name: str = "") -> None:
        line = getattr(node, "lineno", 0)
        found.append((m.name, line, f"{m.name}:{line}: {text}", name))

    for m in modules.values():
        foreign = outside(m)
        for node in ast.walk(m.tree):
            if isinstance(node, ast.ImportFrom):
                base = _imported_from(m, node)
                if not base.startswith("hitab"):
                    continue
                owner = private_module(base)
                if owner is not None and not inside(m, owner):
                    add(m, node, f"imports from {base}, a private module of {owner}")
                for a in node.names:
                    if not _private(a.name):
                        continue
                    if f"{base}.{a.name}" in modules:
                        if not inside(m, base):
                            add(m, node, f"imports {base}.{a.name}, a private module of {base}")
                    else:
                        add(m, node, f"imports {a.name}, a private name of {base}", a.name)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    owner = private_module(a.name)
                    if a.name.startswith("hitab") and owner is not None and not inside(m, owner):
                        add(m, node, f"imports {a.name}, a private module of {owner}")
            else:
                if isinstance(node, ast.Attribute) and _private(node.attr):
                    obj, attr = node.value, node.attr
                elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                      and node.func.id in ("getattr", "hasattr", "setattr") and len(node.args) >= 2
                      and isinstance(node.args[1], ast.Constant) and isinstance(node.args[1].value, str)
                      and _private(node.args[1].value)):
                    obj, attr = node.args[0], node.args[1].value
                else:
                    continue
                if isinstance(obj, ast.Name) and obj.id in ("self", "cls", *foreign):
                    continue
                if isinstance(obj, ast.Call) and isinstance(obj.func, ast.Name) and obj.func.id == "super":
                    continue
                owners = defined.get(attr, set())
                if owners and m.name not in owners:
                    add(m, node, f"{ast.unparse(node)} reads {attr}, private to {sorted(owners)}", attr)
    found.sort(key=lambda f: f[:2])
    return [text for mod, _, text, name in found if with_allowed or (mod, name) not in PRIVATE_READS_ON_THEIR_WAY_OUT]


def test_no_module_reads_another_modules_private_names() -> None:
    assert private_reads(_modules()) == []


def test_every_private_read_on_its_way_out_is_still_there() -> None:
    # When one goes, this fails: take its entry out of PRIVATE_READS_ON_THEIR_WAY_OUT.
    reads = private_reads(_modules(), with_allowed=True)
    for mod, name in PRIVATE_READS_ON_THEIR_WAY_OUT:
        assert any(r.startswith(f"{mod}:") and (f"imports {name}," in r or f" reads {name}," in r) for r in reads), f"{mod} no longer reads {name}: remove it from PRIVATE_READS_ON_THEIR_WAY_OUT"


# ----------------------------------------------------------------------------- the rules catch what they say


def _tree(tmp: Path, files: dict[str, str]) -> dict[str, Module]:
    for rel, text in files.items():
        p = tmp / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
    return _modules(tmp, "hitab")


def test_the_isinstance_rule_tells_a_switch_from_a_guard(tmp_path: Path) -> None:
    modules = _tree(tmp_path, {
        "__init__.py": "",
        "model.py": "class World: ...\nclass LineWorld(World): ...\n",
        "arena.py": "from hitab.model import World\nclass Arena(World): ...\n"
                    "def own(w):\n    return 1 if isinstance(w, Arena) else 0\n",
        "page.py": "from hitab.arena import Arena\nfrom hitab import model as m\n"
                   "def draw(w):\n    if isinstance(w, Arena):\n        return 1\n    return 2\n"
                   "def pick(w):\n    return isinstance(w, (int, m.LineWorld))\n"
                   "def guard(w):\n    assert isinstance(w, Arena)\n"
                   "    if not isinstance(w, Arena):\n        raise TypeError('an arena')\n"
                   "    return isinstance(w, m.World)\n",
    })
    assert isinstance_switches(modules) == [
        "hitab.page:4 (draw): isinstance(w, Arena)",
        "hitab.page:8 (pick): isinstance(w, (int, m.LineWorld))",
    ]


def test_the_private_rule_finds_each_kind_of_reach(tmp_path: Path) -> None:
    modules = _tree(tmp_path, {
        "__init__.py": "",
        "learn/__init__.py": "",
        "learn/_tree.py": "def _grow(): ...\ndef grow(): ...\n",
        "learn/c45.py": "from hitab.learn._tree import grow\nfrom hitab.learn import _tree\n"
                        "class C45:\n    def __init__(self):\n        self._est = 1\n"
                        "    def same(self, other):\n        return other._est\n",
        "export.py": "from hitab.learn._tree import grow\nfrom hitab.learn.c45 import C45\n"
                     "from hitab.learn import _tree\nimport hitab.learn._tree\n"
                     "def f(c, argv):\n    getattr(c, '_est')\n    argv._thirdparty\n    return c._est\n"
                     "import numpy as np\nnp._est\n",
        "other.py": "from hitab.learn._tree import _grow\n",
    })
    assert private_reads(modules) == [
        "hitab.export:1: imports from hitab.learn._tree, a private module of hitab.learn",
        "hitab.export:3: imports hitab.learn._tree, a private module of hitab.learn",
        "hitab.export:4: imports hitab.learn._tree, a private module of hitab.learn",
        "hitab.export:6: getattr(c, '_est') reads _est, private to ['hitab.learn.c45']",
        "hitab.export:8: c._est reads _est, private to ['hitab.learn.c45']",
        "hitab.other:1: imports from hitab.learn._tree, a private module of hitab.learn",
        "hitab.other:1: imports _grow, a private name of hitab.learn._tree",
    ]
