"""The socket loop around a :class:`~mcopter_sim.mavlink.core.VehicleCore`.

It opens one pymavlink connection (``udpout:127.0.0.1:14540`` by default: send to where a
client listens; ``udpin:``, ``tcp:``, ``tcpin:``, serial devices work too), uses it only
as a byte transport (the core encodes and decodes MAVLink 2 itself) and never binds or
sends anywhere else.

Pacing:

- real time (default): simulated time follows the wall clock times ``speed``, at most
  ``CHUNK_S`` (20 ms) of it between two looks at the socket; if the physics falls more
  than ``MAX_LAG_S`` (0.25 s) behind, the clock is re-anchored 0.25 s ahead of the
  vehicle (``overruns`` counts it): the excess is dropped rather than caught up in a
  burst, and the loop keeps stepping, so a ``speed`` beyond what the CPU can do runs as
  fast as it can.
- lockstep: each valid setpoint message (SET_ATTITUDE_TARGET,
  SET_POSITION_TARGET_LOCAL_NED, SET_ACTUATOR_CONTROL_TARGET) is applied at the current
  simulated time, which then advances by exactly one control period 1 / SIM_CTRL_HZ
  (default: the controller rate of the scenario or vehicle file, 250 Hz); the telemetry
  due in that period goes out before the loop reads the next datagram. When no setpoint
  has arrived for ``lockstep_timeout_s`` of wall time (default 0.5 s), time advances in
  real time (times ``speed``) until one does, so heartbeats, command handling and the
  offboard-loss failsafe never stall. The default is longer than the state-age limit a
  client flies with (0.1-0.3 s), so a client that is descheduled for a while, and
  survives it, finds the vehicle where it left it instead of having flown on its stale
  setpoint (a 0.2 s stall with a 0.1 s timeout turned 9 mm into 39 mm of error).
  Only fresh setpoints step: a re-send or a duplicated datagram does not (see
  :mod:`.core`).

Sources: on UDP each datagram is read with its sender's address, which selects the
core's parser and byte budget for it (:meth:`VehicleCore.receive`). With ``udpin`` the
simulator answers only addresses that sent a frame it obeyed (pymavlink would send the
whole stream to every address that ever sent it a datagram).
"""

from __future__ import annotations

import math
import os
import select
import threading
import time

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil

from .core import VehicleCore

#: Most simulated time advanced between two looks at the socket in real-time mode [s].
CHUNK_S = 0.02
#: Largest lag behind the wall clock before re-anchoring [s].
MAX_LAG_S = 0.25
#: Datagrams handled before simulated time gets its turn (a flood cannot stall the loop).
MAX_DATAGRAMS_PER_TURN = 256
#: Wall time without a setpoint after which lockstep runs in real time [s].
LOCKSTEP_TIMEOUT_S = 0.5


