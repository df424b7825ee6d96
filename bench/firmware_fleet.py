"""Fleets of real-firmware flights: fly (attitude, rates) beside the autopilot's own controller.

    .venv/bin/python bench/firmware_fleet.py [--runs 3] [--autopilots px4,ardupilot]
        [--kinds attitude,rates,anchor] [--mission configs/missions/paper_square.yaml]
        [--out out/firmware] [--write docs/firmware.md] [--vehicle px4=VEHICLE.yaml ...]

Every flight gets its own launcher run (``../shared/firmware/<autopilot>/run --workdir
OUT/<autopilot>/<kind>/<n>``): PX4 logs its ULog only until the first disarm, and one boot
per flight keeps the runs independent. ``attitude`` and ``rates`` are ``mcopter-offboard
fly --output KIND`` with the autopilot's vehicle file (configs/px4_sih_quadx.yaml,
configs/arducopter_sitl_quad.yaml); ``anchor`` is bench/anchor.py (the autopilot's own
position controller on the same plan). Per flight: outcome and exit code; the RMSE and the
largest error over trajectory time [2 s, end] against the autopilot's estimate and against
the simulator's truth (PX4 ULog ground truth, ArduPilot SIM/SIM2 of the BIN log, read by
bench/anchor.py's readers); the largest tilt while airborne; arming -> airborne (0.1 m);
touchdown -> disarm (fly); the state rate fly's loop ran at. ``--write`` replaces the
``--heading`` section (default ``## Fleet``) of the markdown file with the table (median
and worst of each cell) and the command.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

import anchor  # noqa: E402
from sections import write_section  # noqa: E402

from mcopter_offboard.metrics import SETTLE_S  # noqa: E402
from mcopter_offboard.offboard.phase import Phase  # noqa: E402

FIRMWARE = ROOT.parent / "shared" / "firmware"
SETUP = {
    "px4": {
        "run": [str(FIRMWARE / "px4-sih" / "run")],
        "connect": "udpin:127.0.0.1:14540",
        "config": "configs/px4_sih_quadx.yaml",
        "truth": anchor.px4_truth,
    },
    "ardupilot": {
        "run": [str(FIRMWARE / "arducopter-sitl" / "run"), "--param", "GUID_OPTIONS=8"],
        "connect": "tcp:127.0.0.1:5760",
        "config": "configs/arducopter_sitl_quad.yaml",
        "truth": anchor.ardupilot_truth,
    },
}
FLIGHT_LIMIT_S = 400.0
AIR_PHASES = (Phase.TAKEOFF, Phase.SETTLE, Phase.TRAJECTORY, Phase.LAND, Phase.HOLD)
AIR_PHASES += (Phase.FAULT_LAND, Phase.BLIND_HOLD)
AIRBORNE_M = 0.1


def run_flight(
    autopilot: str, kind: str, workdir: Path, mission: Path, config: str | None = None
) -> dict:
    """One launcher run; the flight's metrics (see the module docstring); ``config``: a
    vehicle file instead of the autopilot's own."""
    setup = SETUP[autopilot]
    log = workdir.with_name(workdir.name + "_log")
    if kind == "anchor":
        out = workdir.with_name(workdir.name + ".json")
        command = [sys.executable, str(HERE / "anchor.py"), "--connect", setup["connect"]]
        command += ["--mission", str(mission), "--out", str(out)]
    else:
        command = [str(Path(sys.executable).with_name("mcopter-offboard")), "fly"]
        command += ["--connect", setup["connect"], "--config", config or setup["config"]]
        command += ["--mission", str(mission), "--output", kind, "--arm", "--log", str(log)]
    launcher = [*setup["run"], "--workdir", str(workdir), "--quiet", "--", *command]
    t0 = time.monotonic()
    done = subprocess.run(
        launcher, capture_output=True, text=True, timeout=FLIGHT_LIMIT_S, cwd=ROOT, check=False
    )
    row: dict[str, object] = {"exit": done.returncode, "wall_s": time.monotonic() - t0}
    if kind == "anchor":
        row.update(_anchor_row(out))
    else:
        row.update(fly_row(log, workdir, setup))
    return row


