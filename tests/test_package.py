"""The shape of the Python package python/pneumatic_fmu: every module imports, the imports
between its modules (anywhere in a module, in functions too) form no cycle, and no module
imports from a layer above its own:

    core (0)  <-  masters (1)  <-  systems, tuning, platforms (2)  <-  studies (3)  <-  cli (4)

A module may import its own subpackage's modules and any lower layer; the subpackages of
layer 2 do not import each other (the studies may use the tune tool: the precision study
measures scheme 4 tuned on another plant). The command-line modules are reached only through the
``pneumatic-fmu`` command's table, so no library code sits in one.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

import pneumatic_fmu
from pneumatic_fmu.cli import COMMANDS

ROOT = Path(pneumatic_fmu.__file__).parent
# the package's first-level parts and their layers; "" is the package's own modules (cli, ...)
LAYERS = {"core": 0, "masters": 1, "systems": 2, "tuning": 2, "platforms": 2, "studies": 3, "": 4}


def _modules() -> dict[str, Path]:
    """module name -> file, for every module and package of pneumatic_fmu."""
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = ("pneumatic_fmu", *path.relative_to(ROOT).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The package's modules that ``name`` imports anywhere in its file."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module
            # ``from pkg import mod`` imports the module pkg.mod, ``from mod import x`` mod itself
            found |= {f"{module}.{a.name}" if f"{module}.{a.name}" in MODULES else module for a in node.names}
    return {m for m in found if m in MODULES and m != name}


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else ""


def test_every_part_has_a_layer():
    assert {_part(m) for m in MODULES} <= set(LAYERS)
    assert {p.name for p in ROOT.iterdir() if p.is_dir() and (p / "__init__.py").is_file()} == set(LAYERS) - {""}


@pytest.mark.parametrize("name", sorted(m for m in MODULES if not m.endswith("__main__")))
def test_module_imports(name):
    importlib.import_module(name)


def _unresolved(name: str, path: Path) -> list[str]:
    """The package modules ``name`` imports anywhere in its file (in functions too, which
    importing it does not run) that do not exist: a relative import left behind when a
    module moves fails only when that function runs."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    missing = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            modules = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                modules = [f"{base}.{node.module}" if node.module else base]
            else:
                modules = [node.module]
        else:
            continue
        missing += [m for m in modules if m.split(".")[0] == "pneumatic_fmu" and m not in MODULES]
    return missing


def test_every_import_of_the_package_names_one_of_its_modules():
    missing = {name: m for name, path in MODULES.items() if (m := _unresolved(name, path))}
    assert missing == {}


def test_no_import_cycle():
    state: dict[str, str] = {}  # "open" while on the path being explored, then "done"
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = "open"
        path.append(node)
        for nxt in sorted(GRAPH[node]):
            if state.get(nxt) == "open":
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = "done"
        return None

    for start in sorted(GRAPH):
        if start not in state:
            cycle = visit(start)
            assert cycle is None, " -> ".join(cycle)


def test_no_module_imports_from_a_layer_above_or_beside_its_own():
    wrong = [f"{a} -> {b}" for a, targets in GRAPH.items() for b in sorted(targets)
             if _part(a) != _part(b) and LAYERS[_part(b)] >= LAYERS[_part(a)]]
    assert wrong == []


def test_command_line_modules_are_imported_by_nothing_in_the_package():
    cli_modules = {module for module, _ in COMMANDS.values()}
    assert cli_modules <= set(MODULES)
    assert all(callable(importlib.import_module(m).main) for m in cli_modules)
    importers = [f"{a} -> {b}" for a, targets in GRAPH.items() for b in targets if b in cli_modules]
    assert importers == []


def test_the_graph_sees_the_imports():
    """The checks above read real edges: lazy (function-level) and relative imports included."""
    assert "pneumatic_fmu.masters.fmpy" in GRAPH["pneumatic_fmu.masters.registry"]  # inside a function
    assert "pneumatic_fmu.masters.base" in GRAPH["pneumatic_fmu.masters.fmpy"]  # from .base import
    assert "pneumatic_fmu.studies.sweep.engine" in GRAPH["pneumatic_fmu.studies.maps.stability"]
    assert {m.name for m in pkgutil.walk_packages(pneumatic_fmu.__path__, "pneumatic_fmu.")} == set(MODULES) - {
        "pneumatic_fmu"}
