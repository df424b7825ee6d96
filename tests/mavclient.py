"""Client-side helpers for flying the simulator over loopback (tests and bench/; not shipped).

:func:`free_udp_port` picks a free port on 127.0.0.1; :class:`MavClient` is a pymavlink
``udpin`` client (MAVLink 2, system 255 / component 190 like a ground station) with
bounded waits; :func:`serve` runs a :class:`~mcopter_sim.mavlink.server.SimServer` in a
thread, sending to that client, and always stops it.
"""

from __future__ import annotations

import math
import os
import select
import socket
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil

from mcopter_sim.mavlink.core import VehicleCore
from mcopter_sim.mavlink.server import SimServer

if TYPE_CHECKING:
    from mcopter_sim.mavlink.dialect import mavlink


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class MavClient:
    """A MAVLink 2 client listening on ``udpin:127.0.0.1:port``."""

    def __init__(self, port: int, source_system: int = 255, source_component: int = 190) -> None:
        self.conn = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port}",
            source_system=source_system,
            source_component=source_component,
        )
        self.mav = self.conn.mav
        self.target = (1, 1)

    def close(self) -> None:
        self.conn.close()

    def recv(self, timeout_s: float = 0.1) -> mavlink.MAVLink_message | None:
        """The next message, or None after ``timeout_s`` (waits in select, no polling)."""
        deadline = time.monotonic() + timeout_s
        while True:
            msg = self.conn.recv_match(blocking=False)
            if msg is not None:
                return msg
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            select.select([self.conn.port], [], [], min(left, 0.05))

    def wait(
        self,
        kind: str | tuple[str, ...],
        timeout_s: float = 5.0,
        condition: Callable[[mavlink.MAVLink_message], bool] | None = None,
        on_other: Callable[[mavlink.MAVLink_message], None] | None = None,
    ) -> mavlink.MAVLink_message:
        """The first message of ``kind`` (meeting ``condition``); TimeoutError otherwise."""
        kinds = (kind,) if isinstance(kind, str) else kind
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(deadline - time.monotonic())
            if msg is None:
                break
            if msg.get_type() in kinds and (condition is None or condition(msg)):
                return msg
            if on_other is not None:
                on_other(msg)
        raise TimeoutError(f"no {kinds} within {timeout_s} s")

    def command(
        self,
        command: int,
        *params: float,
        timeout_s: float = 3.0,
        target: tuple[int, int] | None = None,
    ) -> mavlink.MAVLink_message:
        """COMMAND_LONG with up to 7 params (default 0); the matching COMMAND_ACK."""
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        ts, tc = target if target is not None else self.target
        self.mav.command_long_send(ts, tc, command, 0, *p)
        return self.wait("COMMAND_ACK", timeout_s, lambda m: m.command == command)

    def attitude_target(
        self,
        q_ned_frd: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
        thrust: float = 0.5,
        type_mask: int = 7,
        rates_frd: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        """SET_ATTITUDE_TARGET (type_mask 7: attitude + thrust)."""
        self.mav.set_attitude_target_send(
            0, *self.target, type_mask, [float(c) for c in q_ned_frd], *rates_frd, thrust
        )

    def param(self, name: str, timeout_s: float = 3.0) -> mavlink.MAVLink_message:
        """PARAM_REQUEST_READ by name -> PARAM_VALUE."""
        self.mav.param_request_read_send(*self.target, name.encode(), -1)
        return self.wait("PARAM_VALUE", timeout_s, lambda m: m.param_id == name)


#: q_ned_frd of the plant's default heading: ENU yaw 0 (east) is NED yaw 90 deg.
Q_EAST = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))


