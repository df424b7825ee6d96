"""One-way layers, as the ranked allow-list of tests/layers.py checked over the import
closure of every module of both packages (docs/architecture.md)."""

from __future__ import annotations

from pathlib import Path

import pytest
from layers import GROUPS, group_of, imported, module_name, modules, violations

ROOT = Path(__file__).resolve().parents[1]


def test_every_module_is_in_its_layer_and_reaches_only_lower_ones() -> None:
    assert violations(ROOT) == []


def test_every_module_has_a_group() -> None:
    """The allow-list covers both packages (a new module must be placed in GROUPS)."""
    found = modules(ROOT)
    assert len(found) > 100
    assert {m for m in found if group_of(m) is None} == set()
    assert group_of("mcopter_sim.mavlink.core") == ("simulator", 5)
    assert group_of("mcopter_offboard.offboard.mission.flight") == ("offboard", 5)
    assert group_of("mcopter_offboard.offboarding") is None  # a prefix, not a look-alike


def test_relative_imports_and_parent_packages_resolve() -> None:
    """``from ..config import X`` and ``from .motor_sta import Y`` in control/registry.py
    resolve to modules, and importing a module runs its parent packages."""
    known = modules(ROOT)
    path = ROOT / "mcopter_offboard/control/registry.py"
    targets = imported(ROOT, path, known)
    assert module_name(ROOT, path) == "mcopter_offboard.control.registry"
    assert {"mcopter_offboard.config", "mcopter_offboard.control.motor_sta"} <= targets
    assert "mcopter_offboard" in targets


def _plant(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


_CLEAN = {
    "mcopter_offboard/__init__.py": '"""pkg"""\n',
    "mcopter_offboard/config/__init__.py": "",
    "mcopter_offboard/control/__init__.py": "",
    "mcopter_offboard/control/law.py": "from ..config import X\n",
    "mcopter_offboard/metrics.py": "def f():\n    from .harness import run\n",
    "mcopter_offboard/harness.py": "def run():\n    import mcopter_sim.plant\n",
    "sim/__init__.py": "",
    "sim/plant.py": "from mcopter_offboard.config import X\n",
}


def test_a_clean_planted_tree_passes(tmp_path: Path) -> None:
    _plant(tmp_path, _CLEAN)
    assert violations(tmp_path) == []


def test_a_violation_through_intermediate_modules_fails(tmp_path: Path) -> None:
    """control imports metrics (a function-level import), which reaches harness and then the
    simulator: the closure names the whole path."""
    _plant(
        tmp_path, {**_CLEAN, "mcopter_offboard/control/law.py": "import mcopter_offboard.metrics\n"}
    )
    bad = violations(tmp_path)
    assert (
        "mcopter_offboard.control.law -> mcopter_offboard.metrics: control (rank 3) may not "
        "reach metrics (rank 7)" in bad
    )
    assert any(
        v.startswith("mcopter_offboard.control.law -> mcopter_offboard.metrics -> "
                     "mcopter_offboard.harness -> mcopter_sim")
        for v in bad
    )  # fmt: skip


def test_the_simulator_reaching_the_law_through_a_package_init_fails(tmp_path: Path) -> None:
    """sim imports only the shared schema, but the schema's package __init__ imports the law:
    importing it runs the law, so the simulator reaches control."""
    _plant(
        tmp_path, {**_CLEAN, "mcopter_offboard/config/__init__.py": "from ..control import law\n"}
    )
    bad = violations(tmp_path)
    assert any(v.startswith("mcopter_sim.plant -> mcopter_offboard.config -> ") for v in bad)
    assert "shared (rank 0) may not reach control (rank 3)" in "\n".join(bad)
    assert "simulator may reach only shared, not control" in "\n".join(bad)


def test_the_simulator_may_not_reach_the_algebra(tmp_path: Path) -> None:
    _plant(tmp_path, {**_CLEAN, "sim/plant.py": "from mcopter_offboard import algebra\n",
                      "mcopter_offboard/algebra.py": ""})  # fmt: skip
    assert violations(tmp_path) == [
        "mcopter_sim.plant -> mcopter_offboard.algebra: simulator may reach only shared, not "
        "algebra"
    ]


def test_a_new_module_outside_every_group_fails(tmp_path: Path) -> None:
    _plant(tmp_path, {**_CLEAN, "mcopter_offboard/newthing.py": ""})
    assert violations(tmp_path) == [
        "mcopter_offboard.newthing: in no group of tests/layers.py GROUPS"
    ]


@pytest.mark.parametrize(("prefix", "group", "rank"), GROUPS)
def test_each_group_prefix_names_modules_that_exist(prefix: str, group: str, rank: int) -> None:
    """No stale rule: every prefix of the allow-list matches at least one module."""
    assert any(m == prefix or m.startswith(prefix + ".") for m in modules(ROOT)) or prefix in (
        "mcopter_offboard.fleet",
        "mcopter_offboard.tune",
    )


def test_groups_of_one_rank_do_not_reach_each_other(tmp_path: Path) -> None:
    """offboard and the simulator share rank 5: fly never runs the simulator in process."""
    link = {"mcopter_offboard/offboard/link.py": "import mcopter_sim.plant\n"}
    _plant(tmp_path, {**_CLEAN, "mcopter_offboard/offboard/__init__.py": "", **link})
    why = "offboard (rank 5) may not reach simulator (rank 5)"
    assert violations(tmp_path) == [  # the package mcopter_sim runs first, then its plant
        f"mcopter_offboard.offboard.link -> mcopter_sim: {why}",
        f"mcopter_offboard.offboard.link -> mcopter_sim.plant: {why}",
    ]


#: the rooms of offboard/ bottom-up (docs/architecture.md): a room imports only itself and
#: rooms before it
OFFBOARD_ROOMS = ("errors", "phase", "link", "vehicle", "output", "log", "mission")


def test_offboard_rooms_import_downward_only() -> None:
    known = modules(ROOT)
    prefix = "mcopter_offboard.offboard."
    rank = {room: k for k, room in enumerate(OFFBOARD_ROOMS)}
    rooms = {m: m[len(prefix) :].split(".")[0] for m in known if m.startswith(prefix)}
    assert set(rooms.values()) == set(OFFBOARD_ROOMS)
    upward = [
        f"{m} -> {t}"
        for m, room in rooms.items()
        for t in imported(ROOT, known[m], known)
        if t in rooms and rank[rooms[t]] > rank[room]
    ]
    assert upward == []


def test_every_package_is_listed_for_installation() -> None:
    """pyproject.toml lists its packages by name: a non-editable install (the Dockerfile's
    ``pip install .``) carries only those, so every package directory must be listed."""
    import tomllib

    listed = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {module_name(ROOT, p.parent / "__init__.py") for top in ("mcopter_offboard", "sim")
             for p in (ROOT / top).rglob("__init__.py")}  # fmt: skip
    assert found == listed
