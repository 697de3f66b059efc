"""The package has no import cycles, counting imports inside functions, and every module
imports on its own in a fresh interpreter."""

from __future__ import annotations

import ast
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import deliversim

PKG = Path(deliversim.__file__).resolve().parent


def module_names(root: Path = PKG) -> dict[str, Path]:
    """Dotted module name -> file, for every .py file of the package under root."""
    out = {}
    for p in sorted(root.rglob("*.py")):
        parts = list(p.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = p
    return out


def _type_checking_only(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package modules `name` imports anywhere in its file (module level or inside
    functions; `if TYPE_CHECKING:` blocks left out, they never run)."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _type_checking_only(child):
                for c in child.orelse:
                    visit(c)
                continue
            if isinstance(child, ast.Import):
                found.update(a.name for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    up = package.split(".")[: len(package.split(".")) - child.level + 1]
                    base = ".".join(up + ([base] if base else []))
                # `from pkg import sub` imports the submodule; `from mod import name` the module
                subs = {f"{base}.{a.name}" for a in child.names} & modules.keys()
                found.update(subs if len(subs) == len(child.names) else subs | {base})
            visit(child)

    visit(tree)
    return {m for m in found if m in modules and m != name}


def import_graph() -> dict[str, set[str]]:
    modules = module_names()
    return {n: imports_of(n, p, modules) for n, p in modules.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle [a, b, ..., a] of the graph, or None (depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def dfs(n: str) -> list[str] | None:
        state[n] = 1
        path.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                return path[path.index(m) :] + [m]
            if m not in state and (c := dfs(m)):
                return c
        path.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (c := dfs(n)):
            return c
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_the_graph_sees_imports_inside_functions_and_skips_type_checking(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import c\n"
        "def f():\n    from .b import g\n"
    )
    (tmp_path / "pkg" / "b.py").write_text("import pkg.a\n")
    (tmp_path / "pkg" / "c.py").write_text("")
    modules = module_names(tmp_path / "pkg")
    assert set(modules) == {"pkg", "pkg.a", "pkg.b", "pkg.c"}
    graph = {n: imports_of(n, p, modules) for n, p in modules.items()}
    assert graph["pkg.a"] == {"pkg.b"}
    assert find_cycle(graph) == ["pkg.a", "pkg.b", "pkg.a"]
    assert "deliversim.tasks.lift" in import_graph()["deliversim.cli"]  # inside _cmd_lift


def test_no_import_cycle_in_the_package():
    assert find_cycle(import_graph()) is None


# Scripts run in their own process by path, never imported through the package: OpenSim's
# bundled CasADi cannot load into a process that imported the casadi package (osim_id).
STANDALONE_SCRIPTS = {"deliversim.interop._osim_run"}


def test_every_module_imports_alone_in_a_fresh_interpreter():
    def run(name: str) -> tuple[str, int, str]:
        code = f"import {name}"
        if name in STANDALONE_SCRIPTS:  # loaded as it runs: by path, outside the package (python -P)
            code = ("import importlib.util as u; s = u.spec_from_file_location('m', " + repr(str(modules[name]))
                    + "); s.loader.exec_module(u.module_from_spec(s))")
        p = subprocess.run([sys.executable, "-P", "-c", code], capture_output=True, text=True)
        return name, p.returncode, p.stderr.strip().splitlines()[-1:]

    modules = module_names()
    with ThreadPoolExecutor(2) as pool:
        failed = [r for r in pool.map(run, sorted(modules)) if r[1] != 0]
    assert failed == []
