"""The floors: ``rocnet/`` (the library) imports neither ``datagen/`` nor ``pipelines/``;
``datagen/`` does not import ``pipelines/``; and no module imports another that imports it back.
Read from the source (AST), so an import inside a function counts too."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FLOORS = {"rocnet": 0, "datagen": 1, "pipelines": 2}


def modules() -> dict[str, Path]:
    found = {}
    for pkg in FLOORS:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            found[name.removesuffix(".__init__")] = path
    return found


def imports(path: Path, top_level_only: bool) -> set[str]:
    """The project modules ``path`` imports (``from a import b`` counts ``a.b`` when it is one)."""
    tree = ast.parse(path.read_text(), str(path))
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    names = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names |= {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Call) and _dynamic_import(node):  # __import__("pipelines.x")
            names.add(node.args[0].value)
    return {n for n in names if n.split(".")[0] in FLOORS}


def _dynamic_import(call: ast.Call) -> bool:
    f = call.func
    name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
    return (
        name in ("__import__", "import_module")
        and bool(call.args)
        and isinstance(call.args[0], ast.Constant)
        and isinstance(call.args[0].value, str)
    )


def test_no_floor_imports_a_higher_one():
    wrong = []
    for name, path in modules().items():
        floor = FLOORS[name.split(".")[0]]
        for target in imports(path, top_level_only=False):
            if FLOORS[target.split(".")[0]] > floor:
                wrong.append(f"{name} imports {target}")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycle_at_module_level():
    known = modules()
    graph = {n: {t for t in imports(p, True) if t in known and t != n} for n, p in known.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(m) :] + [m]))
            if m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)


def test_the_checks_catch_a_violation(tmp_path):
    """The walker sees imports inside functions and ``from`` forms (else the tests above could
    pass by reading nothing)."""
    f = tmp_path / "m.py"
    f.write_text(
        "import os\ndef f():\n    from pipelines.train import train\n"
        "g = lambda: __import__('pipelines.demo')\n"
    )
    found = imports(f, top_level_only=False)
    assert found == {"pipelines.train", "pipelines.train.train", "pipelines.demo"}
    assert imports(f, top_level_only=True) == set()