def rescore(out: Path) -> dict[tuple[str, str], list[dict]]:
    """The rows of ``out/fleet.json`` scored again from the logs left in ``out``."""
    saved = json.loads((out / "fleet.json").read_text())
    rows: dict[tuple[str, str], list[dict]] = {}
    for key, runs in saved.items():
        autopilot, kind = key.split("/")
        for n, old in enumerate(runs):
            workdir = out / autopilot / kind / str(n)
            new = (
                _anchor_row(workdir.with_name(f"{n}.json"))
                if kind == "anchor"
                else fly_row(workdir.with_name(f"{n}_log"), workdir, SETUP[autopilot])
            )
            rows.setdefault((autopilot, kind), []).append({**old, **new})
    return rows


def _anchor_row(path: Path) -> dict:
    if not path.exists():
        return {"outcome": "no result"}
    r = json.loads(path.read_text())
    truth = r.get("truth") or {}
    return {
        "outcome": r.get("outcome"),
        "rmse_m": r.get("rmse_m"),
        "max_m": r.get("max_err_m"),
        "truth_rmse_m": truth.get("rmse_m"),
        "truth_max_m": truth.get("max_err_m"),
        "tilt_deg": r.get("max_tilt_flight_deg"),
        "airborne_s": r.get("time_to_airborne_s"),
    }


def fly_row(log: Path, workdir: Path, setup: dict | None) -> dict:
    """The metrics of one ``fly`` flight from its log (see the module docstring); with
    ``setup`` also against the firmware's truth log in ``workdir``."""
    if not (log / "meta.json").exists():
        return {"outcome": "no log"}
    meta = json.loads((log / "meta.json").read_text())
    c = dict(np.load(log / "flight.npz"))
    row: dict[str, object] = {"outcome": meta["outcome"], "rate_hz": meta.get("loop_rate_hz")}
    t0 = meta.get("trajectory_t0_vehicle_s")
    if t0 is None:
        return row
    t, phase = c["t_vehicle_s"], c["phase"]
    fresh = (c["trigger"] == 0) & (phase == Phase.TRAJECTORY) & (c["t_traj_s"] >= SETTLE_S)
    err = np.linalg.norm(c["p_enu"][fresh] - c["ref_p_enu"][fresh], axis=1)
    row.update({"rmse_m": _rms(err), "max_m": float(err.max()) if err.size else None})
    q = c["q_enu_flu"]
    # in the air (not DISARM: SIH has no rotational ground contact, an armed vehicle at idle
    # can tip over on the ground while PX4's land detector makes up its mind)
    airborne = np.isin(phase, list(AIR_PHASES))
    tilt = np.degrees(np.arccos(np.clip(1 - 2 * (q[:, 1] ** 2 + q[:, 2] ** 2), -1, 1)))
    row["tilt_deg"] = float(np.nanmax(tilt[airborne])) if airborne.any() else None
    row.update(_times(c, t))
    if setup is None:
        return row
    try:
        tt, p_true, _ = setup["truth"](workdir)
        ref_rows = (phase == Phase.TRAJECTORY) & (c["trigger"] == 0)
        in_window = (tt - t0 >= SETTLE_S) & (tt - t0 <= meta["trajectory_duration_s"])
        in_window &= (tt >= t[ref_rows].min()) & (tt <= t[ref_rows].max())
        ref = np.stack(
            [np.interp(tt[in_window], t[ref_rows], c["ref_p_enu"][ref_rows, i]) for i in range(3)],
            axis=1,
        )
        true_err = np.linalg.norm(p_true[in_window] - ref, axis=1)
        row.update({"truth_rmse_m": _rms(true_err), "truth_max_m": float(true_err.max())})
    except Exception as exc:  # an unreadable truth log is a result, not a crash
        row["truth_error"] = f"{type(exc).__name__}: {exc}"
    return row


def _times(c: dict, t: np.ndarray) -> dict:
    """arming -> airborne (0.1 m above the take-off point) and touchdown -> disarm [s]."""
    phase = c["phase"]
    out: dict[str, float | None] = {"airborne_s": None, "disarm_s": None}
    took = np.flatnonzero(phase == Phase.TAKEOFF)
    if took.size:
        z0 = c["p_enu"][took[0], 2]
        up = np.flatnonzero((c["p_enu"][:, 2] > z0 + AIRBORNE_M) & (np.arange(len(t)) > took[0]))
        out["airborne_s"] = float(t[up[0]] - t[took[0]]) if up.size else None
    disarm = np.flatnonzero(phase == Phase.DISARM)
    if disarm.size:
        mono = c["t_mono_s"]
        out["disarm_s"] = float(mono[disarm[-1]] - mono[disarm[0]])
    return out