class SimServer:
    """Runs a vehicle core behind a MAVLink connection, in a thread or in the foreground."""

    def __init__(
        self,
        core: VehicleCore,
        connection: str = "udpout:127.0.0.1:14540",
        *,
        lockstep: bool = False,
        speed: float = 1.0,
        spin: bool = False,
        lockstep_timeout_s: float = LOCKSTEP_TIMEOUT_S,
    ) -> None:
        if not (speed > 0 and math.isfinite(speed)):
            raise ValueError(f"speed must be a positive number, got {speed}")
        if not (lockstep_timeout_s > 0 and math.isfinite(lockstep_timeout_s)):
            raise ValueError(
                f"lockstep timeout must be a positive number, got {lockstep_timeout_s}"
            )
        self.core = core
        self.connection = connection
        self.lockstep = lockstep
        self.speed = float(speed)
        self.spin = spin
        self.lockstep_timeout_s = float(lockstep_timeout_s)
        core.lockstep = lockstep
        self.lock = threading.Lock()
        self.overruns = 0
        self.lockstep_steps = 0
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._conn: mavutil.mavfile | None = None

    # -- life cycle ------------------------------------------------------------------
    def open(self) -> None:
        """Open the connection (idempotent)."""
        if self._conn is None:
            self._conn = mavutil.mavlink_connection(
                self.connection, source_system=1, source_component=1, autoreconnect=True
            )

    def start(self) -> SimServer:
        """Open the connection and run the loop in a daemon thread."""
        self.open()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run_safe, name="mcopter-sim", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop the loop, join the thread and close the connection."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None
        self.close()

    def close(self) -> None:
        if self._conn is not None:
            try:
                self._conn.close()
            finally:
                self._conn = None

    def __enter__(self) -> SimServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _run_safe(self) -> None:
        try:
            self.run()
        except BaseException as exc:  # surfaced to the owner through .error
            self.error = exc

    # -- the loop --------------------------------------------------------------------
    def run(self, duration_s: float | None = None) -> None:
        """Serve until :meth:`stop` (or ``duration_s`` of simulated time)."""
        self.open()
        conn, core = self._conn, self.core
        datagram = isinstance(conn, mavutil.mavudp | mavutil.mavmcast)
        udp = isinstance(conn, mavutil.mavudp)
        fd = _fileno(conn)
        anchor_wall, anchor_sim = time.monotonic(), core.t_s
        last_setpoint = -math.inf
        realtime = True
        while not self._stop.is_set():
            if duration_s is not None and core.t_s >= duration_s:
                break
            # 1. input, datagram by datagram; lockstep advances per setpoint
            for _ in range(MAX_DATAGRAMS_PER_TURN):
                data, source = _recvfrom(conn) if udp else (_recv(conn), None)
                if not data:
                    break
                with self.lock:
                    n = core.receive(data, datagram=datagram, source=source)
                    if udp and core.accepted and conn.udp_server:
                        conn.clients.add(source)  # answer only the obeyed
                        conn.clients_last_alive[source] = time.time()
                    if n and self.lockstep:
                        for _ in range(n):
                            core.advance(core.control_period_s)
                        self.lockstep_steps += n
                        last_setpoint = time.monotonic()
                        realtime = False
                self._flush(conn)
            now = time.monotonic()
            # 2. real-time advance (always when not lockstep; in lockstep after the timeout)
            if not self.lockstep or now - last_setpoint >= self.lockstep_timeout_s:
                if not realtime:
                    realtime = True
                    anchor_wall, anchor_sim = now, core.t_s
                target = anchor_sim + (now - anchor_wall) * self.speed
                lag = target - core.t_s
                if lag > MAX_LAG_S:  # drop what is beyond MAX_LAG_S, catch up the rest
                    self.overruns += 1
                    anchor_wall, anchor_sim = now, core.t_s + MAX_LAG_S
                    lag = MAX_LAG_S
                steps = int(min(lag, CHUNK_S) / core.dt_s + 1e-9)
                if steps > 0:
                    with self.lock:
                        for _ in range(steps):
                            core.step()
                    self._flush(conn)
                due_wall = anchor_wall + (core.t_s + core.dt_s - anchor_sim) / self.speed
                wait = min(max(due_wall - time.monotonic(), 0.0), 0.005)
            else:
                wait = max(self.lockstep_timeout_s - (now - last_setpoint), 0.0)
                wait = min(wait, 0.05)
            (_spin_until_readable if self.spin else _wait_readable)(fd, wait)
        self._flush(conn)

    def _flush(self, conn: mavutil.mavfile) -> None:
        with self.lock:
            frames = self.core.take_output()
        for frame in frames:
            conn.write(frame)


def _fileno(conn: mavutil.mavfile) -> int | None:
    for attr in ("port", "fd"):
        obj = getattr(conn, attr, None)
        if obj is None:
            continue
        try:
            return obj if isinstance(obj, int) else obj.fileno()
        except (OSError, AttributeError, ValueError):
            continue
    return None


def _recvfrom(conn: mavutil.mavudp) -> tuple[bytes, object]:
    """One datagram and its sender's address (b"" when none is waiting)."""
    try:
        data, address = conn.port.recvfrom(mavutil.UDP_MAX_PACKET_LEN)
    except (OSError, ValueError):  # EAGAIN, ECONNREFUSED (ICMP of an absent client)...
        return b"", None
    return data, address


def _recv(conn: mavutil.mavfile) -> bytes:
    try:
        data = conn.recv()
    except (OSError, ValueError):
        return b""
    if not data:
        return b""
    return data if isinstance(data, bytes | bytearray) else bytes(data, "latin-1")


def _wait_readable(fd: int | None, timeout_s: float) -> None:
    if timeout_s <= 0.0:
        return
    if fd is None or fd < 0:
        time.sleep(min(timeout_s, 0.001))
        return
    try:
        select.select([fd], [], [], timeout_s)
    except (OSError, ValueError):
        time.sleep(min(timeout_s, 0.001))


def _spin_until_readable(fd: int | None, timeout_s: float) -> None:
    """Busy-wait (non-blocking polls) up to ``timeout_s``: no oversleeping past the due time."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if fd is not None and fd >= 0 and select.select([fd], [], [], 0.0)[0]:
            return
