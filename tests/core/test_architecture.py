"""The layout on disk is the architecture: imports run one way between folders, matplotlib only in
the plotting, report and CLI folders (and no backend switched on import), no private names taken
across folders, modules of a size one can read.

Checked on the source (``ast``), function-level imports included, so the test needs nothing
imported.  A "folder" is a sub-package of ``fdtool`` (``estimation``, ``io``...) or a top-level
module (``pipeline``, ``aircraft``...); the package's own ``__init__`` (``fdtool.read``...) is the
public face for users and is imported by no module of fdtool.
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "fdtool"
#: folders that may import matplotlib
PLOTTING = {"plotting", "report", "cli"}
#: longest module, lines (the design's "split a module past ~800 lines")
MAX_LINES = 850


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        parts = list(p.relative_to(PKG.parent).with_suffix("").parts)
        pkg = parts[-1] == "__init__"
        if pkg:
            parts = parts[:-1]
        out[".".join(parts)] = (p, pkg)
    return out


MODULES = _modules()


def _imports(name: str) -> list[tuple[str, list[str], int]]:
    """``(target module, imported names, line)`` of every import in module ``name``."""
    path, pkg = MODULES[name]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.extend((a.name, [], node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if pkg else name.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                full = f"{target}.{a.name}"
                out.append((full, [], node.lineno) if full in MODULES else (target, [a.name], node.lineno))
    return out


def _resolve(target: str) -> str | None:
    while target and target not in MODULES:
        target = target.rpartition(".")[0]
    return target or None


def _folder(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "fdtool"


def _folder_graph() -> dict[str, dict[str, list[str]]]:
    graph: dict[str, dict[str, list[str]]] = {}
    for m in MODULES:
        for target, _, line in _imports(m):
            t = _resolve(target) if target.startswith("fdtool") else None
            if t is None or _folder(t) == _folder(m):
                continue
            graph.setdefault(_folder(m), {}).setdefault(_folder(t), []).append(f"{m}:{line} -> {t}")
    return graph


def test_no_folder_cycles() -> None:
    graph = _folder_graph()
    cycles = []

    def visit(node: str, path: list[str]) -> None:
        for nxt in graph.get(node, {}):
            if nxt in path:
                cyc = path[path.index(nxt):] + [nxt]
                cycles.append(" -> ".join(cyc) + f" (e.g. {graph[node][nxt][0]})")
            elif len(path) < 12:
                visit(nxt, path + [nxt])

    for start in graph:
        visit(start, [start])
    assert not cycles, "import cycles between folders:\n" + "\n".join(sorted(set(cycles))[:10])


def test_nothing_imports_the_package_top() -> None:
    bad = [where for f, targets in _folder_graph().items() for t, wheres in targets.items() if t == "fdtool"
           for where in wheres]
    assert not bad, "modules importing from the package top (import the stage's module instead):\n" + "\n".join(bad)


def test_matplotlib_only_in_plotting_report_and_cli() -> None:
    bad = [f"{m}:{line}" for m in MODULES for target, _, line in _imports(m)
           if target.split(".")[0] == "matplotlib" and _folder(m) not in PLOTTING]
    assert not bad, "matplotlib imported outside plotting/, report/, cli/: " + ", ".join(bad)


def test_no_backend_switched_on_import() -> None:
    bad = []
    for m, (path, _) in MODULES.items():
        if _folder(m) == "cli":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "use"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "matplotlib"):
                bad.append(f"{m}:{node.lineno}")
    assert not bad, "matplotlib.use(...) outside fdtool/cli/ (it switches a notebook's backend): " + ", ".join(bad)


def test_no_private_names_across_folders() -> None:
    bad = []
    for m in MODULES:
        for target, names, line in _imports(m):
            t = _resolve(target) if target.startswith("fdtool") else None
            if t is None or _folder(t) == _folder(m):
                continue
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            # fdtool's own top-level helpers (_json, _toml, _paths) serve the whole package; a folder's
            # underscore module (io._common, kinematics.compat_*'s helpers) is that folder's alone
            inner = t.split(".")[2:] if len(t.split(".")) > 2 else []
            if private or any(part.startswith("_") for part in inner):
                bad.append(f"{m}:{line} takes {', '.join(private) or t} from {t}")
    assert not bad, "private names imported across folders:\n" + "\n".join(bad)


def test_modules_are_split_by_concept_before_they_grow_long() -> None:
    long = {m: n for m, (p, _) in MODULES.items()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_the_checks_see_what_they_look_for() -> None:
    """The graph is not empty and knows the one-way chain the design fixes (a test that cannot fail is none)."""
    graph = _folder_graph()
    assert "estimation" in graph["pipeline"] and "report" in graph["pipeline"]
    assert "pipeline" not in graph.get("estimation", {}) and "plotting" not in graph.get("estimation", {})
    assert any(t.split(".")[0] == "matplotlib" for t, _, _ in _imports("fdtool.plotting.timeline"))
