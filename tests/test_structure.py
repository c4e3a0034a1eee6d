"""The package keeps its layers: no import cycles, no private names used across files,
no module over the size limit.

A newcomer reads rotoropt top to bottom (see the README's "Layout"); these checks keep
that true as the code grows. They read the source with :mod:`ast`, so they see imports
inside functions as well as at the top of a file.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "rotoropt"
MAX_LINES = 800
# Modules allowed over MAX_LINES, each with the reason (keep this empty if you can).
LONG_MODULES: dict[str, str] = {}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


MODULES = _modules()


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _resolve(name: str) -> str | None:
    """The rotoropt module that ``name`` (a module or a module attribute) lives in."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str) -> list[tuple[str, list[str], int]]:
    """(imported module, names taken from it, line) for every rotoropt import in ``module``."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _resolve(alias.name)
                if target:
                    out.append((target, [], node.lineno))
        elif isinstance(node, ast.ImportFrom):
            src = _absolute(node, module, path.name == "__init__.py")
            if not src.startswith("rotoropt"):
                continue
            for alias in node.names:
                sub = f"{src}.{alias.name}"
                if sub in MODULES:  # ``from pkg import module``
                    out.append((sub, [], node.lineno))
                else:
                    target = _resolve(src)
                    if target:
                        out.append((target, [alias.name], node.lineno))
    return out


def _graph() -> dict[str, set[str]]:
    graph = {}
    for module in MODULES:
        deps = set()
        for target, _, _ in _imports(module):
            # A package's own __init__ re-exporting its modules is not a dependency cycle,
            # and importing a parent package only runs its __init__.
            if target != module and not module.startswith(target + ".") and target != "rotoropt":
                deps.add(target)
        graph[module] = deps
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycles():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles: " + "; ".join(" ⇄ ".join(c) for c in cycles)


def test_submodules_do_not_import_the_top_level_package():
    # rotoropt/__init__.py imports the public API; a submodule that imports it back
    # closes a cycle through the whole package.
    bad = [f"{m}:{line}" for m in MODULES if m != "rotoropt" and m != "rotoropt.__main__"
           for target, names, line in _imports(m) if target == "rotoropt"]
    assert not bad, "submodules importing the top-level package: " + ", ".join(bad)


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def test_no_private_names_used_across_files():
    bad = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases: dict[str, str] = {}  # local name -> rotoropt module
        for target, names, line in _imports(module):
            if target != module:
                bad += [f"{module}:{line} imports {target}.{n}" for n in names if _private(n)]
            if _private(target.rpartition(".")[2]):
                bad.append(f"{module}:{line} imports private module {target}")
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                src = _absolute(node, module, path.name == "__init__.py")
                for alias in node.names:
                    if f"{src}.{alias.name}" in MODULES:
                        aliases[alias.asname or alias.name] = f"{src}.{alias.name}"
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in MODULES and alias.asname:
                        aliases[alias.asname] = alias.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and _private(node.attr)
                    and aliases[node.value.id] != module):
                bad.append(f"{module}:{node.lineno} uses {aliases[node.value.id]}.{node.attr}")
    assert not bad, "private names used across files:\n" + "\n".join(sorted(set(bad)))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_size(module):
    lines = MODULES[module].read_text(encoding="utf-8").count("\n")
    if module in LONG_MODULES:
        return
    assert lines <= MAX_LINES, (f"{module} has {lines} lines (limit {MAX_LINES}); split it "
                                "or list it in LONG_MODULES with the reason")


def test_checker_sees_a_cycle_and_a_private_import():
    # The checks above must be able to fail: a two-module cycle is found ...
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
    # ... and leading-underscore names are private, dunders are not.
    assert _private("_save") and not _private("__version__") and not _private("save")
