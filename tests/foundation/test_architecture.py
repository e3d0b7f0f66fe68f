"""Imports point down the layers, and no module imports itself round a loop.

The README's architecture, written once as data (:data:`MAY_IMPORT`): which of the
package's parts (a top-level package such as ``world/``, or a top-level module such as
``loop.py``) may import which. A part may import what its row names and, through them,
everything below (the rule is transitive); every part may import :data:`BASE`, the
helpers below all the layers. Imports inside a part are free, but no cycle.

The imports are read from the source with :mod:`ast`, every ``import`` and ``from ...
import`` of every module: at module level, inside functions (a function-level import that
dodges a cycle is the same dependency, hidden), and under ``TYPE_CHECKING``.

A new top-level package that is not in the table is taken as a tool at the top: it may
import any part but the entry points (:data:`ENTRY`), and only the entry points may import
it. A new part that others should build on gets its row here.

Checked by breaking it on purpose: with ``from mpcshare.scenario import Scenario`` added to
``mpcshare/world/world.py`` (the upward import this table was written to remove),
:func:`test_every_import_points_down_the_layers` fails naming that file and line, and
:func:`test_no_module_imports_itself_round_a_loop` fails naming the cycle
``mpcshare.scenario -> mpcshare.world.world -> mpcshare.scenario``; the two self-tests
below make the same breaks on the graph read from the tree, so the checker is shown to fail
every run.
"""

from __future__ import annotations

import ast
import graphlib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

import mpcshare

ROOT = Path(mpcshare.__file__).resolve().parent

#: Helpers below every layer: any part may import them (they import only each other).
BASE = frozenset({
    "mpcshare",  # the package's __init__ (its version)
    "_angles", "atomic", "errors", "inputs", "markdown", "modes", "sim_params", "targets",
    "toml_writer",  # values as TOML text (the scenario format and the sweep specs write it)
    "footprint",  # the footprint's clearance to points (deliberative and sequencer)
    "predictive_params",  # the predictive scheme's parameters (its mediator and sequencer)
    "laser_preset",  # laser presets: the [laser] table a scenario's laser.preset names
    "limitation",  # fig. 9's settings as data (its figure, studies and tests read them)
    "param_types",  # the bounded numbers (Pos, NonNeg, Frac) of every parameter dataclass
})

#: Part -> the parts directly below it that it may import (and, through them, theirs).
#: Bottom to top, as the README draws the architecture.
MAY_IMPORT: dict[str, tuple[str, ...]] = {
    # the bottom: the platform, the person, what exists and what can be sensed
    "execution": (),
    "human": ("execution",),
    "world": ("execution",),
    # the layers above them
    "deliberative": ("world", "human", "execution"),
    "safety": ("world", "human", "execution"),
    "sequencer": ("safety",),  # the predictive sequencer's memory of points (protective)
    # the file format, the schemes, one step through the layers, one run
    "schemes": (),
    "scenario": ("deliberative", "sequencer", "safety", "schemes"),
    "predictive": ("scenario",),
    "collaborative": ("predictive",),  # the predictive layers yielding to the person
    "loop": ("collaborative",),
    "runspec": ("loop",),
    "analysis": ("loop",),
    "runner": ("analysis", "runspec"),
    "assess": ("analysis", "runspec"),
    # the tools
    # (two-perception scenes are kept only if the person alone passes: a run, so runspec)
    "generate": ("scenario", "runspec"),
    "plotting": ("analysis", "runspec"),
    "sweep": ("runner", "generate"),
    "drive": ("runner",),
    "gym": ("drive",),
    # the node, its transports (a piece both transports need belongs in node/)
    "node": ("runspec", "analysis"),
    "ros": ("node",),
    "ros2": ("node",),
    # the entry points
    "bench": ("ros", "ros2", "assess", "generate", "runner", "sweep"),
    "cli": ("bench", "sweep", "drive", "gym", "generate", "assess", "plotting", "ros", "ros2"),
    "__main__": ("cli",),
}

#: The entry points: the only parts that may import a tool the table does not name yet.
ENTRY = frozenset({"bench", "cli", "__main__"})


@dataclass(frozen=True)
class Import:
    """One import statement's target, where it stands."""

    importer: str  # dotted module name
    imported: str  # dotted module name (a module or package of mpcshare)
    file: str
    line: int


def module_name(path: Path) -> str:
    """The dotted name of a file of the package."""
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


