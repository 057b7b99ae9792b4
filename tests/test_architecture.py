"""The shape of the code: no import circle, data flowing one way, small modules.

Every ``import`` counts, at module level, inside functions (lazy imports) and under
``if TYPE_CHECKING:`` alike: a circle that only a lazy or a type-only import closes is
still a circle of concepts.  The checker itself is tested on a small package with a
planted circle, so that it cannot pass by finding nothing.
"""

from __future__ import annotations

import ast
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("contact_laws", "mbs_models", "comparisons")
#: Modules above this many lines say at the top of their docstring why they are long.
MAX_LINES = 600
LONG_REASON = "Why this module is long:"


def module_files(root: Path, packages: tuple[str, ...] = PACKAGES) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of the packages."""
    out: dict[str, Path] = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the project modules it imports (every import statement in the file)."""
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                targets = [module] + [f"{module}.{alias.name}" for alias in node.names]
            elif isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            for target in targets:
                # a package import also runs the package's __init__
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != name and not name.startswith(target + "."):
                    graph[name].add(target)
    return graph


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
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
                circles.append(sorted(component))

    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 10_000))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(old)
    return circles


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(module_files(ROOT))


def test_the_checker_finds_a_planted_circle(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.b import x\n")
    (pkg / "b.py").write_text("def f():\n    from .sub.c import y\n")
    (pkg / "sub" / "c.py").write_text(
        textwrap.dedent(
            """
            from typing import TYPE_CHECKING
            if TYPE_CHECKING:
                from ..a import z
            """
        )
    )
    (pkg / "d.py").write_text("import pkg.a\n")
    found = import_circles(import_graph(module_files(tmp_path, ("pkg",))))
    assert found == [["pkg.a", "pkg.b", "pkg.sub.c"]]


def test_no_import_circle(graph: dict[str, set[str]]) -> None:
    assert import_circles(graph) == []


def _imports_of(graph: dict[str, set[str]], prefix: str) -> set[str]:
    return {t for m, ts in graph.items() if m == prefix or m.startswith(prefix + ".") for t in ts}


@pytest.mark.parametrize(
    ("floor", "forbidden"),
    [
        ("contact_laws", ("mbs_models", "comparisons")),
        ("mbs_models", ("comparisons",)),
        ("comparisons.runtime", ("comparisons.output", "comparisons.frf", "comparisons.hbm", "comparisons.sweeps",
                                 "comparisons.studies", "comparisons.measured", "comparisons.report", "comparisons.cli")),
        ("comparisons.output", ("comparisons.frf", "comparisons.hbm", "comparisons.sweeps", "comparisons.studies",
                                "comparisons.measured", "comparisons.report", "comparisons.cli")),
        *[(f"comparisons.{job}", ("comparisons.cli", "comparisons.report"))
          for job in ("frf", "hbm", "sweeps", "studies", "measured")],
        ("comparisons.report", ("comparisons.cli",)),
    ],
)
def test_data_flows_one_way(graph: dict[str, set[str]], floor: str, forbidden: tuple[str, ...]) -> None:
    bad = sorted(t for t in _imports_of(graph, floor) if any(t == f or t.startswith(f + ".") for f in forbidden))
    assert bad == [], f"{floor} imports {bad}"


def test_exudyn_only_in_its_package() -> None:
    offenders = []
    for name, path in module_files(ROOT).items():
        if name.startswith("mbs_models.exudyn"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            mods = ([a.name for a in node.names] if isinstance(node, ast.Import)
                    else [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            if any(m == "exudyn" or m.startswith("exudyn.") for m in mods):
                offenders.append(name)
    assert offenders == []


def test_long_modules_say_why() -> None:
    long_silent = []
    for name, path in module_files(ROOT).items():
        text = path.read_text()
        if text.count("\n") > MAX_LINES:
            doc = ast.get_docstring(ast.parse(text)) or ""
            if LONG_REASON not in doc:
                long_silent.append(f"{name} ({text.count(chr(10))} lines)")
    assert long_silent == []


def test_every_package_says_its_job() -> None:
    silent = [name for name, path in module_files(ROOT).items()
              if path.name == "__init__.py" and len((ast.get_docstring(ast.parse(path.read_text())) or "").split()) < 5]
    assert silent == []
