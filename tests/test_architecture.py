"""The shape of the code, checked from its source (ast): data flows one way, core never reaches up, and the tree
stays readable.

* no import cycle between the modules of eigenfoil.core and eigenfoil.explorer (module-level imports);
* no core module imports the explorer, a GUI, recording, mesh, plotting or cluster library at module level;
* no function-local import except of an optional, heavy dependency (OPTIONAL: the viewer, recording, mesh, plotting
  and cluster libraries, imported where they are needed so that the command line starts without them);
* one deliberate exception, in the command line only (explorer/cli/, CLI_FOLDER): its modules also import numpy,
  the numerical core, the rest of the explorer and importlib.metadata (CLI_LOCAL) inside the functions that check
  input or run a command, so that ``eigenfoil --version`` and ``eigenfoil COMMAND --help`` build the parser of every
  command without them (0.1 s instead of 1.2 s; benchmarks/cli_start.py). At module level they import only the
  standard library, core.conventions and each other, which the start-up test below checks by running it;
* every public module-level function and class, and every public method, has a docstring;
* no source file is longer than MAX_LINES; no tracked file points outside the repository.

Each check is shown to fail on a made-up module below, so none of them passes for want of finding anything.
"""
from __future__ import annotations

import ast
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"core": "eigenfoil.core", "explorer": "eigenfoil.explorer"}
OPTIONAL = {"viser", "rerun", "rerun_cli", "trimesh", "plotly", "dask", "distributed", "msgspec", "playwright"}
CORE_FORBIDDEN = {"eigenfoil.explorer", "viser", "rerun", "trimesh", "plotly", "dask", "distributed"}
MAX_LINES = 720  # "about 700"
CLI_FOLDER = ROOT / "explorer" / "cli"
CLI_LOCAL = {"eigenfoil.core", "eigenfoil.explorer", "numpy", "importlib"}
#: What ``eigenfoil --version`` and ``eigenfoil COMMAND --help`` must not import (the slow part of a start).
START_FORBIDDEN = OPTIONAL | {"numpy", "scipy", "pymetis"}


def modules() -> dict[str, Path]:
    """Module name -> file, for every .py file of the installed packages."""
    out = {}
    for folder, package in PACKAGES.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([package, *parts])] = path
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute module of a ``from ... import`` in ``module``."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(module: str, path: Path, known: set[str]) -> tuple[set[str], list[tuple[int, str]]]:
    """(modules imported at module level, [(line, module)] imported inside functions or methods)."""
    tree = ast.parse(path.read_text())
    is_package = path.name == "__init__.py"
    top, local = set(), []

    def targets(node):
        if isinstance(node, ast.Import):
            return [a.name for a in node.names]
        mod = _resolve(module, is_package, node)
        # "from . import x" names a submodule when one exists
        return [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod for a in node.names]

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                for t in targets(child):
                    (local.append((child.lineno, t)) if in_function else top.add(t))
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                visit(child, True)
            elif isinstance(child, ast.If) and _is_type_checking(child):
                continue
            else:
                visit(child, in_function)

    visit(tree, False)
    return top, local


def _is_type_checking(node: ast.If) -> bool:
    return isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"


def graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the project modules it imports at module level (a package import counts for its __init__)."""
    known = set(mods)
    out = {}
    for name, path in mods.items():
        top, _ = imports(name, path, known)
        out[name] = {t for t in top if t in known and t != name}
    return out


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                strong(w)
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
                out.append(sorted(comp))

    for v in g:
        if v not in index:
            strong(v)
    return out


def undocumented(path: Path) -> list[str]:
    """Public module-level functions and classes, and public methods of public classes, without a docstring."""
    tree = ast.parse(path.read_text())
    missing = []
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
            if ast.get_docstring(node) is None:
                missing.append(f"{path.name}:{node.lineno} {node.name}")
            if isinstance(node, ast.ClassDef):
                for m in node.body:
                    if (isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef)) and not m.name.startswith("_")
                            and ast.get_docstring(m) is None):
                        missing.append(f"{path.name}:{m.lineno} {node.name}.{m.name}")
    return missing


def root_of(module: str) -> str:
    """The distribution-level name of an import: 'rerun' for 'rerun.blueprint', 'eigenfoil.explorer' for its
    submodules."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "eigenfoil" else parts[0]