@cache
def modules() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    return {module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _target(name: str) -> str | None:
    """The package's module that an imported dotted name is (the longest known prefix)."""
    parts = name.split(".")
    while parts:
        cand = ".".join(parts)
        if cand in modules():
            return cand
        parts.pop()
    return None


def imports_of(name: str, path: Path) -> list[Import]:
    """Every import of the package's modules in one file, at any depth."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    out: list[Import] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # ``from pkg import sub`` imports the module pkg.sub when there is one
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in modules() else mod
                       for a in node.names]
        for t in targets:
            if t == "mpcshare" or t.startswith("mpcshare."):
                got = _target(t)
                if got is not None and got != name:
                    out.append(Import(name, got, str(path.relative_to(ROOT.parent)),
                                      node.lineno))
    return out


@cache
def all_imports() -> tuple[Import, ...]:
    """Every import of the package's modules in the package."""
    return tuple(i for name, path in modules().items() for i in imports_of(name, path))


def part(module: str) -> str:
    """The part a module belongs to: ``mpcshare.world.scan`` -> ``world``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "mpcshare"


@cache
def below(p: str) -> frozenset[str]:
    """Every part ``p`` may import: its row, theirs, and so on down, and the base."""
    if p in BASE:
        return BASE
    if p not in MAY_IMPORT:  # a tool not in the table yet: anything but the entry points
        return frozenset(MAY_IMPORT) - ENTRY | BASE
    out = set(BASE)
    for q in MAY_IMPORT[p]:
        out |= {q} | below(q)
    return frozenset(out)


def allowed(importer: str, imported: str) -> bool:
    """May part ``importer`` import part ``imported``?"""
    if importer == imported:
        return True
    if imported not in MAY_IMPORT and imported not in BASE:  # a new tool
        return importer in ENTRY
    return imported in below(importer)


def upward(imports: tuple[Import, ...]) -> list[str]:
    """The imports that break the table, one line each."""
    lines = [f"{i.file}:{i.line}: {part(i.importer)} imports {i.imported}"
             for i in imports if not allowed(part(i.importer), part(i.imported))]
    return list(dict.fromkeys(lines))


def cycle(imports: tuple[Import, ...]) -> list[str] | None:
    """A loop of modules that import each other, or None."""
    graph: dict[str, set[str]] = {}
    for i in imports:
        graph.setdefault(i.importer, set()).add(i.imported)
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as e:  # each node there is imported by the next
        return list(reversed(e.args[1]))
    return None


def test_the_table_has_no_loop_and_names_real_parts() -> None:
    """The rule itself runs one way (no part is below itself), and names no typo."""
    for p in MAY_IMPORT:
        assert p not in below(p), f"{p} is below itself in MAY_IMPORT"
        for q in MAY_IMPORT[p]:
            assert q in MAY_IMPORT, f"{p}'s row names {q!r}, which has no row"
    present = {part(m) for m in modules()}
    assert "world" in present and "cli" in present
    assert not BASE & set(MAY_IMPORT)


def test_every_import_points_down_the_layers() -> None:
    """No part imports one above it or beside it (what the table does not allow)."""
    bad = upward(all_imports())
    assert not bad, "imports against the layers:\n" + "\n".join(bad)


def test_no_module_imports_itself_round_a_loop() -> None:
    """No cycle of imports between modules, function-level imports included."""
    loop = cycle(all_imports())
    assert loop is None, "import cycle: " + " -> ".join(loop or [])


def test_base_imports_only_base() -> None:
    """The helpers below the layers import nothing of the layers."""
    bad = [f"{i.file}:{i.line}: {i.imported}" for i in all_imports()
           if part(i.importer) in BASE and part(i.imported) not in BASE]
    assert not bad, "base helpers importing the layers:\n" + "\n".join(bad)


@pytest.mark.parametrize(("importer", "imported"), [
    ("mpcshare.world.world", "mpcshare.scenario"),  # the world knowing the file format
    ("mpcshare.deliberative.predictive", "mpcshare.sequencer.predictive.problem"),
    ("mpcshare.execution.plant", "mpcshare.human.model"),  # beside, on the bottom floor
    ("mpcshare.loop", "mpcshare.cli"),
])
def test_an_upward_import_is_caught(importer: str, imported: str) -> None:
    """Self-test: the tree's imports plus one upward import fail the rule."""
    extra = Import(importer, imported, "added.py", 1)
    assert upward((*all_imports(), extra)) == [
        f"added.py:1: {part(importer)} imports {imported}"]


def test_a_cycle_is_caught() -> None:
    """Self-test: the tree's imports plus one back edge make a cycle that is named."""
    extra = Import("mpcshare.world.world", "mpcshare.scenario", "added.py", 1)
    loop = cycle((*all_imports(), extra))
    assert loop is not None and "mpcshare.world.world" in loop
    assert cycle((Import("a.x", "a.y", "f", 1), Import("a.y", "a.x", "f", 2))) is not None


def test_a_new_tool_package_is_tolerated_from_above_only() -> None:
    """A top-level package the table does not name is a tool: above all but the entry."""
    assert allowed("ros3", "node") and allowed("ros3", "world")
    assert not allowed("ros3", "cli")
    assert allowed("cli", "ros3") and not allowed("loop", "ros3")
