"""The written layer order of the package, enforced on every import (function-level ones too).

Each top-level module or subpackage of `rodstab` belongs to one layer, and imports only from its
own layer or lower ones.  matplotlib is imported only by `rodstab.plots`.  The order is the one
`docs/architecture.md` and the package docstring describe.
"""
import ast
from pathlib import Path

import rodstab

LAYERS = (
    ("model", {"errors", "files", "drag", "galpha", "model", "scene", "reference"}),
    ("solvers", {"sim", "stability"}),
    ("analysis", {"analysis", "motion", "accuracy", "onset", "orbit", "calibration"}),
    ("plots", {"plots"}),
    ("applications", {"sweep", "studies"}),
    ("command line", {"cli", "__main__"}),
)
ROOT = Path(rodstab.__file__).parent
RANK = {unit: rank for rank, (_, units) in enumerate(LAYERS) for unit in units}


def unit_of(path: Path, root: Path = ROOT) -> str:
    return path.relative_to(root).with_suffix("").parts[0]


def imported_units(path: Path, root: Path = ROOT):
    """(line, rodstab unit) of every import of another part of rodstab, and every matplotlib
    import as (line, "matplotlib")."""
    package = list(path.relative_to(root).parent.parts)
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[:len(package) - node.level + 1]
            target = base + (node.module.split(".") if node.module else [])
            names = target[:1] if target else [a.name for a in node.names]
            for name in names:
                yield node.lineno, name
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield from _absolute(node.lineno, node.module)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield from _absolute(node.lineno, alias.name)


def _absolute(line, module):
    parts = module.split(".")
    if parts[0] == "rodstab" and len(parts) > 1:
        yield line, parts[1]
    elif parts[0] == "matplotlib":
        yield line, "matplotlib"


def modules(root: Path = ROOT):
    return [p for p in sorted(root.rglob("*.py")) if p != root / "__init__.py"]


def violations(root: Path = ROOT) -> list[str]:
    wrong = []
    for path in modules(root):
        here, where = unit_of(path, root), path.relative_to(root)
        for line, target in imported_units(path, root):
            if target == "matplotlib":
                if here != "plots":
                    wrong.append(f"{where}:{line} imports matplotlib")
            elif target in RANK and RANK[target] > RANK[here]:
                wrong.append(f"{where}:{line} ({LAYERS[RANK[here]][0]}) imports "
                             f"{target} ({LAYERS[RANK[target]][0]})")
    return wrong


def test_every_module_has_a_layer():
    assert sorted({unit_of(p) for p in modules()} - set(RANK)) == []


def test_no_import_against_the_layer_order():
    assert violations() == []


def test_the_check_finds_each_kind_of_violation(tmp_path):
    (tmp_path / "sim").mkdir()
    (tmp_path / "sim" / "step.py").write_text(
        "import numpy\n\ndef f():\n    from ..plots import sim\n    from rodstab.cli import main\n")
    (tmp_path / "model.py").write_text("import matplotlib.pyplot as plt\nfrom .scene import x\n")
    (tmp_path / "plots").mkdir()
    (tmp_path / "plots" / "a.py").write_text("import matplotlib\nfrom ..sim import step\n")
    assert violations(tmp_path) == ["model.py:1 imports matplotlib",
                                    "sim/step.py:4 (solvers) imports plots (plots)",
                                    "sim/step.py:5 (solvers) imports cli (command line)"]


def _names_compared(path: Path, names: set[str]):
    """(line, name) of each comparison of a value with one of ``names`` written as a literal
    (``kind == "free"``, ``law in ("stokes", "none")``); a key looked up in a mapping
    (``"stokes" in curves``) is not a comparison."""
    literal = (ast.Tuple, ast.List, ast.Set)
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.Compare):
            continue
        sides = [node.left, *node.comparators]
        for op, left, right in zip(node.ops, sides, sides[1:]):
            if isinstance(op, (ast.Eq, ast.NotEq)):
                candidates = [left, right]
            elif isinstance(op, (ast.In, ast.NotIn)) and isinstance(right, literal):
                candidates = right.elts
            else:
                continue
            for e in candidates:
                if isinstance(e, ast.Constant) and e.value in names:
                    yield node.lineno, e.value


def test_model_names_are_compared_only_in_the_model_layer():
    # end kinds, loads and drag laws are asked of their registries (rodstab.model, rodstab.drag)
    from rodstab.drag import DRAG_LAWS
    from rodstab.model import ENDS, LOADS
    names = set(ENDS) | set(LOADS) | set(DRAG_LAWS)
    found = [f"{p.relative_to(ROOT)}:{line} compares {name!r}"
             for p in modules() if RANK[unit_of(p)] > RANK["errors"]
             for line, name in _names_compared(p, names)]
    assert found == []


def test_the_comparison_check_finds_one(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text('if scene.ends.left == "clamped" or law in ("stokes", "x"):\n    pass\n')
    assert list(_names_compared(probe, {"clamped", "stokes"})) == [(1, "clamped"), (1, "stokes")]


#: the longest function body allowed in rodstab/ (docstring not counted); a longer one needs a
#: comment on the line above its ``def`` that starts with ``# long:`` and says why
MAX_FUNCTION_LINES = 80


def long_functions(root: Path = ROOT) -> list[str]:
    found = []
    for path in sorted(root.rglob("*.py")):
        lines = path.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            body = node.body
            has_doc = (len(body) > 1 and isinstance(body[0], ast.Expr)
                       and isinstance(body[0].value, ast.Constant)
                       and isinstance(body[0].value.value, str))
            size = node.end_lineno - (body[1] if has_doc else body[0]).lineno + 1
            first = min([d.lineno for d in node.decorator_list] + [node.lineno])
            reason = lines[first - 2].strip() if first >= 2 else ""
            if size > MAX_FUNCTION_LINES and not reason.startswith("# long:"):
                found.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({size} lines)")
    return found


def test_no_function_is_longer_than_the_limit():
    assert long_functions() == []


def test_the_length_check_finds_one(tmp_path):
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES + 1))
    (tmp_path / "model.py").write_text(f'def f():\n    """Doc."""\n{body}\n\n'
                                       f'# long: one table\ndef g():\n{body}')
    assert long_functions(tmp_path) == [f"model.py:1 f ({MAX_FUNCTION_LINES + 1} lines)"]
