"""The package's layers (docs/architecture.md), checked on its import graph: every import of a
``workbench`` module, at the top of a file or inside a function, goes to the same package or a
lower layer, and no modules import each other in a circle."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "workbench"

BASE = ("errors", "outputs", "config", "tables", "figures", "kinematics", "gait", "clips",
        "osim_files", "npz_files", "c3d_files")
LAYER = {**{name: 0 for name in BASE}, "build": 1, "calibrate": 2, "opensim": 2, "mocap": 3,
         "control": 4, "inverse": 4, "emg": 5, "studies": 6}
"""Each top-level module or package of ``workbench`` and its layer: an import may go down, or
stay within its own package (or among the base modules), never up or sideways."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(name: str) -> bool:
    path = ROOT.parent / name.replace(".", "/")
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imported_modules(path: Path, name: str) -> set[str]:
    """The ``workbench`` modules ``path`` imports (``from workbench.x import y`` counts y when
    y is itself a module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("workbench"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                base = ".".join(package[:len(package) - node.level + 1]
                                + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            if base.startswith("workbench"):
                found.add(base)
                found.update(f"{base}.{a.name}" for a in node.names
                             if is_module(f"{base}.{a.name}"))
    return found


def graph() -> dict[str, set[str]]:
    return {module_name(p): imported_modules(p, module_name(p)) for p in ROOT.rglob("*.py")}


def top(module: str) -> str:
    return module.split(".")[1] if module.count(".") else ""


def test_every_top_level_module_has_a_layer():
    names = {p.stem for p in ROOT.glob("*.py") if p.stem != "__init__"}
    names |= {p.name for p in ROOT.iterdir() if (p / "__init__.py").exists()}
    assert names == set(LAYER), "give each new top-level module a layer in LAYER and the docs"


def allowed(source: str, target: str) -> bool:
    """Whether module ``source`` may import module ``target`` (the layer rule)."""
    here, there = top(source), top(target)
    if not here or not there or here == there:
        return True
    return LAYER[there] < LAYER[here] or LAYER[there] == LAYER[here] == 0


def test_imports_go_down_the_layers():
    upward = [f"{source} -> {target}" for source, targets in graph().items()
              for target in targets if not allowed(source, target)]
    assert not upward, "imports that go up or sideways: " + "; ".join(sorted(upward))


def circles(edges: dict[str, set[str]]) -> list[str]:
    """The import circles of a module graph (a package importing its own modules through its
    ``__init__`` is not one), each as "a -> b -> a"."""
    edges = {module: {t for t in targets if t in edges and t != module
                      and not module.startswith(t + ".")} for module, targets in edges.items()}
    state, found = {}, []

    def visit(module, path):
        state[module] = "open"
        for target in sorted(edges[module]):
            if state.get(target) == "open":
                found.append(" -> ".join(path[path.index(target):] + [target]))
            elif target not in state:
                visit(target, path + [target])
        state[module] = "done"

    for module in sorted(edges):
        if module not in state:
            visit(module, [module])
    return found


def test_no_modules_import_each_other_in_a_circle():
    found = circles(graph())
    assert not found, "modules in a circle: " + "; ".join(found)


def test_circles_found_in_a_hand_made_graph():
    edges = {"w.a": {"w.b"}, "w.b": {"w.c"}, "w.c": {"w.a"}, "w.d": {"w.a"}, "w": {"w.d"},
             "w.d.e": {"w.d"}}
    assert circles(edges) == ["w.a -> w.b -> w.c -> w.a"]


@pytest.mark.parametrize("source,target,expected", [
    ("workbench.control.tasks", "workbench.build.builder", True),
    ("workbench.build.builder", "workbench.control.tasks", False),
    ("workbench.inverse.stage", "workbench.control.tasks", False),
    ("workbench.clips", "workbench.gait", True),
    ("workbench.opensim.stage", "workbench.calibrate.stage", False),
])
def test_the_rule_itself_on_hand_made_pairs(source, target, expected):
    assert allowed(source, target) == expected


def test_the_graph_sees_an_import_inside_a_function(tmp_path):
    module = tmp_path / "workbench" / "build" / "late.py"
    module.parent.mkdir(parents=True)
    module.write_text("def f():\n    from workbench.control import tasks\n    from . import builder\n")
    found = imported_modules(module, "workbench.build.late")
    assert {"workbench.control", "workbench.control.tasks", "workbench.build",
            "workbench.build.builder"} <= found
    assert not allowed("workbench.build.late", "workbench.control")


LAZY = ("torch", "matplotlib", "scipy", "opensim", "ray", "playwright", "mss", "ezc3d", "PIL",
        "trimesh", "imageio", "mujoco.viewer", "mujoco.egl", "mujoco.rendering")
"""What a function may import where it is used (docs/architecture.md): heavy or optional
dependencies, so that ``import workbench`` stays light and each works without the others."""


def imports_torch_at_top(module: str, seen: frozenset = frozenset()) -> bool:
    """Whether importing ``module`` imports torch (through top-level imports only)."""
    path = ROOT.parent / module.replace(".", "/")
    path = path.with_suffix(".py") if path.with_suffix(".py").is_file() else path / "__init__.py"
    for node in ast.parse(path.read_text()).body:
        names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                 [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
        for name in names:
            if name.split(".")[0] == "torch":
                return True
            if name.startswith("workbench") and is_module(name) and name not in seen \
                    and imports_torch_at_top(name, seen | {module}):
                return True
    return False


def test_imports_inside_functions_are_only_of_heavy_dependencies():
    late = []
    for path in ROOT.rglob("*.py"):
        tree = ast.parse(path.read_text())
        top = {id(node) for node in tree.body}
        for node in ast.walk(tree):
            if id(node) in top or not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            names = [a.name for a in node.names] if isinstance(node, ast.Import) \
                else [node.module or ""]
            for name in names:
                heavy = name.startswith(LAZY) or (name.startswith("workbench")
                                                  and imports_torch_at_top(name))
                if not heavy:
                    late.append(f"{module_name(path)}:{node.lineno} {name}")
    assert not late, "imports that could stand at the top: " + "; ".join(sorted(late))


def test_importing_the_stages_leaves_the_heavy_dependencies_out():
    import subprocess
    import sys

    code = ("import sys, workbench.build, workbench.calibrate, workbench.opensim, "
            "workbench.mocap, workbench.control, workbench.inverse, workbench.emg; "
            "print(' '.join(m for m in ('torch', 'opensim', 'ray', 'playwright', "
            "'matplotlib.pyplot') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ""
