"""The package's structure: no import cycles, Exudyn only in the build modules, no module made callable."""
from __future__ import annotations

import ast
import random
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "urva_exudyn"
#: the only modules that may import Exudyn: they build and solve the MainSystem, and the viewer replays it
EXUDYN_MODULES = {"urva_exudyn.track", "urva_exudyn.vehicle_build", "urva_exudyn.vehicle_graphics",
                  "urva_exudyn.contact", "urva_exudyn.passby", "urva_exudyn.viewer"}


def module_names() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def imports_of(name: str) -> set[str]:
    """Every urva_exudyn module that ``name`` imports, at module level or inside a function."""
    path = PACKAGE.parent / (name.replace(".", "/") + ("/__init__.py" if (PACKAGE.parent / name.replace(".", "/")).is_dir() else ".py"))
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    known = set(module_names())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name in known}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target in known:
                found.add(target)
            for alias in node.names:        # from . import soil / from .soil import propagate
                if f"{target}.{alias.name}" in known:
                    found.add(f"{target}.{alias.name}")
    found.discard(name)
    return found


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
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
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_has_no_cycle():
    graph = {}
    for name in module_names():
        # a package's __init__ re-exporting its own submodules is not a cycle of concerns
        graph[name] = {m for m in imports_of(name) if not (name in m and m.startswith(name + "."))}
        graph[name] |= set()
    for name, targets in graph.items():   # importing a submodule imports its package first
        parent = name.rpartition(".")[0]
        if parent and parent != "urva_exudyn" and parent in graph and name not in graph[parent]:
            targets.add(parent)
    assert cycles(graph) == []


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_module_imports_alone_in_a_random_order(seed):
    names = module_names()
    random.Random(seed).shuffle(names)
    code = "import importlib, sys\nfor n in sys.argv[1:]:\n    importlib.import_module(n)\n"
    done = subprocess.run([sys.executable, "-c", code, *names], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]


def test_only_the_build_modules_import_exudyn():
    users = set()
    for name in module_names():
        path = PACKAGE.parent / (name.replace(".", "/") + ".py")
        if not path.is_file():
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "exudyn" for a in node.names):
                users.add(name)
            if isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").split(".")[0] == "exudyn":
                users.add(name)
    assert users <= EXUDYN_MODULES, sorted(users - EXUDYN_MODULES)


def test_no_module_is_made_callable():
    for path in PACKAGE.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "__class__ =" not in text and "types.ModuleType" not in text, path
    import urva_exudyn
    assert callable(urva_exudyn.sweep) and callable(urva_exudyn.diagnose)
    assert urva_exudyn.sweep.__module__ == "urva_exudyn.sweeps.runner"
    assert urva_exudyn.diagnose.__module__ == "urva_exudyn.diagnosis.report"


def test_public_names_survive_importing_every_module():
    """No submodule shares a name with a top-level function: importing ``urva_exudyn.X`` binds the
    attribute ``X`` of the package to the module, which would hide a function of that name."""
    code = ("import importlib, inspect, sys, urva_exudyn\n"
            "for n in sys.argv[1:]:\n    importlib.import_module(n)\n"
            "bad = [n for n in urva_exudyn.__all__ if inspect.ismodule(getattr(urva_exudyn, n))]\n"
            "print(bad)\nsys.exit(1 if bad else 0)\n")
    done = subprocess.run([sys.executable, "-c", code, *module_names()], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr[-2000:]
