"""The real firmware beside ``mcopter-sim --firmware``: the same missions, outputs and vehicle.

    .venv/bin/python bench/firmware.py [--runs 3] [--autopilots px4,ardupilot]
        [--missions paper_square,fast_circle] [--out out/firmware-vs-sim]
        [--firmware-from DIR] [--write docs/firmware.md]

For every (autopilot, mission, output) row - outputs attitude and rates, plus thrust_torque
on PX4 (SET_ACTUATOR_CONTROL_TARGET, which PX4 >= 1.14 ignores and fly refuses) - it flies
``--runs`` flights of ``mcopter-offboard fly`` with the autopilot's vehicle file
(configs/px4_sih_quadx.yaml, configs/arducopter_sitl_quad.yaml):

- firmware: one launcher boot per flight in ../shared/firmware (bench/firmware_fleet.py's
  :func:`run_flight`; skipped, saying so, where ../shared/firmware is absent), or the
  flights already flown under ``--firmware-from DIR`` (``DIR/<autopilot>/<mission>/
  fleet.json`` as bench/firmware_fleet.py ``--out DIR/<autopilot>/<mission>`` leaves it);
- simulator: ``mcopter-sim --firmware --personality P --config VEHICLE --seed N`` in real
  time on a free 127.0.0.1 port, flown with ``fly --connect udpin:...``.

Each flight is scored by :func:`firmware_fleet.fly_row` (outcome, RMSE and largest error
against the state the autopilot reports over trajectory time >= 2 s, largest tilt in the
air, arming -> airborne, touchdown -> disarm, the state rate fly ran at). ``--write``
replaces the ``## Firmware and mcopter-sim side by side`` section of the markdown file
with the table: median / worst per cell, firmware line above the simulator's, and the
verdict (same outcome; simulator RMSE / firmware RMSE within [1/1.5, 1.5]).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # the loopback client of the tests

import firmware_fleet  # noqa: E402
from mavclient import free_udp_port  # noqa: E402
from sections import write_section  # noqa: E402

from mcopter_offboard.commands.demo import stop_simulator  # noqa: E402

HEADING = "## Firmware and mcopter-sim side by side"
OUTPUTS = {"px4": ("attitude", "rates", "thrust_torque"), "ardupilot": ("attitude", "rates")}
#: RMSE ratio simulator / firmware accepted as a prediction (issue 11).
RATIO = 1.5
SIM_FLIGHT_LIMIT_S = 300.0
#: what the firmware's launcher is given, given to the simulator too
SIM_PARAMS = {
    "px4": ["--param", "SIM_MOT_TAU=0.05"],  # SIH_T_TAU: SIH lags the force (px4_sih.yaml)
    # GUID_OPTIONS=8 as fly's docs give it; the yaw rate gains of the SITL's copter.parm
    "ardupilot": [
        *("--param", "GUID_OPTIONS=8"),
        *("--param", "ATC_RAT_YAW_P=0.3", "--param", "ATC_RAT_YAW_I=0.02"),
    ],
}
#: the firmware's own physics / loop rate: SIH's 250 Hz lockstep, ArduCopter's 400 Hz loop
PHYSICS_HZ = {"px4": 250, "ardupilot": 400}
#: what the firmware's simulator adds to the vehicle file: the heading it boots with, SIH's
#: drag and angular damping, the SITL's rotor drag and its 5.7 % of extra thrust
SCENARIO = {
    "px4": ["--scenario", "configs/scenarios/px4_sih.yaml"],
    "ardupilot": ["--scenario", "configs/scenarios/arducopter_sitl.yaml"],
}


def sim_flight(autopilot: str, kind: str, mission: Path, seed: int, log: Path) -> dict:
    """One ``fly`` flight against ``mcopter-sim --firmware`` in real time; its metrics."""
    config = firmware_fleet.SETUP[autopilot]["config"]
    port = free_udp_port()
    exe = Path(sys.executable)
    sim = [str(exe.with_name("mcopter-sim")), "--mavlink", f"udpout:127.0.0.1:{port}"]
    sim += ["--config", config, "--personality", autopilot, "--firmware", "--quiet"]
    sim += ["--seed", str(seed), "--physics-rate", str(PHYSICS_HZ[autopilot])]
    sim += SIM_PARAMS[autopilot] + SCENARIO[autopilot]
    fly = [str(exe.with_name("mcopter-offboard")), "fly", "--connect", f"udpin:127.0.0.1:{port}"]
    fly += ["--config", config, "--mission", str(mission), "--output", kind, "--arm"]
    fly += ["--log", str(log)]
    proc = subprocess.Popen(sim, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    try:
        done = subprocess.run(
            fly, cwd=ROOT, capture_output=True, text=True, timeout=SIM_FLIGHT_LIMIT_S, check=False
        )
    finally:
        stop_simulator(proc)
    row: dict[str, object] = {"exit": done.returncode, "wall_s": time.monotonic() - t0}
    row.update(firmware_fleet.fly_row(log, log, None))
    log.with_suffix(".json").write_text(json.dumps(row) + "\n")
    return row


def firmware_rows(args: argparse.Namespace, autopilot: str, mission: Path) -> dict[str, list]:
    """The firmware's flights of one (autopilot, mission): flown now, or read back."""
    if args.firmware_from is not None:
        path = args.firmware_from / autopilot / mission.stem / "fleet.json"
        if not path.exists():
            return {}
        saved = json.loads(path.read_text())
        return {k.split("/")[1]: v for k, v in saved.items()}
    if not firmware_fleet.FIRMWARE.exists():
        print(f"firmware: {firmware_fleet.FIRMWARE} absent, only the simulator flies")
        return {}
    out: dict[str, list] = {}
    for kind in OUTPUTS[autopilot]:
        for n in range(args.runs):
            workdir = args.out / "firmware" / autopilot / mission.stem / kind / str(n)
            for stale in (workdir, workdir.with_name(f"{n}_log")):
                shutil.rmtree(stale, ignore_errors=True)
            workdir.parent.mkdir(parents=True, exist_ok=True)
            row = firmware_fleet.run_flight(autopilot, kind, workdir, mission)
            out.setdefault(kind, []).append(row)
            print(json.dumps({"side": "firmware", "autopilot": autopilot, "kind": kind, **row}))
    return out


