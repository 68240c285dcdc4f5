"""Imports run one way: no cycles, nothing upward from ``sim``, and ``import sim`` stays light.

The static checks read the AST of every module of ``sim``, ``app`` and ``worker``: every
``import`` counts, at module level or inside a function (a lazy import is still a dependency),
except those under ``if TYPE_CHECKING:``, which never run; importing a module from outside its
package also runs the package's ``__init__``, and counts as importing it.  The runtime checks
import in a fresh interpreter, so that what this test session has loaded plays no part.

``app`` and ``worker`` are held to the same rules: no cycle, and ``app`` never imports
``worker`` (it sends jobs by task name, :mod:`app.jobs`).  Inside ``app``, the rooms meet only
through what they share (``app.crud``, ``app.models``, ``app.core`` ...): the viewer imports
neither the dashboard nor the API routes, and the query layer none of the rooms that use it.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.utils.services import ROOT

PACKAGES = ("sim", "app", "worker")
#: Packages whose modules may take part in no import cycle.
ACYCLIC = ("sim", "app", "worker")
#: Packages (or modules) a package must never import, directly or lazily.
FORBIDDEN = {
    "sim": ("app", "worker"),
    "app": ("worker",),
    "app.viewer": ("app.dashboard", "app.api"),
    "app.crud": ("app.api", "app.dashboard", "app.viewer"),
    "app.api": ("app.dashboard", "app.viewer"),
}
#: What ``import sim`` must not load: the CLI's and the service's libraries.
NOT_FOR_A_LIBRARY = ("typer", "rich", "fastapi", "sqlalchemy", "celery")


def module_files() -> dict[str, Path]:
    """Dotted module name -> file, for every module of PACKAGES."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = module_files()


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _runtime_nodes(tree: ast.AST) -> Iterator[ast.AST]:
    """Every node, except the bodies of ``if TYPE_CHECKING:`` blocks."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def imported(name: str, path: Path, type_checking: bool = False) -> set[str]:
    """Names of the modules ``name`` imports (first-party ones resolved to the module itself:
    ``from sim.cli import common`` is ``sim.cli.common``, ``from sim.fit import fit`` is
    ``sim.fit``)."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    nodes = ast.walk(tree) if type_checking else _runtime_nodes(tree)
    out: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            subs = {f"{target}.{alias.name}" for alias in node.names}
            found = subs & MODULES.keys()
            out.update(found)
            if found != subs:
                out.add(target)
    return out


def with_packages(importer: str, targets: set[str]) -> set[str]:
    """``targets`` and the packages whose ``__init__`` importing them runs: importing
    ``app.dashboard.data`` from ``app.viewer`` runs ``app/dashboard/__init__.py`` first.  A
    package's own modules are not charged with it (a package that imports its modules, which
    import each other, is the usual shape, not a cycle)."""
    out = set(targets)
    for target in targets:
        parts = target.split(".")
        for i in range(1, len(parts)):
            package = ".".join(parts[:i])
            if package in MODULES and not (
                importer == package or importer.startswith(package + ".")
            ):
                out.add(package)
    return out


def graph() -> dict[str, set[str]]:
    """First-party import graph: module -> the first-party modules it imports."""
    return {
        name: {m for m in with_packages(name, imported(name, path)) if m in MODULES} - {name}
        for name, path in MODULES.items()
    }


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_cycle_finder_finds_a_cycle() -> None:
    """The check itself can fail: a → b → c → a is found, a tree is not."""
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []


def test_a_cycle_through_a_package_init_is_found() -> None:
    """a.x imports b.y, so b/__init__ runs first, and it imports b.z, which imports a.x: a cycle,
    though no two modules name each other.  b's own modules importing b.z is no cycle."""
    names = ("a", "a.x", "b", "b.y", "b.z")
    direct = {"a": set(), "a.x": {"b.y"}, "b": {"b.z"}, "b.y": {"b.z"}, "b.z": {"a.x"}}
    saved = dict(MODULES)
    MODULES.clear()
    MODULES.update(dict.fromkeys(names, ROOT))
    try:
        edges = {m: with_packages(m, t) for m, t in direct.items()}
    finally:
        MODULES.clear()
        MODULES.update(saved)
    assert edges["a.x"] == {"b.y", "b"} and edges["b.y"] == {"b.z"}
    assert cycles(edges) == [["a.x", "b", "b.y", "b.z"]]
    assert cycles({**edges, "b.z": set()}) == []


def test_import_resolution() -> None:
    """Submodules named in ``from … import`` are edges to them; other names to their module."""
    edges = graph()
    assert "sim.cli.swings" in edges["sim.cli"]
    assert "sim.models" in edges["sim.fit"]


def test_no_import_cycles() -> None:
    bad = [c for c in cycles(graph()) if any(m.split(".")[0] in ACYCLIC for m in c)]
    assert not bad, "import cycles: " + "; ".join(" ↔ ".join(c) for c in bad)


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_no_upward_imports(package: str) -> None:
    """``sim`` imports neither ``app`` nor ``worker``, and ``app`` not ``worker``, not even for
    type checking."""
    bad = sorted(
        f"{name} imports {target}"
        for name, path in MODULES.items()
        if _within(name, package)
        for target in imported(name, path, type_checking=True)
        if any(_within(target, no) for no in FORBIDDEN[package])
    )
    assert not bad, "; ".join(bad)


def loaded_after(code: str) -> set[str]:
    """Names of the modules (and their top-level packages) a fresh interpreter has loaded after
    running ``code``."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True
    )
    names = set(json.loads(out.stdout.splitlines()[-1]))
    return names | {name.split(".")[0] for name in names}


def test_import_sim_loads_no_cli_or_service_library() -> None:
    assert not loaded_after("import sim") & set(NOT_FOR_A_LIBRARY)
    # The probe can fail: the CLI does load typer.
    assert "typer" in loaded_after("import sim.cli")


def test_import_sim_is_lazy() -> None:
    """``import sim`` loads no numerics until a name is used, and a name loads only its own:
    a simulation needs none of scipy's optimisers."""
    assert not loaded_after("import sim") & {"numpy", "numba", "scipy"}
    assert "scipy.optimize" not in loaded_after("import sim; sim.simulate")
    assert "scipy.optimize" in loaded_after("import sim; sim.fit")


def test_building_the_command_line_loads_no_numerics() -> None:
    """``downswing --help`` and every command's start: the numerics load when a command runs."""
    assert not loaded_after("import sim.cli") & {"numba", "scipy"}


def test_every_public_name_resolves() -> None:
    """``__all__`` and the lazy table agree, and each name is the object its module defines."""
    import importlib

    import sim

    assert sorted(sim.__all__) == sorted(sim._EXPORTS)
    for name, module in sim._EXPORTS.items():
        assert getattr(sim, name) is getattr(importlib.import_module(module), name), name
