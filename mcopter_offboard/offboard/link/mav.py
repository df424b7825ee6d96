"""The MAVLink link of the offboard process: always MAVLink 2, never blocking.

pymavlink speaks MAVLink 1 unless ``MAVLINK20=1`` is set before it is imported (v1 drops
extension fields and cannot sign), so this module sets it and re-selects the dialect if
pymavlink was imported earlier. :class:`Link` wraps one pymavlink connection: it drains
received frames without blocking (``select`` with a timeout is the only wait), stamps each
message with the monotonic time of its receipt, writes every frame in both directions to a
``.tlog`` and optionally signs (MAVLink 2 signing, key from a file or an environment
variable, never from the command line).
"""

from __future__ import annotations

import contextlib
import errno
import os
import select
import socket
import struct
import sys
import time
from dataclasses import dataclass

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":  # imported before us, as MAVLink 1
    mavutil.set_dialect("ardupilotmega")

from ... import connection, signing
from ...connection import ConnectionSpec
from ..errors import ConnectionStringError, LinkError
from .tlog import TlogWriter

#: The pymavlink dialect module in use (ardupilotmega: common plus ArduPilot's messages).
mavlink = mavutil.mavlink

#: Linux SO_TIMESTAMPNS / SCM_TIMESTAMPNS (not exported by Python's socket module).
SO_TIMESTAMPNS = 35
#: Our identity on the link: a companion computer (MAV_COMP_ID_ONBOARD_COMPUTER).
DEFAULT_SOURCE_SYSTEM = 255
DEFAULT_SOURCE_COMPONENT = 191


def parse_connection(text: str) -> ConnectionSpec:
    """A connection string of :mod:`mcopter_offboard.connection`'s grammar (blanks around it
    ignored); raise :class:`ConnectionStringError` (exit 2) if bad."""
    text = text.strip()
    try:
        return connection.parse_connection(text)
    except connection.ConnectionStringError as exc:
        more = f" (or {connection.MORE_SERIAL_FORMS})" if "serial" in str(exc) else ""
        raise ConnectionStringError(f"bad connection string {text!r}: {exc}{more}") from None


def load_signing_key(*, key_file: str | None = None, key_env: str | None = None) -> bytes | None:
    """:func:`mcopter_offboard.signing.load_signing_key`, its errors as :class:`LinkError`."""
    try:
        return signing.load_signing_key(key_file=key_file, key_env=key_env)
    except signing.SigningKeyError as exc:
        raise LinkError(str(exc)) from None


@dataclass(slots=True)
class LinkStats:
    """Counters of one link."""

    rx_messages: int = 0
    tx_messages: int = 0
    bad_data: int = 0
    rejected_signatures: int = 0
    #: frames from another UDP address than the adopted vehicle's (dropped)
    foreign_frames: int = 0