def sim_rows(args: argparse.Namespace, autopilot: str, mission: Path) -> dict[str, list]:
    """The simulator's flights of one (autopilot, mission), seeds 0 .. runs - 1 (with
    ``--rescore``, and for outputs not in ``--outputs``: those left in ``OUT/sim``)."""
    out: dict[str, list] = {}
    for kind in OUTPUTS[autopilot]:
        for n in range(args.runs):
            log = args.out / "sim" / autopilot / mission.stem / kind / f"{n}_log"
            if args.rescore or kind not in args.outputs.split(","):
                saved = log.with_suffix(".json")
                old = json.loads(saved.read_text()) if saved.exists() else {}
                out.setdefault(kind, []).append({**old, **firmware_fleet.fly_row(log, log, None)})
                continue
            shutil.rmtree(log, ignore_errors=True)
            log.parent.mkdir(parents=True, exist_ok=True)
            row = sim_flight(autopilot, kind, mission, n, log)
            out.setdefault(kind, []).append(row)
            print(json.dumps({"side": "sim", "autopilot": autopilot, "kind": kind, **row}))
    return out


def _outcomes(runs: list[dict]) -> str:
    """``landed 3 of 3`` or the outcomes counted, e.g. ``setup_failed (exit 2) 3 of 3``."""
    names = [f"{r.get('outcome')} (exit {r.get('exit')})" for r in runs]
    names = ["landed" if n == "landed (exit 0)" else n for n in names]
    common = statistics.mode(names) if names else "-"
    return f"{common} {names.count(common)} of {len(names)}"


def verdict(fw: list[dict], sim: list[dict]) -> str:
    """Same outcome (the most common one) and the RMSE ratio of the medians."""
    if not fw:
        return "no firmware flights"
    same = _outcomes(fw).rsplit(" ", 3)[0] == _outcomes(sim).rsplit(" ", 3)[0]
    text = "outcome equal" if same else "OUTCOME DIFFERS"
    a = [r["rmse_m"] for r in fw if isinstance(r.get("rmse_m"), float)]
    b = [r["rmse_m"] for r in sim if isinstance(r.get("rmse_m"), float)]
    if a and b:
        ratio = statistics.median(b) / statistics.median(a)
        ok = 1.0 / RATIO <= ratio <= RATIO
        text += f", RMSE x{ratio:.2f}" + ("" if ok else " (OUTSIDE 1.5)")
    return text