def _rms(err: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(err**2))) if err.size else None


def cell(values: list, scale: float = 1.0, fmt: str = "{:.0f}") -> str:
    """``median / worst`` of the finite values, scaled and formatted; ``-`` if none."""
    v = [x * scale for x in values if isinstance(x, int | float) and math.isfinite(x)]
    if not v:
        return "-"
    return f"{fmt.format(statistics.median(v))} / {fmt.format(max(v))}"


def table(rows: dict[tuple[str, str], list[dict]], command: str, heading: str) -> str:
    """The markdown section: one line per (autopilot, kind), median / worst of the runs."""
    head = (
        "| autopilot | flown by | landed | RMSE est. [mm] | max est. [mm] | RMSE truth [mm] "
        "| max truth [mm] | max tilt [deg] | arm -> airborne [s] | touchdown -> disarm [s] "
        "| state rate [Hz] |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    )
    lines = [heading, "", f"Median / worst of each cell. Command: `{command}`", "", head]
    for (autopilot, kind), runs in rows.items():
        who = "own position controller (anchor)" if kind == "anchor" else f"fly --output {kind}"
        landed = sum(1 for r in runs if r.get("outcome") == "landed")
        lines.append(
            f"| {autopilot} | {who} | {landed} of {len(runs)} "
            f"| {cell([r.get('rmse_m') for r in runs], 1e3)} "
            f"| {cell([r.get('max_m') for r in runs], 1e3)} "
            f"| {cell([r.get('truth_rmse_m') for r in runs], 1e3)} "
            f"| {cell([r.get('truth_max_m') for r in runs], 1e3)} "
            f"| {cell([r.get('tilt_deg') for r in runs], fmt='{:.1f}')} "
            f"| {cell([r.get('airborne_s') for r in runs], fmt='{:.2f}')} "
            f"| {cell([r.get('disarm_s') for r in runs], fmt='{:.2f}')} "
            f"| {cell([r.get('rate_hz') for r in runs])} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--autopilots", default="px4,ardupilot")
    ap.add_argument("--kinds", default="attitude,rates,anchor")
    ap.add_argument("--mission", type=Path, default=ROOT / "configs/missions/paper_square.yaml")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "firmware")
    ap.add_argument("--write", type=Path, help="markdown file whose HEADING section is replaced")
    ap.add_argument("--heading", default="## Fleet", help="the section's heading line")
    ap.add_argument(
        "--rescore", action="store_true",
        help="fly nothing: score again the flights of OUT/fleet.json from their logs",
    )  # fmt: skip
    ap.add_argument(
        "--vehicle", action="append", default=[], metavar="AUTOPILOT=YAML",
        help="fly this vehicle file on that autopilot (default: configs/<its quad>.yaml)",
    )  # fmt: skip
    args = ap.parse_args(argv)
    configs = dict(v.split("=", 1) for v in args.vehicle)
    rows: dict[tuple[str, str], list[dict]] = {}
    if args.rescore:
        rows = rescore(args.out)
    for autopilot in args.autopilots.split(",") if not args.rescore else ():
        for kind in args.kinds.split(","):
            for n in range(args.runs):
                workdir = args.out / autopilot / kind / str(n)
                for stale in (workdir, workdir.with_name(f"{n}_log")):
                    shutil.rmtree(stale, ignore_errors=True)  # the launchers want a new dir
                workdir.parent.mkdir(parents=True, exist_ok=True)
                config = configs.get(autopilot)
                row = run_flight(autopilot, kind, workdir, args.mission.resolve(), config)
                rows.setdefault((autopilot, kind), []).append(row)
                print(json.dumps({"autopilot": autopilot, "kind": kind, "run": n, **row}))
    (args.out / "fleet.json").write_text(
        json.dumps({f"{a}/{k}": v for (a, k), v in rows.items()}, indent=2) + "\n"
    )
    argv_text = " ".join(argv if argv is not None else sys.argv[1:])
    command = f".venv/bin/python bench/firmware_fleet.py {argv_text}".strip()
    text = table(rows, command, args.heading)
    print(text)
    if args.write:
        write_section(args.write, args.heading, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