class Link:
    """One pymavlink connection, MAVLink 2, non-blocking, logged to a ``.tlog``.

    ``recv()`` returns ``(rx_mono_s, message)`` pairs already waiting (never waits);
    ``wait(timeout_s)`` is the only wait (``select``). ``send(msg)`` packs, signs and writes
    an encoded message (``link.mav.<name>_encode(...)``). Monotonic times are
    ``time.monotonic()`` seconds.
    """

    def __init__(
        self,
        spec: ConnectionSpec,
        *,
        source_system: int = DEFAULT_SOURCE_SYSTEM,
        source_component: int = DEFAULT_SOURCE_COMPONENT,
        signing_key: bytes | None = None,
        tlog: TlogWriter | None = None,
    ) -> None:
        self.spec = spec
        self.stats = LinkStats()
        self.closed_by_peer = False
        self._tlog = tlog
        self._conn = _open(spec, source_system, source_component)
        self._patch_tcp_prints()
        self.last_write_mono_s = -1.0
        self._wrap_write()
        self._datagram_rx: float | None = None
        self._head_rx: float | None = None
        #: UDP: the sender of the last datagram read, the sender of each (system, component)'s
        #: last HEARTBEAT, and the adopted vehicle's address (see :meth:`pin_peer`)
        self._datagram_addr: tuple | None = None
        self._heartbeat_addr: dict[tuple[int, int], tuple] = {}
        self.peer_address: tuple | None = None
        self.kernel_timestamps = self._enable_kernel_timestamps()
        self.mav = self._conn.mav
        self.mav.set_send_callback(self._on_send)
        if signing_key is not None:
            self._conn.setup_signing(
                signing_key, sign_outgoing=True, allow_unsigned_callback=self._allow_unsigned
            )
        self.signed = signing_key is not None

    # -- identity -----------------------------------------------------------------------
    @property
    def tlog(self) -> TlogWriter | None:
        """The telemetry log every frame goes to (None: none)."""
        return self._tlog

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The bound (host, port) of a UDP/TCP socket, e.g. for ``udpin:127.0.0.1:0``."""
        sock = getattr(self._conn, "port", None)
        if isinstance(sock, socket.socket):
            try:
                return sock.getsockname()[:2]
            except OSError:
                return None
        return None

    def fileno(self) -> int | None:
        fd = getattr(self._conn, "fd", None)
        return fd if isinstance(fd, int) and fd >= 0 else None

    # -- I/O ------------------------------------------------------------------------------
    def wait(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` [s] for data; True if something is readable."""
        fd = self.fileno()
        timeout_s = max(0.0, timeout_s)
        if fd is None:
            time.sleep(min(timeout_s, 0.001))
            return True
        try:
            readable, _, _ = select.select([fd], [], [], timeout_s)
        except (OSError, ValueError):
            return False
        return bool(readable)

    def recv(self, max_messages: int = 256) -> list[tuple[float, object]]:
        """Every message already received (at most ``max_messages``), without waiting."""
        out: list[tuple[float, object]] = []
        for _ in range(max_messages):
            t_pick = time.monotonic()
            buffered = self.mav.buf_len() > 0
            self._datagram_rx = None
            try:
                msg = self._conn.recv_msg()
            except mavlink.MAVError:
                self.stats.bad_data += 1
                continue
            except OSError:
                self.closed_by_peer = True
                break
            if msg is None:
                if not self.wait(0.0) or self.closed_by_peer:
                    break
                continue
            if msg.get_type() == "BAD_DATA":
                self.stats.bad_data += 1
                if "signature" in str(getattr(msg, "reason", "")).lower():
                    self.stats.rejected_signatures += 1
                continue
            if not self._from_peer(msg):
                continue
            self.stats.rx_messages += 1
            if self._tlog is not None:
                self._tlog.write(msg.get_msgbuf())
            out.append((self._arrival(t_pick, buffered), msg))
        return out

    def _arrival(self, t_pick: float, buffered: bool) -> float:
        """Monotonic arrival time of the message just parsed.

        With kernel timestamps (UDP on Linux): the datagram's arrival at the host, so the
        time a datagram waited in the socket while we were busy counts; a message parsed
        from bytes left over from an earlier datagram gets that datagram's time. Without:
        the moment we picked it up.
        """
        new = self._datagram_rx
        if buffered:
            t = self._head_rx if self._head_rx is not None else t_pick
        else:
            t = new if new is not None else t_pick
        if self.mav.buf_len() > 0:
            self._head_rx = new if new is not None else (self._head_rx if buffered else t)
        else:
            self._head_rx = None
        return min(t, t_pick)

    def pin_peer(self, system: int, component: int) -> bool:
        """UDP: from now on, accept frames only from the address that sent the HEARTBEAT of
        ``(system, component)`` and send only to it (pymavlink's udpin sends to every address
        that ever sent a datagram). False if that address is not known (TCP, serial, no
        kernel-timestamp receive path)."""
        addr = self._heartbeat_addr.get((system, component))
        if addr is None:
            return False
        self.peer_address = addr
        return True

    def _from_peer(self, msg: object) -> bool:
        """Record a HEARTBEAT's sender; once pinned, False for a frame from elsewhere."""
        addr = self._datagram_addr
        if addr is None:
            return True
        if self.peer_address is not None and addr != self.peer_address:
            self.stats.foreign_frames += 1
            return False
        if msg.get_type() == "HEARTBEAT":
            if len(self._heartbeat_addr) >= 64:
                self._heartbeat_addr.clear()
            self._heartbeat_addr[(msg.get_srcSystem(), msg.get_srcComponent())] = addr
        return True

    def send(self, msg: object) -> None:
        """Pack (and sign) one encoded message and write it to the link."""
        self.mav.send(msg)

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._conn.close()
        if self._tlog is not None:
            self._tlog.close()

    # -- internals ------------------------------------------------------------------------
    def _on_send(self, msg: object) -> None:
        self.stats.tx_messages += 1
        if self._tlog is not None:
            self._tlog.write(msg.get_msgbuf())

    def _allow_unsigned(self, _mav: object, msg_id: int) -> bool:
        """With signing on, only RADIO_STATUS (from the local radio) may come unsigned."""
        return msg_id == mavlink.MAVLINK_MSG_ID_RADIO_STATUS

    def _enable_kernel_timestamps(self) -> bool:
        """UDP on Linux: ask for SO_TIMESTAMPNS and read datagrams with ``recvmsg``."""
        conn = self._conn
        sock = getattr(conn, "port", None)
        if not (
            sys.platform.startswith("linux")
            and isinstance(sock, socket.socket)
            and sock.type == socket.SOCK_DGRAM
            and hasattr(conn, "udp_server")
        ):
            return False
        try:
            sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        except OSError:
            return False
        space = socket.CMSG_SPACE(16)

        def recv(n: int | None = None) -> bytes:
            try:
                data, ancillary, _flags, addr = sock.recvmsg(mavutil.UDP_MAX_PACKET_LEN, space)
            except OSError as exc:
                if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.ECONNREFUSED):
                    return b""
                raise
            self._datagram_addr = addr
            if conn.udp_server:
                conn.clients.add(addr)
                conn.clients_last_alive[addr] = time.time()
            elif conn.broadcast:
                conn.last_address = addr
            for level, kind, raw in ancillary:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(raw) >= 16:
                    sec, nsec = struct.unpack("qq", raw[:16])
                    self._datagram_rx = time.monotonic() - (time.time() - (sec + nsec * 1e-9))
            return data

        conn.recv = recv
        return True

    def _wrap_write(self) -> None:
        """Stamp the monotonic time just before each frame is handed to the OS: a loopback
        ``sendto`` may return only after the woken receiver has run, which is not ours."""
        write = self._conn.write

        def timed_write(buf: bytes) -> object:
            self.last_write_mono_s = time.monotonic()
            peer = self.peer_address
            if peer is not None and getattr(self._conn, "udp_server", False):
                with contextlib.suppress(OSError):  # as pymavlink's write
                    self._conn.port.sendto(buf, peer)
                return None
            return write(buf)

        self._conn.write = timed_write

    def _patch_tcp_prints(self) -> None:
        """pymavlink's TCP classes print and retry on EOF: turn that into a flag instead."""

        def peer_closed() -> None:
            self.closed_by_peer = True

        for name in ("handle_eof", "handle_disconnect"):
            if hasattr(self._conn, name):
                setattr(self._conn, name, peer_closed)


