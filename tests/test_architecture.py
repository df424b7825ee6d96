"""One-way dependencies: algebra <- model <- control <- offboard <- cli; the simulator
never imports the controller's algebra, model or control (it checks them independently)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Package -> first-party modules it must never import (directly, in any function).
FORBIDDEN = {
    "mcopter_offboard/algebra.py": ("model", "control", "offboard", "commands", "harness"),
    "mcopter_offboard/model.py": ("control", "offboard", "commands", "harness"),
    "mcopter_offboard/control": ("offboard", "commands", "harness", "mcopter_sim"),
    "mcopter_offboard/trajectory": ("offboard", "commands", "harness", "mcopter_sim"),
    "mcopter_offboard/offboard": ("commands", "harness", "mcopter_sim"),
    "mcopter_offboard/config": ("algebra", "model", "control", "offboard", "mcopter_sim"),
    "mcopter_offboard/frames.py": ("algebra", "model", "control", "offboard", "mcopter_sim"),
    "mcopter_offboard/signing.py": (
        "algebra",
        "model",
        "control",
        "offboard",
        "config",
        "mcopter_sim",
    ),
    "sim": ("algebra", "model", "control", "offboard", "trajectory", "harness", "commands"),
}


def _imports(path: Path) -> set[str]:
    """Absolute dotted names imported by ``path`` (relative imports resolved)."""
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[0] == "sim":
        parts[0] = "mcopter_sim"
    package = parts[:-1]  # the package of a module and of an __init__ alike
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, node.module] if node.module else base)
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def _files(target: str) -> list[Path]:
    path = ROOT / target
    return [path] if path.is_file() else sorted(path.rglob("*.py"))


def _violates(name: str, forbidden: str) -> bool:
    if forbidden == "mcopter_sim":
        return name == "mcopter_sim" or name.startswith("mcopter_sim.")
    full = f"mcopter_offboard.{forbidden}"
    return name == full or name.startswith(full + ".")


@pytest.mark.parametrize("target", sorted(FORBIDDEN))
def test_layer_imports_only_what_it_may(target: str) -> None:
    bad = [
        f"{path.relative_to(ROOT)} imports {name}"
        for path in _files(target)
        for name in sorted(_imports(path))
        if any(_violates(name, f) for f in FORBIDDEN[target])
    ]
    assert bad == []


def test_relative_imports_resolve_so_the_rule_can_fail() -> None:
    """``from ..config import X`` and ``from .motor_sta import Y`` in control/registry.py
    resolve to absolute names; a name in a forbidden layer is caught, a look-alike is not."""
    names = _imports(ROOT / "mcopter_offboard/control/registry.py")
    assert "mcopter_offboard.config.VehicleFile" in names
    assert "mcopter_offboard.control.motor_sta" in names
    assert _violates("mcopter_offboard.offboard.flight", "offboard")
    assert not _violates("mcopter_offboard.offboarding", "offboard")
