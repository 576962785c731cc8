"""Architecture of the ctgen package (docs/contracts.md, "Stages"): stages import downwards
only, there are no import circles, and no library module imports the command line."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import grimp
import pytest
from conftest import REPO

ROOT = "ctgen"
COMMANDS = "ctgen.commands"
#: Entry points, the only modules besides the command line's own allowed to import it.
ENTRY_POINTS = {"ctgen.__main__"}
#: The package has ~60 modules; far fewer means grimp analysed something else (a stale
#: install, a wrong package), and every check below would pass vacuously.
MINIMUM_MODULES = 40


def _in_package(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


@pytest.fixture(scope="module")
def graph():
    graph = grimp.build_graph(ROOT, cache_dir=None)
    assert len(graph.modules) >= MINIMUM_MODULES, sorted(graph.modules)
    assert "ctgen.codegen.pipeline" in graph.modules
    return graph


def strongly_connected_components(edges: dict[str, set[str]]) -> list[set[str]]:
    """Tarjan's algorithm, iterative (no recursion limit): the SCCs of a directed graph."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[set[str]] = []
    counter = 0
    nodes = set(edges) | {t for targets in edges.values() for t in targets}
    for start in sorted(nodes):
        if start in index:
            continue
        work = [(start, iter(sorted(edges.get(start, ()))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, successors = work[-1]
            advanced = False
            for succ in successors:
                if succ not in index:
                    index[succ] = low[succ] = counter
                    counter += 1
                    stack.append(succ)
                    on_stack.add(succ)
                    work.append((succ, iter(sorted(edges.get(succ, ())))))
                    advanced = True
                    break
                if succ in on_stack:
                    low[node] = min(low[node], index[succ])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                components.append(component)
    return components


def test_strongly_connected_components_finds_a_known_cycle():
    # The helper itself, on a graph worked by hand: a -> b -> c -> a is one circle,
    # d -> a and e (isolated, only a target) are components of their own.
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a", "e"}}
    components = sorted(map(sorted, strongly_connected_components(edges)))
    assert components == [["a", "b", "c"], ["d"], ["e"]]
    assert sorted(map(sorted, strongly_connected_components({"x": {"x"}, "y": set()}))) == [["x"], ["y"]]


def test_import_linter_contracts_are_kept():
    # Check (a): import-linter's contracts from pyproject.toml ("Stages import downwards
    # only", the layers; "The command line is imported by nothing but ...", forbidden),
    # run by the venv's lint-imports CLI; the config file is a positional argument
    # (``--config`` is deprecated in import-linter 2.x); no cache, so nothing stale.
    contracts = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    assert len(contracts) >= 2
    lint_imports = Path(sys.executable).parent / "lint-imports"
    done = subprocess.run([str(lint_imports), "pyproject.toml", "--no-cache", "--no-logo"],
                          cwd=REPO, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"Contracts: {len(contracts)} kept, 0 broken." in done.stdout, done.stdout
    for contract in contracts:
        assert f"{contract['name']} KEPT" in done.stdout, done.stdout


def test_no_import_cycles_between_modules(graph):
    # Check (b): the module graph without the root package and without a package's
    # __init__ importing its own sub-modules (parent -> child, how a package re-exports)
    # has only one-module strongly connected components: no import circles.
    edges = {}
    for importer in graph.modules:
        if importer == ROOT:
            continue
        edges[importer] = {imported for imported in graph.find_modules_directly_imported_by(importer)
                           if imported != ROOT and not imported.startswith(importer + ".")}
    assert sum(len(targets) for targets in edges.values()) > len(edges)  # a real graph, not an empty one
    circles = [sorted(c) for c in strongly_connected_components(edges) if len(c) > 1]
    assert circles == []


def test_nothing_outside_the_command_line_imports_it(graph):
    # Check (c): no module outside ctgen.commands (but the entry point ctgen.__main__)
    # imports any module of ctgen.commands, directly or through a chain of imports.
    command_modules = sorted(m for m in graph.modules if _in_package(m, COMMANDS))
    assert len(command_modules) > 1
    # The check can see a chain: the entry point does import the command line.
    assert graph.chain_exists("ctgen.__main__", COMMANDS)
    offenders = []
    for importer in sorted(graph.modules):
        if _in_package(importer, COMMANDS) or importer in ENTRY_POINTS:
            continue
        for target in command_modules:
            chain = graph.find_shortest_chain(importer, target)
            if chain is not None:
                offenders.append(" -> ".join(chain))
    assert offenders == []