def _open(spec: ConnectionSpec, source_system: int, source_component: int) -> object:
    """Open the pymavlink connection; every failure becomes a :class:`LinkError`."""
    kwargs: dict[str, object] = {
        "source_system": source_system,
        "source_component": source_component,
        "dialect": "ardupilotmega",
        "autoreconnect": False,
    }
    if spec.kind == "serial":
        try:
            import serial  # noqa: F401
        except ImportError:
            raise LinkError(
                f"cannot open {spec.device}: serial links need pyserial (pip install pyserial)"
            ) from None
        kwargs["baud"] = spec.baud
    if spec.kind == "tcp":
        kwargs["retries"] = 0
    try:
        conn = mavutil.mavlink_connection(spec.url, **kwargs)
    except (OSError, ValueError) as exc:
        raise LinkError(
            f"cannot open {spec.url}: {getattr(exc, 'strerror', None) or exc}"
        ) from None
    except Exception as exc:  # pyserial's SerialException and friends
        raise LinkError(f"cannot open {spec.url}: {exc}") from None
    return conn


def is_signed_frame(frame: bytes | bytearray) -> bool:
    """True for a MAVLink 2 frame with the signed flag (incompat_flags bit 0)."""
    return len(frame) > 2 and frame[0] == 0xFD and bool(frame[2] & 0x01)
