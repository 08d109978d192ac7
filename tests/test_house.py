"""The shape of the source tree: rooms small enough to read, and no circle of imports between modules."""

from __future__ import annotations

import ast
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


def _load_time_imports(name: str, path: Path, modules: dict[str, Path], *, in_functions: bool = False) -> set[str]:
    """The hitab modules ``name`` imports while it loads: every import statement not inside a function
    (nor a class body's method) and not under ``if TYPE_CHECKING:``; with ``in_functions``, the imports
    inside functions and methods too (they run later, but the dependency is the same)."""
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
