"""Telemetry log (``.tlog``) of the whole MAVLink traffic, as MAVProxy writes it, and what
every log writer of a flight shares: :class:`LogHealth` (a failed write is a warning and a
counter, never an exception in the flight loop), :func:`open_log_file` and :class:`LogFile`
(a file that stops at its first failed write).

Each record is an 8-byte big-endian unsigned timestamp in microseconds since the Unix epoch
(wall clock) followed by the raw MAVLink frame exactly as it crossed the link (header,
payload, CRC and, when signed, the 13-byte signature). pymavlink's ``mavlogdump.py`` and
``mavutil.mavlink_connection("file.tlog")`` read it; both directions are in the one file.

The file is buffered and flushed to the kernel at least every ``flush_interval_s`` (on the
next frame written or the next control cycle after it), so a killed process loses at most
that much traffic. A write that fails (disk full, I/O error) stops the tlog there: the
failure is reported once through :class:`LogHealth` and every frame after it is counted as
lost; the caller never sees the OSError.
"""

from __future__ import annotations

import contextlib
import struct
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

_STAMP = struct.Struct(">Q")
#: the tlog reaches the kernel at least this often [s]
FLUSH_INTERVAL_S = 0.5


def open_log_file(path: str | Path, mode: str = "wb") -> BinaryIO:
    """Open a log file for binary writing (every log writer of a flight opens through this,
    so a test can put them all on a small simulated disk)."""
    return open(path, mode)


def _stderr_warning(text: str) -> None:
    print(f"mcopter-offboard: {text}", file=sys.stderr, flush=True)


@dataclass
class LogHealth:
    """Write failures of the flight's log files: one warning line for the first, a count.

    ``lost[name]`` counts the records of file ``name`` (tlog frames, row chunks, meta.json
    writes) that failed or were dropped after a failure; ``errors[name]`` is the first
    error of that file.
    """

    echo: Callable[[str], None] = _stderr_warning
    lost: dict[str, int] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    warned: bool = False

    @property
    def failures(self) -> int:
        """Records lost over every log file."""
        return sum(self.lost.values())

    def failed(self, name: str, exc: BaseException) -> None:
        """A write of ``name`` failed with ``exc``: counted; the first one is reported."""
        self.lost[name] = self.lost.get(name, 0) + 1
        if name not in self.errors:
            self.errors[name] = describe_error(exc)
        if not self.warned:
            self.warned = True
            with contextlib.suppress(Exception):  # even a broken stderr stops nothing
                self.echo(
                    f"warning: cannot write {name} ({self.errors[name]}): the log is "
                    "incomplete from here, the flight goes on (failures counted in meta.json)"
                )

    def dropped(self, name: str, n: int = 1) -> None:
        """``n`` records of ``name`` not written, after its failure."""
        self.lost[name] = self.lost.get(name, 0) + n

    def meta(self) -> dict[str, object]:
        """The ``meta.json`` entries: ``log_write_failures`` and ``log_write_errors``."""
        return {
            "log_write_failures": self.failures,
            "log_write_errors": {
                name: {"error": self.errors.get(name, ""), "lost": n}
                for name, n in self.lost.items()
            },
        }

    def summary(self) -> str:
        """One phrase for the final report ("" without failures)."""
        if not self.lost:
            return ""
        first = next(iter(self.errors.items()), ("log", "?"))
        return (
            f"log: {self.failures} write failures ({first[0]}: {first[1]}), the log is incomplete"
        )


def describe_error(exc: BaseException) -> str:
    """``strerror`` of an OSError (e.g. "No space left on device"), else ``str(exc)``."""
    return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__


class LogFile:
    """A log file that stops at its first failed write: reported once through ``health``,
    every write after it counted as dropped; closing never raises. ``file``: open, or None
    (the subclass opens it and calls :meth:`_fail` if that fails)."""

    def __init__(self, path: str | Path, health: LogHealth, file: BinaryIO | None) -> None:
        self.path = Path(path)
        self.health = health
        self._file: BinaryIO | None = file
        self._failed = False

    @property
    def failed(self) -> bool:
        """True once a write failed (the file stops there)."""
        return self._failed

    def _open_or_dropped(self) -> bool:
        """True while the file is open; after a failure, counts the write as dropped."""
        if self._file is None:
            if self._failed:
                self.health.dropped(self.path.name)
            return False
        return True

    def close(self) -> None:
        file, self._file = self._file, None
        if file is None:
            return
        try:
            file.close()
        except (OSError, ValueError) as exc:
            self._file = file
            self._fail(exc)

    def _fail(self, exc: BaseException) -> None:
        """Stop at the first failed write: counted, reported once."""
        self.health.failed(self.path.name, exc)
        self._failed = True
        file, self._file = self._file, None
        if file is not None:
            with contextlib.suppress(Exception):
                file.close()  # its flush fails again: nothing more reaches the file


class TlogWriter(LogFile):
    """Append MAVLink frames with wall-clock timestamps to a ``.tlog`` file.

    ``file`` replaces the file opened at ``path`` (tests); failures go to ``health``.
    Opening raises OSError; writing, flushing and closing never do.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        file: BinaryIO | None = None,
        health: LogHealth | None = None,
        flush_interval_s: float = FLUSH_INTERVAL_S,
    ) -> None:
        if file is None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            file = open_log_file(path, "wb")
        super().__init__(path, health if health is not None else LogHealth(), file)
        self._flush_interval_s = flush_interval_s
        self._next_flush_mono_s = time.monotonic() + flush_interval_s

    def write(self, frame: bytes | bytearray, t_unix_s: float | None = None) -> None:
        """Record one raw frame; ``t_unix_s`` defaults to now (``time.time()``) [s]."""
        if not frame or not self._open_or_dropped():
            return
        t = time.time() if t_unix_s is None else t_unix_s
        try:
            # MAVProxy clears the two low bits of the timestamp; readers rely on nothing else.
            self._file.write(_STAMP.pack(int(t * 1.0e6) & ~3) + bytes(frame))
        except (OSError, ValueError) as exc:  # ValueError: the file was closed under us
            self._fail(exc)
            return
        self.flush_if_due()

    def flush_if_due(self, now_mono_s: float | None = None) -> None:
        """Flush if the last flush is ``flush_interval_s`` old."""
        now = time.monotonic() if now_mono_s is None else now_mono_s
        if self._file is not None and now >= self._next_flush_mono_s:
            self._next_flush_mono_s = now + self._flush_interval_s
            self.flush()

    def flush(self) -> None:
        """Hand what is buffered to the kernel (a failure is counted, not raised)."""
        if self._file is None:
            return
        try:
            self._file.flush()
        except (OSError, ValueError) as exc:
            self._fail(exc)
