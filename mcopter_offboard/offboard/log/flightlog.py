"""The columnar flight log: one row per control cycle, saved as ``flight.npz``.

Columns (n = cycles; frames ENU/FLU; every array float64 unless said):

=========================  ======  ========================================================
column                     shape   meaning
=========================  ======  ========================================================
t_mono_s                   (n,)    companion monotonic time of the cycle [s]
t_vehicle_s                (n,)    vehicle clock of the state used [s]
t_mission_s                (n,)    vehicle time since take-off started [s] (NaN before)
t_traj_s                   (n,)    vehicle time since the trajectory started [s] (NaN before)
phase                      (n,)    int, :class:`~mcopter_offboard.offboard.mission.plan.Phase`
trigger                    (n,)    int, 0 = fresh state, 1 = deadline watchdog
state_age_s                (n,)    age of the state sample used [s]
p_enu, v_enu               (n,3)   measured position [m], velocity [m/s]
q_enu_flu                  (n,4)   measured attitude (w, x, y, z)
w_flu                      (n,3)   measured body rates [rad/s]
ref_p_enu, ref_v_enu       (n,3)   reference position [m], velocity [m/s]
ref_a_enu                  (n,3)   reference acceleration [m/s^2]
ref_j_enu                  (n,3)   reference jerk [m/s^3]
ref_yaw_rad                (n,)    reference heading [rad]
ref_yaw_rate_rad_s         (n,)    reference heading rate [rad/s]
cmd_thrust_n               (n,)    controller's collective thrust, before clipping [N]
cmd_torque_flu_nm          (n,3)   controller's body torque [N m]
cmd_q_enu_flu_d            (n,4)   controller's desired attitude
cmd_w_flu_d                (n,3)   controller's body-rate feedforward [rad/s]
cmd_rotor_speeds_rad_s     (n,r)   controller's rotor speeds [rad/s]
saturated                  (n,)    1 if the allocation clipped
out_thrust_n               (n,)    thrust sent, safety-clipped and hover-corrected [N]
out_thrust_norm            (n,)    normalised thrust sent [0, 1] (NaN for rotors output)
out_q_enu_flu              (n,4)   attitude sent (after tilt clipping)
out_w_flu                  (n,3)   body rates sent [rad/s]
out_controls               (n,8)   SET_ACTUATOR_CONTROL_TARGET controls / rotor commands
hover_thrust_norm          (n,)    online hover-thrust estimate [0, 1]
thrust_scale               (n,)    estimated real / modelled thrust [-]
latency_s                  (n,)    state received -> setpoint sent [s] (NaN if nothing sent)
compute_s                  (n,)    cycle start -> setpoint sent [s]
timesync_offset_s          (n,)    vehicle clock - companion clock [s] (NaN unknown)
timesync_synced            (n,)    1 when the clocks run at the same rate
diag_<name>                (n,..)  the controller's ``diagnostics()``, flattened
=========================  ======  ========================================================

The ``ref_*``, ``cmd_*``, ``saturated`` and ``diag_*`` columns are the shared schema of
:mod:`mcopter_offboard.logschema` (``simulate`` writes them under the same names). Logs
written before it named the setpoint ``sp_*`` (``sp_saturated``): :func:`load_log` reads them
under the new names (:data:`RENAMED`).

``meta.json`` next to it holds the run's description (vehicle, mission, controller, output,
rate, autopilot, outcome, exit code, timing summary, link counters, log write failures).

Crash-safe form: while the flight runs, :class:`ChunkSpool` appends the new rows every
``CHUNK_INTERVAL_S`` to ``flight.chunks`` and ``meta.json`` is rewritten (atomically) at the
start (``"outcome": "in_flight"``) and at each phase change. After a SIGKILL or a full disk
:func:`load_log` reads the rows up to the last complete chunk. At a normal end
``flight.npz`` and the final ``meta.json`` are written (each to a temporary file renamed
into place) and ``flight.chunks`` is removed.

``flight.chunks``: the 8 bytes ``MCFCHK1\n``, then chunks of ``<4sIQI`` (``b"CHNK"``,
header length, payload length, CRC-32 of header + payload), a JSON header
``{"row0": first row, "rows": n, "encoding": "zlib", "columns": [[name, [shape...]], ...]}``
and the payload: each column's n rows as C-ordered float64, in the header's order,
zlib-compressed. A column new in a chunk
is NaN in the rows before it.
"""

from __future__ import annotations

import contextlib
import json
import os
import struct
import time
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ...logschema import DIAG_PREFIX, diagnostic_leaves
from ..link import tlog
from ..link.tlog import LogHealth