# ----------------------------------------------------------------------------------------------------------------------


def test_the_checks_can_fail(tmp_path):
    """Each check on a made-up package: a cycle, a core module importing viser, a local import of a project module,
    a public function without a docstring."""
    pkg = tmp_path / "core"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .b import f\nimport viser\n\ndef g():\n    from . import b\n    return b\n")
    (pkg / "b.py").write_text('"""b."""\nfrom .a import g\n\ndef f():\n    """f."""\n')
    mods = {"eigenfoil.core": pkg / "__init__.py", "eigenfoil.core.a": pkg / "a.py", "eigenfoil.core.b": pkg / "b.py"}
    assert cycles(graph(mods)) == [["eigenfoil.core.a", "eigenfoil.core.b"]]
    top, local = imports("eigenfoil.core.a", pkg / "a.py", set(mods))
    assert "viser" in top and local == [(5, "eigenfoil.core.b")]
    assert undocumented(pkg / "a.py") == ["a.py:4 g"]


def test_no_import_cycles():
    found = cycles(graph(modules()))
    assert not found, f"import cycles: {found}"


def test_core_never_imports_the_explorer_or_a_gui_at_module_level():
    mods = modules()
    bad = []
    for name, path in mods.items():
        if not name.startswith("eigenfoil.core"):
            continue
        top, _ = imports(name, path, set(mods))
        bad += [f"{name} imports {t}" for t in top if root_of(t) in CORE_FORBIDDEN]
    assert not bad, "\n".join(bad)


def test_function_local_imports_are_only_optional_dependencies():
    mods = modules()
    bad = []
    for name, path in mods.items():
        _, local = imports(name, path, set(mods))
        allowed = OPTIONAL | (CLI_LOCAL if path.parent == CLI_FOLDER else set())
        bad += [f"{path.relative_to(ROOT)}:{line} imports {t}" for line, t in local if root_of(t) not in allowed]
    assert not bad, "function-local imports (move them to the top of the module):\n" + "\n".join(bad)


START_PROBE = """
import contextlib, io, sys
from eigenfoil.explorer.cli import main
for argv in (["--version"], ["--help"], *([name, "--help"] for name in sys.argv[1:])):
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(argv) == 0, argv
print(" ".join(sorted(sys.modules)))
"""


def test_the_command_line_starts_without_the_numerics():
    """``eigenfoil --version``, ``--help`` and every ``COMMAND --help`` (in a fresh interpreter) import none of
    START_FORBIDDEN and, of eigenfoil, only the command line and core.conventions: the reason for CLI_LOCAL."""
    import sys

    commands = [p.stem for p in CLI_FOLDER.glob("*.py") if p.stem not in ("__init__", "common", "guards", "euler")]
    run = subprocess.run([sys.executable, "-c", START_PROBE, *commands], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    loaded = run.stdout.split()
    heavy = sorted({root_of(m) for m in loaded if root_of(m) in START_FORBIDDEN})
    ours = [m for m in loaded if m.startswith("eigenfoil.") and m != "eigenfoil.core.conventions"
            and not m.startswith("eigenfoil.explorer.cli") and m not in PACKAGES.values()]
    assert not heavy and not ours, f"imported at start-up: {heavy + ours}"


def test_public_functions_have_docstrings():
    missing = [m for path in modules().values() for m in undocumented(path)]
    assert not missing, f"{len(missing)} without a docstring:\n" + "\n".join(missing)


@pytest.mark.parametrize("folder", ["core", "explorer", "tests", "benchmarks"])
def test_no_source_file_is_too_long(folder):
    long = {str(p.relative_to(ROOT)): n for p in (ROOT / folder).rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"over {MAX_LINES} lines: {long}"


def test_nothing_points_outside_the_repository():
    """No tracked file refers to the shared folder beside the repository (a clone does not have it)."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    outside = "../" + "shared"
    bad = [f for f in files if (ROOT / f).is_file() and not f.startswith(".ci/")
           and outside in (ROOT / f).read_text(errors="ignore")]
    assert not bad, f"files pointing to {outside}: {bad}"
