"""The package's imports go one way through the layers of docs/architecture.md, 'Layers'.

Each module of ``spm_pin`` belongs to a component (its subpackage, or its own name for a top-level module);
a module may import from its own component and from components of lower layers only, and never a private
name (``_x``) of another module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "spm_pin"

#: lowest first; components in one layer do not import each other
LAYERS: tuple[frozenset[str], ...] = tuple(
    frozenset(layer)
    for layer in (
        {"errors", "atomic", "paper", "peaks"},
        {"design"},
        {"kinematics", "inertia"},
        {"urdf", "mjcf"},
        {"model"},
        {"dynamics", "stiffness"},
        {"collisions", "mount"},
        {"evaluate"},
        {"config"},
        {"study"},
        {"plots", "render"},
        {"viz"},
        {"report"},
        {"commands"},
        {"cli"},
    )
)


def _layer_of(component: str) -> int:
    for k, layer in enumerate(LAYERS):
        if component in layer:
            return k
    raise KeyError(component)


def _module_parts(path: Path, root: Path) -> list[str]:
    rel = path.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return parts


def violations(root: Path) -> list[str]:
    """Every import of the package at ``root`` that goes up the layers, sideways, or takes a private name."""
    name = root.name
    found = []
    for path in sorted(root.rglob("*.py")):
        parts = _module_parts(path, root)
        if not parts:  # the package's own __init__: the public facade, above every layer
            continue
        source = parts[0]
        is_pkg = path.name == "__init__.py"
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = [name, *parts] if is_pkg else [name, *parts[:-1]]
                    base = base[: len(base) - (node.level - 1)]
                    target = base + (node.module.split(".") if node.module else [])
                else:
                    target = (node.module or "").split(".")
                imported = [a.name for a in node.names]
            elif isinstance(node, ast.Import):
                target, imported = [], []
                for a in node.names:
                    if a.name.split(".")[0] == name:
                        target = a.name.split(".")
            else:
                continue
            if not target or target[0] != name:
                continue
            where = f"{path.relative_to(root.parent)}:{node.lineno}"
            private = [n for n in imported if n.startswith("_") and n != "__version__"]
            if private:
                found.append(f"{where}: imports private {private} from {'.'.join(target)}")
            # `from spm_pin.x import y` reaches component x; `from spm_pin import x` reaches x itself
            dests = [target[1]] if len(target) > 1 else [n for n in imported if n != "__version__"]
            for dest in dests:
                if dest == source:
                    continue
                if _layer_of(dest) >= _layer_of(source):
                    found.append(
                        f"{where}: {source} (layer {_layer_of(source)}) imports {dest} (layer {_layer_of(dest)})"
                    )
    return found


def test_every_module_has_a_layer() -> None:
    for path in PACKAGE.rglob("*.py"):
        parts = _module_parts(path, PACKAGE)
        if parts:
            _layer_of(parts[0])  # raises KeyError for a module of no layer


def test_imports_go_one_way() -> None:
    assert violations(PACKAGE) == []


@pytest.mark.parametrize(
    ("module", "text", "expected"),
    [
        ("kinematics/ik.py", "from ..model import SpmModel\n", "kinematics (layer 2) imports model (layer 4)"),
        ("dynamics/inverse.py", "from ..stiffness import StiffnessSettings\n", "dynamics (layer 5) imports stiffness"),
        ("evaluate/result.py", "from .settings import _hidden\n", "imports private ['_hidden']"),
        ("design.py", "import spm_pin.config\n", "design (layer 1) imports config (layer 8)"),
        ("errors.py", "from . import design\n", "errors (layer 0) imports design (layer 1)"),
    ],
)
def test_the_check_finds_a_bad_import(tmp_path: Path, module: str, text: str, expected: str) -> None:
    root = tmp_path / "spm_pin"
    for rel in ("__init__.py", "errors.py", "design.py", "kinematics/__init__.py", "kinematics/ik.py"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text("from __future__ import annotations\n")
    target = root / module
    target.parent.mkdir(parents=True, exist_ok=True)
    (target.parent / "__init__.py").touch()
    target.write_text(text)
    found = violations(root)
    assert len(found) == 1 and expected in found[0], found
