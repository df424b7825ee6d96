"""The layering of both packages as a ranked allow-list, checked over the import closure.

Every module of ``mcopter_offboard`` and ``mcopter_sim`` (package dir ``sim/``) belongs to
one *group* (:data:`GROUPS`, first matching prefix wins) and every group has a *rank*. A
module may import a module of its own group or of a group of strictly lower rank (two
groups of one rank never import each other), and a group of :data:`ONLY_REACHES` only
the groups it names. The check runs on the closure of the import
graph: every module reachable from a module through imports (any import statement,
module level or inside a function, and the parent packages Python executes on the way)
must be allowed, so ``control -> metrics -> harness -> mcopter_sim`` fails even when each
hop alone looked harmless. A module in no group fails too: a new module must be placed.

    .venv/bin/python -m pytest tests/test_architecture.py   # the check (docs/architecture.md)
"""

from __future__ import annotations

import ast
from collections import deque
from pathlib import Path

#: (module prefix, group, rank); the first prefix that matches a module wins.
GROUPS: tuple[tuple[str, str, int], ...] = (
    # 0: shared by both packages: the typed YAML schema, frame conversion, MAVLink signing,
    #    the connection-string grammar
    ("mcopter_offboard.config", "shared", 0),
    ("mcopter_offboard.frames", "shared", 0),
    ("mcopter_offboard.signing", "shared", 0),
    ("mcopter_offboard.connection", "shared", 0),
    # 1-4: the algebra, the paper's model, the laws, the reference trajectories
    ("mcopter_offboard.algebra", "algebra", 1),
    ("mcopter_offboard.model", "model", 2),
    ("mcopter_offboard.control", "control", 3),
    ("mcopter_offboard.trajectory", "trajectory", 4),
    # 4: the flight-log columns simulate and fly share (logschema.py: reference, setpoint, diag)
    ("mcopter_offboard.logschema", "logschema", 4),
    # 5: what a law flies: a vehicle over MAVLink (offboard), or the simulator, which knows
    #    nothing of the law's algebra, model or control (it checks them): ONLY_REACHES
    ("mcopter_offboard.offboard", "offboard", 5),
    ("mcopter_sim", "simulator", 5),
    # 6: the law on the simulator's plant in one process
    ("mcopter_offboard.harness", "harness", 6),
    # 7-9: what is computed from flights, fleets of flights, tuning over fleets
    ("mcopter_offboard.metrics", "metrics", 7),
    ("mcopter_offboard.selfcheck", "studies", 8),
    ("mcopter_offboard.figures", "studies", 8),
    ("mcopter_offboard.fleet", "studies", 8),
    ("mcopter_offboard.tune", "tuning", 9),
    # 10-11: the command line
    ("mcopter_offboard.cli", "cli", 10),
    ("mcopter_offboard.commands", "commands", 11),
)

#: Groups that may reach only these groups, whatever their rank.
ONLY_REACHES: dict[str, frozenset[str]] = {"simulator": frozenset({"shared"})}

#: Modules placed by their exact name: the package's own __init__ (a docstring).
EXACT: dict[str, tuple[str, int]] = {"mcopter_offboard": ("shared", 0)}


def module_name(root: Path, path: Path) -> str:
    """The dotted import name of a source file under ``root`` (``sim/`` is ``mcopter_sim``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[0] == "sim":
        parts[0] = "mcopter_sim"
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules(root: Path) -> dict[str, Path]:
    """Every first-party module under ``root``: dotted name -> file."""
    found: dict[str, Path] = {}
    for top in ("mcopter_offboard", "sim"):
        for path in sorted((root / top).rglob("*.py")):
            found[module_name(root, path)] = path
    return found


def group_of(module: str) -> tuple[str, int] | None:
    """(group, rank) of a dotted module name; None if no prefix of :data:`GROUPS` matches."""
    if module in EXACT:
        return EXACT[module]
    for prefix, group, rank in GROUPS:
        if module == prefix or module.startswith(prefix + "."):
            return group, rank
    return None


def imported(root: Path, path: Path, known: dict[str, Path]) -> set[str]:
    """First-party modules that importing ``path`` executes: every import statement's target
    (``from a.b import c`` is ``a.b.c`` if that is a module, else ``a.b``), relative imports
    resolved, and each target's parent packages."""
    parts = module_name(root, path).split(".")
    package = parts if path.name == "__init__.py" else parts[:-1]
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, node.module] if node.module else base)
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    targets: set[str] = set()
    for name in names:
        while name and name not in known:
            name = name.rpartition(".")[0]
        while name:  # the module and the packages Python runs on the way to it
            if name in known:
                targets.add(name)
            name = name.rpartition(".")[0]
    return targets


def violations(root: Path) -> list[str]:
    """Every module without a group, and every module reachable from one that its rank does
    not allow, as ``a -> b -> c: why`` (the shortest import path)."""
    known = modules(root)
    graph = {m: imported(root, p, known) - {m} for m, p in known.items()}
    bad = [f"{m}: in no group of tests/layers.py GROUPS" for m in known if group_of(m) is None]
    for start in sorted(known):
        home = group_of(start)
        if home is None:
            continue
        parent: dict[str, str] = {start: start}
        queue = deque([start])
        while queue:
            here = queue.popleft()
            for nxt in sorted(graph[here]):
                if nxt in parent:
                    continue
                parent[nxt] = here
                queue.append(nxt)
                reason = _forbidden(home, group_of(nxt))
                if reason:
                    bad.append(f"{_path(parent, nxt)}: {reason}")
    return bad


def _forbidden(home: tuple[str, int], there: tuple[str, int] | None) -> str:
    if there is None or there[0] == home[0]:
        return ""
    only = ONLY_REACHES.get(home[0])
    if only is not None and there[0] not in only:
        return f"{home[0]} may reach only {', '.join(sorted(only))}, not {there[0]}"
    if there[1] >= home[1]:
        return f"{home[0]} (rank {home[1]}) may not reach {there[0]} (rank {there[1]})"
    return ""


def _path(parent: dict[str, str], end: str) -> str:
    hops = [end]
    while parent[hops[-1]] != hops[-1]:
        hops.append(parent[hops[-1]])
    return " -> ".join(reversed(hops))