NPZ_NAME = "flight.npz"
META_NAME = "meta.json"
CHUNKS_NAME = "flight.chunks"
#: new rows reach flight.chunks at least this often [s] ...
CHUNK_INTERVAL_S = 0.5
#: ... or when this many are waiting
CHUNK_MAX_ROWS = 4096
_CHUNKS_MAGIC = b"MCFCHK1\n"
_CHUNK_HEAD = struct.Struct("<4sIQI")
_CHUNK_TAG = b"CHNK"
#: a chunk header or payload beyond this is corruption, not data [bytes]
_CHUNK_LIMIT = 1 << 31


#: the setpoint's column names in logs written before the shared schema -> today's
RENAMED = {
    "sp_thrust_n": "cmd_thrust_n",
    "sp_torque_flu_nm": "cmd_torque_flu_nm",
    "sp_q_enu_flu_d": "cmd_q_enu_flu_d",
    "sp_w_flu_d": "cmd_w_flu_d",
    "sp_rotor_speeds_rad_s": "cmd_rotor_speeds_rad_s",
    "sp_saturated": "saturated",
}


class LogReadError(ValueError):
    """A log directory that cannot be read: the message is one line naming why."""


class FlightRecorder:
    """Rows of named values in preallocated float64 columns (NaN where a row lacks a key).

    One numpy buffer per column, doubled when full: a row costs a few array stores and
    creates no lasting Python objects, so the log adds nothing for the garbage collector
    to walk during a long flight.
    """

    def __init__(self, capacity: int = 4096) -> None:
        self._columns: dict[str, np.ndarray] = {}
        self._rows = 0
        self._capacity = capacity
        self._spool: ChunkSpool | None = None
        self._on_chunk: Callable[[], None] | None = None

    def spool_to(self, spool: ChunkSpool, on_chunk: Callable[[], None] | None = None) -> None:
        """Append the rows to ``spool`` as they come (every chunk interval); ``on_chunk``
        runs after each chunk (periodic log upkeep: tlog flush, meta.json)."""
        self._spool = spool
        self._on_chunk = on_chunk

    def flush_spool(self) -> None:
        """Write the rows not yet spooled now (never raises: failures go to its health)."""
        spool = self._spool
        if spool is None:
            return
        spool.write(self._columns, self._rows)
        if self._on_chunk is not None:
            try:
                self._on_chunk()
            except Exception as exc:  # log upkeep must never take the flight down
                spool.health.failed("log upkeep", exc)

    def close_spool(self) -> None:
        """The last rows to the spool, then close it."""
        if self._spool is not None:
            self.flush_spool()
            self._spool.close()
            self._spool = None

    def __len__(self) -> int:
        return self._rows

    def add(self, row: dict[str, object]) -> None:
        """Append one row; a key missing in a row gets NaN of the column's shape."""
        i = self._rows
        if i == self._capacity:
            self._grow()
        for key, value in row.items():
            col = self._columns.get(key)
            if col is None:
                col = self._new_column(key, value)
                if col is None:
                    continue
            try:
                col[i] = value
            except (ValueError, TypeError):
                continue  # a value of another shape than the column's: left NaN
        self._rows = i + 1
        if self._spool is not None and self._spool.due(self._rows):
            self.flush_spool()

    def _new_column(self, key: str, value: object) -> np.ndarray | None:
        try:
            shape = np.shape(np.asarray(value, dtype=float))
        except (ValueError, TypeError):
            return None
        col = np.full((self._capacity, *shape), np.nan)
        self._columns[key] = col
        return col

    def _grow(self) -> None:
        self._capacity *= 2
        for key, col in self._columns.items():
            bigger = np.full((self._capacity, *col.shape[1:]), np.nan)
            bigger[: self._rows] = col[: self._rows]
            self._columns[key] = bigger

    def add_diagnostics(self, diag: object, row: dict[str, object]) -> None:
        """A controller's ``diagnostics()`` into ``diag_<name>`` entries of ``row``
        (:func:`~mcopter_offboard.logschema.diagnostic_leaves`)."""
        for name, leaf in diagnostic_leaves(diag):
            row[DIAG_PREFIX + name] = leaf

    def arrays(self) -> dict[str, np.ndarray]:
        """The columns, trimmed to the rows recorded (copies)."""
        return {key: col[: self._rows].copy() for key, col in self._columns.items()}