def table(rows: dict[tuple[str, str, str], dict[str, list]], command: str) -> str:
    """The markdown section (see the module docstring)."""
    cell = firmware_fleet.cell
    head = (
        "| autopilot | mission | output | flown on | outcome | RMSE [mm] | max [mm] "
        "| max tilt [deg] | arm -> airborne [s] | touchdown -> disarm [s] | state rate [Hz] "
        "| verdict |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    )
    lines = [
        HEADING,
        "",
        "One command flies every row on both sides (the firmware where ../shared/firmware "
        "exists): `.venv/bin/python bench/firmware.py --runs 3 --write docs/firmware.md`. "
        "Median / worst of each cell; RMSE and max error against the state the autopilot "
        "reports, trajectory time >= 2 s; verdict: same most common outcome, and the "
        "simulator's median RMSE over the firmware's. This table: "
        f"`{command}` (firmware flights of bench/firmware_fleet.py in DIR, simulator "
        "flights of bench/firmware.py, scored again from their logs).",
        "",
        head,
    ]
    for (autopilot, mission, kind), sides in rows.items():
        for side in ("firmware", "sim"):
            runs = sides.get(side, [])
            if not runs:
                continue
            what = "verdict" if side == "sim" else ""
            lines.append(
                f"| {autopilot} | {mission} | {kind} "
                f"| {'firmware' if side == 'firmware' else 'mcopter-sim --firmware'} "
                f"| {_outcomes(runs)} "
                f"| {cell([r.get('rmse_m') for r in runs], 1e3)} "
                f"| {cell([r.get('max_m') for r in runs], 1e3)} "
                f"| {cell([r.get('tilt_deg') for r in runs], fmt='{:.1f}')} "
                f"| {cell([r.get('airborne_s') for r in runs], fmt='{:.2f}')} "
                f"| {cell([r.get('disarm_s') for r in runs], fmt='{:.2f}')} "
                f"| {cell([r.get('rate_hz') for r in runs])} "
                f"| {verdict(sides.get('firmware', []), runs) if what else ''} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--autopilots", default="px4,ardupilot")
    ap.add_argument("--missions", default="paper_square,fast_circle")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "firmware-vs-sim")
    ap.add_argument(
        "--outputs", default="attitude,rates,thrust_torque",
        help="the outputs the simulator flies now (the others: scored from OUT's logs)",
    )  # fmt: skip
    ap.add_argument(
        "--firmware-from", type=Path, metavar="DIR",
        help="read the firmware's flights from DIR/<autopilot>/<mission>/fleet.json",
    )  # fmt: skip
    ap.add_argument(
        "--rescore", action="store_true",
        help="fly nothing on the simulator: score again its flights left in OUT",
    )  # fmt: skip
    ap.add_argument("--write", type=Path, help=f"markdown file whose {HEADING!r} is replaced")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    rows: dict[tuple[str, str, str], dict[str, list]] = {}
    for autopilot in args.autopilots.split(","):
        if autopilot not in OUTPUTS:
            ap.error(f"--autopilots: unknown autopilot {autopilot!r} (px4, ardupilot)")
        for name in args.missions.split(","):
            mission = ROOT / "configs" / "missions" / f"{name}.yaml"
            if not mission.exists():
                ap.error(f"--missions: no {mission}")
            fw = firmware_rows(args, autopilot, mission)
            sim = sim_rows(args, autopilot, mission)
            for kind in OUTPUTS[autopilot]:
                rows[(autopilot, name, kind)] = {"firmware": fw.get(kind, []), "sim": sim[kind]}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "side_by_side.json").write_text(
        json.dumps({"/".join(k): v for k, v in rows.items()}, indent=2) + "\n"
    )
    argv_text = " ".join(argv if argv is not None else sys.argv[1:])
    text = table(rows, f".venv/bin/python bench/firmware.py {argv_text}".strip())
    print(text)
    if args.write:
        write_section(args.write, HEADING, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