class LockstepPilot:
    """A lockstep client: one SET_ATTITUDE_TARGET (level, nose east) per fresh
    LOCAL_POSITION_NED sample, thrust from an altitude PD:
    ``a = 2 (z_ref - z) - 2.8 climb`` (clipped to +-3 m/s^2), ``u = u_hover (g + a) / g``.
    Request LOCAL_POSITION_NED at the control rate first (SET_MESSAGE_INTERVAL)."""

    def __init__(self, client: MavClient, hover_u: float, g: float = 9.81) -> None:
        self.c = client
        self.hover_u = hover_u
        self.g = g
        self.last_ms = -1
        self.z = 0.0
        self.climb = 0.0
        self.t_ms = 0
        self.acks: dict[int, int] = {}
        self.texts: list[tuple[int, str]] = []
        self.heartbeat: mavlink.MAVLink_message | None = None
        self.sent = 0

    def _other(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if kind == "COMMAND_ACK":
            self.acks[msg.command] = msg.result
        elif kind == "STATUSTEXT":
            self.texts.append((self.t_ms, msg.text))
        elif kind == "HEARTBEAT":
            self.heartbeat = msg

    def sample(self, timeout_s: float = 2.0) -> mavlink.MAVLink_message:
        """Wait for the next (newer) LOCAL_POSITION_NED."""
        msg = self.c.wait(
            "LOCAL_POSITION_NED", timeout_s, lambda m: m.time_boot_ms > self.last_ms, self._other
        )
        self.last_ms = self.t_ms = msg.time_boot_ms
        self.z, self.climb = -msg.z, -msg.vz
        return msg

    def fly(
        self,
        seconds: float,
        z_ref: float | None,
        commands: Iterable[tuple[float, int, Sequence[float]]] = (),
    ) -> None:
        """``seconds`` of simulated time (None: zero thrust); ``commands`` =
        [(t_from_start_s, command, params)] sent as COMMAND_LONG on the way."""
        pending = sorted(commands)
        t0 = self.t_ms
        while self.t_ms - t0 < seconds * 1000:
            while pending and self.t_ms - t0 >= pending[0][0] * 1000:
                _, cmd, params = pending.pop(0)
                p = [float(x) for x in params] + [0.0] * (7 - len(params))
                self.c.mav.command_long_send(*self.c.target, cmd, 0, *p)
            if z_ref is None:
                u = 0.0
            else:
                a = max(min(2.0 * (z_ref - self.z) - 2.8 * self.climb, 3.0), -3.0)
                u = self.hover_u * (self.g + a) / self.g
            self.c.attitude_target(Q_EAST, thrust=u)
            self.sent += 1
            self.sample()

    @classmethod
    def take_off(cls, client: MavClient, period_us: int = 4000) -> LockstepPilot:
        """Wait for the vehicle, read MPC_THR_HOVER, stream, enter OFFBOARD and arm."""
        client.wait("HEARTBEAT", 5.0)
        hover = client.param("MPC_THR_HOVER").param_value
        ack = client.command(511, 32, period_us)  # LOCAL_POSITION_NED
        if ack.result != 0:
            raise RuntimeError(f"SET_MESSAGE_INTERVAL refused ({ack.result})")
        pilot = cls(client, hover)
        pilot.sample()
        pilot.fly(0.3, None, [(0.1, 176, (1, 6, 0)), (0.2, 400, (1,))])
        if pilot.acks != {176: 0, 400: 0}:
            raise RuntimeError(f"OFFBOARD / arm refused: {pilot.acks}")
        return pilot


@contextmanager
def serve(
    core: VehicleCore, *, lockstep: bool = False, speed: float = 1.0, **server_kwargs
) -> Iterator[tuple[SimServer, MavClient]]:
    """A server thread sending to a fresh client on a free port; both closed on exit."""
    port = free_udp_port()
    client = MavClient(port)
    server = SimServer(
        core, f"udpout:127.0.0.1:{port}", lockstep=lockstep, speed=speed, **server_kwargs
    )
    try:
        server.start()
        yield server, client
    finally:
        server.stop()
        client.close()
    if server.error is not None:
        raise server.error