class ChunkSpool(tlog.LogFile):
    """Appends the recorder's new rows to ``flight.chunks`` (format in the module text).

    Opening, writing and closing never raise: the first failure is reported through
    ``health`` and stops the spool (the rows stay in memory for ``flight.npz``); each chunk
    after it is counted as lost.
    """

    def __init__(
        self,
        path: str | Path,
        health: LogHealth,
        *,
        interval_s: float = CHUNK_INTERVAL_S,
        max_rows: int = CHUNK_MAX_ROWS,
    ) -> None:
        super().__init__(path, health, None)
        self.interval_s = interval_s
        self.max_rows = max_rows
        self.chunks = 0
        self._row0 = 0
        self._next_mono_s = time.monotonic() + interval_s
        try:
            self._file = tlog.open_log_file(self.path, "wb")
            self._file.write(_CHUNKS_MAGIC)
            self._file.flush()
        except OSError as exc:
            self._fail(exc)

    @property
    def rows(self) -> int:
        """Rows handed to the file so far."""
        return self._row0

    def due(self, rows: int) -> bool:
        """True when the rows up to ``rows`` should go out now."""
        return rows - self._row0 >= self.max_rows or time.monotonic() >= self._next_mono_s

    def write(self, columns: dict[str, np.ndarray], rows: int) -> None:
        """Append rows ``self.rows .. rows`` of ``columns`` as one chunk and flush it."""
        self._next_mono_s = time.monotonic() + self.interval_s
        row0 = self._row0
        if rows <= row0:
            return
        self._row0 = rows
        if not self._open_or_dropped():
            return
        try:
            self._file.write(encode_chunk(columns, row0, rows))
            self._file.flush()
            self.chunks += 1
        except (OSError, ValueError) as exc:
            self._fail(exc)

    def discard(self) -> None:
        """Remove the file (``flight.npz`` holds it all now)."""
        self.close()
        with contextlib.suppress(OSError):
            self.path.unlink()


def encode_chunk(columns: dict[str, np.ndarray], row0: int, rows: int) -> bytes:
    """One ``flight.chunks`` chunk: rows ``row0 .. rows`` of every column."""
    names = []
    parts = []
    for name, col in columns.items():
        part = np.ascontiguousarray(col[row0:rows], dtype=np.float64)
        names.append([name, list(part.shape[1:])])
        parts.append(part.tobytes())
    head = {"row0": row0, "rows": rows - row0, "encoding": "zlib", "columns": names}
    header = json.dumps(head).encode()
    payload = zlib.compress(b"".join(parts), 1)  # about 8x smaller, 0.4 ms per 0.5 s
    crc = zlib.crc32(payload, zlib.crc32(header))
    return _CHUNK_HEAD.pack(_CHUNK_TAG, len(header), len(payload), crc) + header + payload


