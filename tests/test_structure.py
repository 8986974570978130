"""The import structure of the package, read from its source with ``ast`` (nothing is imported).

Layers, bottom up: geometry, data, models, losses, metrics, classical, methods, systems, api/export/runs, report,
benchmarks, cli. Rules:

- no import cycles among the package's files. Every import statement of a file counts, function-level ones
  too (a cycle through a lazy import is still a cycle of the design; this is how the cycles of issue 29 were
  measured); an import of a package counts as an import of its ``__init__.py``, and the implicit import of a
  module's parent packages does not count;
- no private name (``_x``) imported from another sub-package (``upright.<sub>``; a top-level module is its own);
- nothing outside ``upright/cli/`` imports ``upright.cli``; only the command layer (``upright/cli/``) and the
  benchmarks themselves import ``upright.benchmarks``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "upright"


def _modules(root: Path) -> dict[str, tuple[Path, bool]]:
    """``{dotted name: (file, is a package)}`` of every ``.py`` file under ``root``."""
    modules = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        modules[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    return modules


def _owner(name: str, modules: dict[str, tuple[Path, bool]]) -> str | None:
    """The module of the package a dotted name lives in (``upright.geometry.tilt`` → ``upright.geometry``)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def imports(root: Path = PACKAGE) -> dict[str, list[tuple[str, str | None]]]:
    """``{module: [(imported module, imported name or None), ...]}``, every import statement of each file
    (module level and inside functions), restricted to the package itself."""
    modules = _modules(root)
    found: dict[str, list[tuple[str, str | None]]] = {}
    for module, (path, is_package) in modules.items():
        edges = []
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                edges += [(alias.name, None) for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = module.split(".") if is_package else module.split(".")[:-1]
                    base = base[: len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    edges.append((sub, None) if sub in modules else (target, alias.name))
        found[module] = [
            (owner, name)
            for target, name in edges
            if target.split(".")[0] == root.name and (owner := _owner(target, modules)) not in (None, module)
        ]
    return found


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _graph(found: dict[str, list[tuple[str, str | None]]]) -> dict[str, set[str]]:
    return {module: {target for target, _ in edges} for module, edges in found.items()}


def _sub_package(module: str) -> str:
    return ".".join(module.split(".")[:2])


def test_no_import_cycles() -> None:
    found = cycles(_graph(imports()))
    assert not found, f"import cycles among the package's files: {found}"


def test_a_cycle_is_found(tmp_path: Path) -> None:
    # The checker itself: a package whose two files import each other (one of them inside a function).
    package = tmp_path / "upright"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("")
    (package / "a.py").write_text("from upright.sub.b import thing\n")
    (package / "sub" / "b.py").write_text("def thing():\n    from upright import a\n")
    (package / "sub" / "c.py").write_text("from . import b\nfrom .b import _private\n")
    found = imports(package)
    assert cycles(_graph(found)) == [["upright.a", "upright.sub.b"]]
    assert ("upright.sub.b", "_private") in found["upright.sub.c"]


def test_no_private_names_across_sub_packages() -> None:
    crossing = [
        f"{module} imports {name} from {target}"
        for module, edges in imports().items()
        for target, name in edges
        if name is not None and name.startswith("_") and not name.startswith("__")
        if _sub_package(module) != _sub_package(target)
    ]
    assert not crossing, crossing


def test_nothing_reaches_up_into_the_command_layer() -> None:
    upward = [
        f"{module} → {target}"
        for module, edges in imports().items()
        for target, _ in edges
        if (target.startswith("upright.cli") and not module.startswith("upright.cli"))
        or (target.startswith("upright.benchmarks") and not module.startswith(("upright.cli", "upright.benchmarks")))
    ]
    assert not upward, upward


@pytest.mark.slow
def test_help_version_and_predict_help_do_not_import_torch() -> None:
    code = (
        "import sys\n"
        "from upright.cli.main import main\n"
        "for argv in (['--help'], ['--version'], ['benchmark', '--help'], ['no-such-command']):\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit:\n"
        "        pass\n"
        "heavy = sorted(m for m in ('torch', 'lightning', 'hydra', 'cv2') if m in sys.modules)\n"
        "print('HEAVY', heavy)\n"
        # the most-read sub-command help may load OpenCV (its readers), never torch
        "try:\n"
        "    main(['predict', '--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "print('PREDICT HEAVY', sorted(m for m in ('torch', 'lightning', 'hydra') if m in sys.modules))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "\nHEAVY []" in "\n" + result.stdout, result.stdout + result.stderr
    assert "PREDICT HEAVY []" in result.stdout and "--write-pose" in result.stdout, result.stdout + result.stderr
    assert "COMMAND" in result.stdout and "predict" in result.stdout and "``" not in result.stdout
    assert "upright 0." in result.stdout  # --version
    assert "invalid choice: 'no-such-command'" in result.stderr
