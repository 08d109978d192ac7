"""The shape of the source tree: rooms small enough to read, floors that import only downward (not even in a
string), and no circle of imports between modules."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import hitab

SRC = Path(hitab.__file__).parent
MAX_LINES = 800
# Numba caches compiled code per file, so C4.5's kernels stay together in one file.
LONG_ON_PURPOSE = {"learn/_c45kernels.py"}


def _modules() -> dict[str, Path]:
    out = {}
    for f in SRC.rglob("*.py"):
        parts = ["hitab", *f.relative_to(SRC).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = f
    return out


def _load_time_imports(name: str, path: Path, modules: dict[str, Path], *, in_functions: bool = False,
                       type_checking: bool = False) -> set[str]:
    """The hitab modules ``name`` imports while it loads: every import statement not inside a function
    (nor a class body's method) and not under ``if TYPE_CHECKING:``; with ``in_functions``, the imports
    inside functions and methods too (they run later, but the dependency is the same); with
    ``type_checking``, the imports for type checkers too."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]

    def module_of(dotted: str) -> str | None:
        while dotted and dotted not in modules:
            dotted = dotted.rpartition(".")[0]
        return dotted or None

    found: set[str] = set()

    def visit(nodes: list[ast.stmt]) -> None:
        for node in nodes:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if in_functions:
                    visit(node.body)
                continue  # runs when called, not when the module loads
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                visit(node.body if type_checking else node.orelse)
                if type_checking:
                    visit(node.orelse)
                continue
            if isinstance(node, ast.Import):
                found.update(m for a in node.names if (m := module_of(a.name)))
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, base] if base else up)
                for a in node.names:
                    m = module_of(f"{base}.{a.name}") if f"{base}.{a.name}" in modules else module_of(base)
                    if m:
                        found.add(m)
            for field in ("body", "orelse", "finalbody", "handlers"):
                inner = getattr(node, field, None)
                if isinstance(inner, list):
                    visit([n for n in inner if isinstance(n, ast.stmt)] +
                          [s for h in inner if isinstance(h, ast.ExceptHandler) for s in h.body])

    visit(ast.parse(path.read_text(encoding="utf-8")).body)
    found.discard(name)
    return {m for m in found if m.startswith("hitab")}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iteratively)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_no_source_file_is_over_800_lines_but_the_c45_kernels() -> None:
    long = {str(f.relative_to(SRC)): n for f in SRC.rglob("*.py")
            if (n := len(f.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert set(long) <= LONG_ON_PURPOSE, f"split these at their seams: {long}"


def test_no_circle_of_imports_between_hitab_modules() -> None:
    modules = _modules()
    graph = {name: _load_time_imports(name, path, modules) for name, path in modules.items()}
    assert graph["hitab.model.library"] >= {"hitab.model.hfa", "hitab.model.registry"}  # the walk sees imports
    assert _cycles(graph) == []


def test_no_circle_of_imports_counting_the_imports_inside_functions() -> None:
    # An import put off into a function hides a circle from the loader, not from the design:
    # the two modules still need each other.
    modules = _modules()
    graph = {name: _load_time_imports(name, path, modules, in_functions=True) for name, path in modules.items()}
    assert _cycles(graph) == []


def test_the_import_walk_sees_imports_inside_functions(tmp_path: Path) -> None:
    src = tmp_path / "m.py"
    src.write_text("import hitab.a\n\ndef f():\n    from hitab import b\n\nclass C:\n    def g(self):\n"
                   "        import hitab.c\n", encoding="utf-8")
    modules = {n: tmp_path / f"{n}.py" for n in ("hitab.m", "hitab.a", "hitab.b", "hitab.c")}
    assert _load_time_imports("hitab.m", src, modules) == {"hitab.a"}
    assert _load_time_imports("hitab.m", src, modules, in_functions=True) == {"hitab.a", "hitab.b", "hitab.c"}


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


# ----------------------------------------------------------------------------- floors

FLOORS = {
    # The shared vocabulary any floor may use.
    "hitab.errors": 0,
    "hitab.model": 0,
    "hitab.learn": 1, "hitab.store": 1,
    "hitab.world": 2, "hitab.team": 2, "hitab.adapters": 2,
    "hitab.scenarios": 3,
    # The package's handful of names and the table of names that moved: above what they name.
    "hitab": 3, "hitab._moved": 3,
    "hitab.teach": 4,
    "hitab.web": 5,
    "hitab.experiments": 6,
    # The hitab command's faces, experiments' included.
    "hitab.cli": 7, "hitab.__main__": 7, "hitab.web.__main__": 7,
}
"""DESIGN.md's shape of the code, bottom up: a module may use its own floor and the floors below."""

GROUP_CEILINGS = {
    "hitab.basics": "hitab.scenarios", "hitab.basics.prefixes": "hitab.scenarios",
    "hitab.transitions": "hitab.learn", "hitab.classifiers": "hitab.learn",
    "hitab.scenarios": "hitab.scenarios", "hitab.scenarios.prefixes": "hitab.scenarios",
}
"""The highest floor a plugin of each entry-point group may live on: basics come from worlds and scenarios,
transition kinds and classifiers from learning, scenarios from scenarios (never from teach or a face)."""

PYPROJECT = SRC.parents[1] / "pyproject.toml"


def floor_of(module: str) -> int | None:
    """The floor of a module: its package's (the longest entry of FLOORS it is in); None if it has none."""
    best: tuple[int, int] | None = None
    for prefix, floor in FLOORS.items():
        inside = module == prefix or (prefix != "hitab" and module.startswith(prefix + "."))
        if inside and (best is None or len(prefix) > best[0]):
            best = (len(prefix), floor)
    return None if best is None else best[1]


_DOTTED = re.compile(r"^hitab(\.[A-Za-z_][A-Za-z0-9_]*)+(:[A-Za-z_][A-Za-z0-9_.]*)?$")


def _string_imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The hitab modules a file names in a string as a whole (``"hitab.world.basics"``, ``"hitab.x:obj"``):
    what ``import_module``, a registry's provider table or an entry point would import. Docstrings and
    sentences that mention a module in passing are not imports."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    # An entry-point group's name (group="hitab.scenarios") names where plugins are listed, not a module.
    groups = {id(k.value) for n in ast.walk(tree) if isinstance(n, ast.Call) for k in n.keywords
              if k.arg in ("group", "prefixes")}
    found = set()
    for node in ast.walk(tree):
        if id(node) in groups:
            continue
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and _DOTTED.match(node.value):
            module = node.value.partition(":")[0]
            if module in modules:
                found.add(module)
    return found


def _graph(*, type_checking: bool) -> dict[str, set[str]]:
    """Every module's hitab imports: at load time, in functions, carried in strings, and, with
    ``type_checking``, those for type checkers only."""
    modules = _modules()
    return {name: _load_time_imports(name, path, modules, in_functions=True, type_checking=type_checking)
            | _string_imports(path, modules) for name, path in modules.items()}


def _upward(graph: dict[str, set[str]]) -> list[str]:
    out = []
    for name, targets in sorted(graph.items()):
        mine = floor_of(name)
        for t in sorted(targets):
            theirs = floor_of(t)
            if mine is not None and theirs is not None and theirs > mine:
                out.append(f"{name} (floor {mine}) -> {t} (floor {theirs})")
    return out


def _entry_points() -> dict[str, dict[str, str]]:
    doc = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))
    groups = doc.get("project", {}).get("entry-points", {})
    return {g: dict(eps) for g, eps in groups.items() if g.startswith("hitab.")}


def test_every_module_has_a_floor() -> None:
    missing = sorted(m for m in _modules() if floor_of(m) is None)
    assert missing == [], f"give these a floor in FLOORS (DESIGN.md's shape of the code): {missing}"


def test_no_import_runs_up_a_floor_not_even_in_a_string() -> None:
    # Imports at load time, in functions, for type checking only, and carried in strings all count.
    assert _upward(_graph(type_checking=True)) == []


def test_no_circle_of_imports_counting_the_imports_carried_in_strings() -> None:
    # Types may name each other (a world's behaviours and the world they act in): a circle closed only by
    # imports for type checkers is not one the loader or the design has to untie.
    assert _cycles(_graph(type_checking=False)) == []


def test_entry_points_name_modules_of_their_groups_floors_and_objects_that_exist() -> None:
    import importlib

    groups = _entry_points()
    assert {"hitab.basics", "hitab.transitions", "hitab.classifiers", "hitab.scenarios"} <= set(groups)
    modules = _modules()
    bad = []
    for group, eps in sorted(groups.items()):
        assert group in GROUP_CEILINGS, f"entry-point group {group!r} has no ceiling in GROUP_CEILINGS"
        ceiling = FLOORS[GROUP_CEILINGS[group]]
        for name, target in sorted(eps.items()):
            module, _, attr = target.partition(":")
            assert module in modules and attr, f"{group} {name} = {target!r}: expected MODULE:OBJECT of hitab"
            floor = floor_of(module)
            assert floor is not None
            if floor > ceiling:
                bad.append(f"{group} {name} = {target} (floor {floor} > {GROUP_CEILINGS[group]}'s {ceiling})")
            obj: object = importlib.import_module(module)
            for part in attr.split("."):
                obj = getattr(obj, part)
            assert callable(obj), f"{group} {name} = {target}: not callable"
    assert bad == [], bad
    # Every group a registry reads is declared (hitab's own built-ins are found there too).
    read = {s for f in SRC.rglob("*.py") for s in re.findall(r'group="(hitab\.[a-z.]+)"', f.read_text())}
    read |= {s for f in SRC.rglob("*.py") for s in re.findall(r'prefixes="(hitab\.[a-z.]+)"', f.read_text())}
    assert read and read <= set(groups), sorted(read - set(groups))


def test_the_floor_check_sees_imports_carried_in_strings(tmp_path: Path) -> None:
    src = tmp_path / "m.py"
    src.write_text('"""Uses hitab.world.basics, in passing."""\nimport importlib\n\n'
                   'TABLE = {"arena": "hitab.world.basics", "kind": "hitab.learn.trainer:Learned.from_json"}\n\n'
                   'def f():\n    return importlib.import_module("hitab.teach")\n\n'
                   'NOTE = "see hitab.web for the page"\n', encoding="utf-8")
    modules = {n: tmp_path / f"{n}.py" for n in ("hitab.model.m", "hitab.world.basics", "hitab.learn.trainer",
                                                 "hitab.teach", "hitab.web")}
    found = _string_imports(src, modules)
    assert found == {"hitab.world.basics", "hitab.learn.trainer", "hitab.teach"}
    assert _upward({"hitab.model.m": found}) == [
        "hitab.model.m (floor 0) -> hitab.learn.trainer (floor 1)",
        "hitab.model.m (floor 0) -> hitab.teach (floor 4)",
        "hitab.model.m (floor 0) -> hitab.world.basics (floor 2)",
    ]
    assert floor_of("hitab") == 3 and floor_of("hitab.world.scenarios") == 2 and floor_of("hitab.scenarios.x") == 3
    assert floor_of("hitabx") is None
