"""Telemetry log (``.tlog``) of the whole MAVLink traffic, as MAVProxy writes it.

Each record is an 8-byte big-endian unsigned timestamp in microseconds since the Unix epoch
(wall clock) followed by the raw MAVLink frame exactly as it crossed the link (header,
payload, CRC and, when signed, the 13-byte signature). pymavlink's ``mavlogdump.py`` and
``mavutil.mavlink_connection("file.tlog")`` read it; both directions are in the one file.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path
from typing import BinaryIO

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append MAVLink frames with wall-clock timestamps to a ``.tlog`` file."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: BinaryIO | None = open(self.path, "wb")  # noqa: SIM115 (closed in close())

    def write(self, frame: bytes | bytearray, t_unix_s: float | None = None) -> None:
        """Record one raw frame; ``t_unix_s`` defaults to now (``time.time()``) [s]."""
        if self._file is None or not frame:
            return
        t = time.time() if t_unix_s is None else t_unix_s
        # MAVProxy clears the two low bits of the timestamp; readers rely on nothing else.
        self._file.write(_STAMP.pack(int(t * 1.0e6) & ~3) + bytes(frame))

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
