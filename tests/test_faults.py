"""Issue 10 through the fault-injection harness (tests/faultproxy.py): the real ``fly`` and
``mcopter-sim --lockstep`` with the proxy between them. Only rows that the scripted-vehicle
and simulator-core tests (test_offboard_monitors, test_sim_hardening, test_flight_logging)
do not already cover: a one-way link delay through a real link is the latency monitor's
exit code, not "landed"; loss with reordering still lands; a real full disk (a 1 MiB tmpfs,
root only) lands. The whole table: bench/faults.py -> docs/reliability.md.

Load-proof: lockstep flights; the only wall-clock quantity is the proxy's delay, which a
loaded machine can only lengthen (the latency it causes is asserted from below)."""

from __future__ import annotations

import itertools
import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

import pytest
from faultproxy import HOST, FaultProxy, Faults, lockstep_mission, run_flight


def _on_ground_disarmed(flight: object) -> bool:
    return flight.armed_at_end is False and abs(flight.height_at_end_m) < 0.05


def test_the_proxy_loses_duplicates_reorders_and_delays_as_asked() -> None:
    """The harness itself: seeded faults on plain datagrams (no MAVLink needed)."""
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind((HOST, 0))
    faults = Faults(loss=0.2, duplicate=0.2, reorder=0.2, delay_s=0.01)
    got: list[tuple[int, float]] = []

    def drain(wait_s: float) -> None:  # read as we go: a socket buffer holds ~270 of them
        sink.settimeout(wait_s)
        while True:
            try:
                data, _ = sink.recvfrom(64)
            except (TimeoutError, BlockingIOError):
                return
            got.append((int.from_bytes(data, "little"), time.monotonic()))

    with FaultProxy(sink.getsockname()[1], to_client=faults, seed=7) as proxy:
        src = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sent_at: dict[int, float] = {}
        for k in range(300):
            sent_at[k] = time.monotonic()
            src.sendto(k.to_bytes(4, "little"), (HOST, proxy.port))
            drain(0.0005)
        c = proxy.down.counters
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and (
            c.received < 300 or len(got) < c.received - c.lost + c.duplicated
        ):
            drain(0.05)
        src.close()
    sink.close()
    assert c.received == 300 and 30 < c.lost < 90 and 30 < c.duplicated < 90
    assert c.reordered > 20 and len(got) == 300 - c.lost + c.duplicated
    order = [k for k, _ in got]
    assert any(b < a for a, b in itertools.pairwise(order))  # reordered
    assert all(t - sent_at[k] >= 0.01 for k, t in got)  # the delay, from below


def test_a_20_ms_one_way_delay_is_the_latency_monitor_not_landed(tmp_path: Path) -> None:
    """Issue 10 item 2: 20 ms each way ended 'landed, exit 0' with 188-301 mm RMSE. Now the
    TIMESYNC round trip (>= 40 ms) exceeds max_link_latency_s (30 ms): hold, land, exit 10."""
    mission = lockstep_mission(
        tmp_path / "m.yaml", trajectory_duration_s=4.0, max_link_latency_s=0.03
    )
    f = run_flight(
        tmp_path, to_client=Faults(delay_s=0.02), to_vehicle=Faults(delay_s=0.02),
        mission=mission, timeout_s=240,
    )  # fmt: skip
    assert f.returncode == 10, f.stderr
    assert f.meta["outcome"] != "landed" and f.meta["exit_code"] == 10
    assert f.meta["link_latency_max_s"] >= 0.04  # two 20 ms legs at least
    assert "latency" in f.stderr and "Traceback" not in f.stderr
    assert _on_ground_disarmed(f), (f.armed_at_end, f.height_at_end_m)


def test_ten_percent_loss_with_reordering_still_lands(tmp_path: Path) -> None:
    # HEARTBEATs are lost like the rest: lost state is sent again by the lockstep simulator
    # when fly's watchdog re-sends, and the first HEARTBEAT after arming is awaited on the
    # vehicle's clock as well as the wall's.
    mission = lockstep_mission(tmp_path / "m.yaml", trajectory_duration_s=6.0)
    faults = Faults(loss=0.1, reorder=0.1)
    f = run_flight(
        tmp_path, to_client=faults, to_vehicle=faults, seed=1, mission=mission, timeout_s=240
    )
    up, down = f.proxy["to_vehicle"], f.proxy["to_client"]
    assert min(up["lost"], down["lost"], up["reordered"], down["reordered"]) > 100, f.proxy
    assert f.returncode == 0 and f.meta["outcome"] == "landed", f.stderr
    assert f.metrics["trajectory_s"] >= 6.0 and f.metrics["rmse_mm"] < 5.0, f.metrics
    assert _on_ground_disarmed(f) and "Traceback" not in f.stderr


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a tmpfs needs root")
def test_a_real_full_disk_mid_flight_lands(tmp_path: Path) -> None:
    """--log on a 1 MiB tmpfs (the tlog alone is about 2 MB): one warning, the flight goes
    on and lands, disarmed; the controller log is readable up to the disk's end."""
    mnt = tmp_path / "tmpfs"
    mnt.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mnt)],
        capture_output=True, text=True,
    )  # fmt: skip
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {r.stderr.strip()}")
    try:
        mission = lockstep_mission(tmp_path / "m.yaml", trajectory_duration_s=6.0)
        f = run_flight(tmp_path / "run", mission=mission, log_dir=mnt / "log", timeout_s=240)
        free = shutil.disk_usage(mnt).free
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)
    assert free < 64 * 1024  # the disk did fill
    assert f.returncode == 0, f.stderr
    assert "No space left on device" in f.stderr and "Traceback" not in f.stderr
    assert _on_ground_disarmed(f)
    assert f.metrics.get("rows", 0) > 0  # read before the unmount