def read_chunks(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """The rows of a ``flight.chunks`` file up to its last complete, intact chunk.

    Returns the columns and what was read: ``chunks``, ``rows``, ``dropped_bytes`` (an
    incomplete or corrupt tail) and ``stopped`` (why reading stopped before the end, or "").
    Raises :class:`LogReadError` if the file is not a chunk file.
    """
    path = Path(path)
    data = path.read_bytes()
    if not data.startswith(_CHUNKS_MAGIC):
        what = "empty (0 bytes)" if not data else "not a flight.chunks file"
        raise LogReadError(f"{path.name} is {what}")
    pos = len(_CHUNKS_MAGIC)
    chunks: list[tuple[dict, bytes]] = []
    rows = 0
    stopped = ""
    while pos < len(data):
        stopped = _chunk_problem(data, pos, rows)
        if stopped:
            break
        _tag, hlen, plen, _crc = _CHUNK_HEAD.unpack_from(data, pos)
        start = pos + _CHUNK_HEAD.size
        header = json.loads(data[start : start + hlen])
        chunks.append((header, zlib.decompress(data[start + hlen : start + hlen + plen])))
        rows += header["rows"]
        pos = start + hlen + plen
    info = {"chunks": len(chunks), "rows": rows, "dropped_bytes": len(data) - pos}
    info["stopped"] = stopped
    return _assemble(chunks, rows), info


def _chunk_problem(data: bytes, pos: int, rows: int) -> str:
    """Why the chunk at ``pos`` cannot be read ("" if it can)."""
    if len(data) - pos < _CHUNK_HEAD.size:
        return "incomplete chunk"
    tag, hlen, plen, crc = _CHUNK_HEAD.unpack_from(data, pos)
    if tag != _CHUNK_TAG or hlen > _CHUNK_LIMIT or plen > _CHUNK_LIMIT:
        return "corrupt chunk"
    start = pos + _CHUNK_HEAD.size
    if len(data) - start < hlen + plen:
        return "incomplete chunk"
    header, payload = data[start : start + hlen], data[start + hlen : start + hlen + plen]
    if zlib.crc32(payload, zlib.crc32(header)) != crc:
        return "corrupt chunk (CRC)"
    try:
        head = json.loads(header)
        n = int(head["rows"])
        ok = head["row0"] == rows and n > 0 and head["encoding"] == "zlib"
        size = sum(n * 8 * int(np.prod(shape, dtype=np.int64)) for _, shape in head["columns"])
        ok = ok and len(zlib.decompress(payload)) == size
    except (ValueError, KeyError, TypeError, zlib.error):
        return "corrupt chunk (header)"
    return "" if ok else "corrupt chunk (header)"


def _assemble(chunks: list[tuple[dict, bytes]], rows: int) -> dict[str, np.ndarray]:
    columns: dict[str, np.ndarray] = {}
    for header, payload in chunks:
        r0, n = header["row0"], header["rows"]
        offset = 0
        for name, shape in header["columns"]:
            count = n * int(np.prod(shape, dtype=np.int64))
            block = np.frombuffer(payload, np.float64, count, offset).reshape(n, *shape)
            offset += count * 8
            col = columns.get(name)
            if col is None or col.shape[1:] != block.shape[1:]:
                if col is not None:
                    continue  # a column cannot change shape: keep the first
                col = columns[name] = np.full((rows, *shape), np.nan)
            col[r0 : r0 + n] = block
    return columns


def _write_atomic(path: Path, write: Callable[[object], None]) -> None:
    """Write ``path`` through a temporary file renamed into place: never half a file."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        with tlog.open_log_file(tmp, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_meta(directory: str | Path, meta: dict) -> None:
    """Write ``meta.json`` atomically (raises OSError)."""
    text = json.dumps(meta, indent=2, default=_json_default).encode()
    _write_atomic(Path(directory) / META_NAME, lambda f: f.write(text))


def save_log(directory: str | Path, columns: dict[str, np.ndarray], meta: dict) -> Path:
    """Write ``flight.npz`` and ``meta.json`` into ``directory`` (each to a temporary file
    renamed into place); returns the npz path. Raises the first OSError, after trying both
    (a meta.json that fits on a full disk still says how the flight ended)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / NPZ_NAME
    first: OSError | None = None
    try:
        _write_atomic(path, lambda f: np.savez_compressed(f, **columns))
    except OSError as exc:
        first = exc
    try:
        write_meta(directory, meta)
    except OSError as exc:
        first = first or exc
    if first is not None:
        raise first
    return path


def load_log(directory: str | Path) -> tuple[dict[str, np.ndarray], dict]:
    """Read back a log directory: ``flight.npz`` (or, when the flight did not finish
    writing it, the rows of ``flight.chunks``) and ``meta.json``.

    A log read from ``flight.chunks`` has ``meta["log_partial"]`` (chunks, rows, bytes of
    an incomplete tail dropped). Raises :class:`LogReadError` (a ValueError, one line) for
    a directory without a readable log, an empty, truncated or corrupt file.
    """
    directory = Path(directory)
    if not directory.is_dir():
        what = "no such directory" if not directory.exists() else "not a directory"
        raise LogReadError(what)
    meta = _load_meta(directory / META_NAME)
    npz, chunks = directory / NPZ_NAME, directory / CHUNKS_NAME
    problem = ""
    if npz.exists():
        try:
            return _renamed(_load_npz(npz)), meta
        except LogReadError as exc:
            problem = str(exc)
            if not chunks.exists():
                raise
    if not chunks.exists():
        raise LogReadError(f"no {NPZ_NAME} (nor {CHUNKS_NAME}) in it")
    try:
        columns, info = read_chunks(chunks)
    except OSError as exc:
        raise LogReadError(f"{CHUNKS_NAME}: {tlog.describe_error(exc)}") from None
    if not info["rows"]:
        raise LogReadError(f"{CHUNKS_NAME} holds no complete chunk of rows{_also(problem)}")
    meta["log_partial"] = {"source": CHUNKS_NAME, **info, "npz_problem": problem}
    return _renamed(columns), meta


def _renamed(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The columns under the shared schema's names (a log written before it: :data:`RENAMED`)."""
    return {RENAMED.get(name, name): col for name, col in columns.items()}


def _also(problem: str) -> str:
    return f" (and {problem})" if problem else ""


def _load_npz(path: Path) -> dict[str, np.ndarray]:
    size = path.stat().st_size
    if size == 0:
        raise LogReadError(f"{path.name} is empty (0 bytes)")
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise LogReadError(f"{path.name} is not an npz archive")
        with data:
            columns = {k: np.asarray(data[k]) for k in data.files}
    except LogReadError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise LogReadError(
            f"{path.name} ({size} bytes) is truncated or corrupt: {tlog.describe_error(exc)}"
        ) from None
    return columns


def _load_meta(path: Path) -> dict:
    if not path.exists():
        return {}
    try:
        meta = json.loads(path.read_bytes())
    except OSError as exc:
        raise LogReadError(f"{path.name}: {tlog.describe_error(exc)}") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        raise LogReadError(f"{path.name} is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise LogReadError(f"{path.name} is not a JSON object")
    return meta


def _json_default(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.floating | np.integer):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return str(value)
