"""Open the link, fly, save the logs, close: the whole of one ``fly`` run as a function.

With a log directory the log is crash-safe while the flight runs (:class:`LiveLog`):
``meta.json`` at the start (``"outcome": "in_flight"``) and at each phase change, the rows
in ``flight.chunks`` every 0.5 s, the tlog flushed as often. Logging never takes the flight
down: a failed write is one warning line and a count (``log_write_failures`` in
``meta.json`` and a note in the result's message); the flight goes on and lands.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ...config import VehicleFile
from ...config.mission import MissionConfig
from ...control.interface import Controller
from .. import errors
from ..errors import LinkError, OffboardError
from ..link.mav import Link, parse_connection
from ..link.tlog import LogHealth, TlogWriter, describe_error
from ..log.flightlog import CHUNKS_NAME, NPZ_NAME, ChunkSpool, save_log, write_meta
from .flight import Flight, FlightResult, FlyOptions

TLOG_NAME = "mavlink.tlog"


def open_link(connect: str, *, signing_key: bytes | None, log_dir: Path | None) -> Link:
    """Validate the connection string and open it, logging to ``log_dir/mavlink.tlog``.

    Raises :class:`~..errors.LinkError` (exit 2) if ``log_dir`` cannot be created or written.
    """
    spec = parse_connection(connect)
    tlog = None
    if log_dir is not None:
        try:
            tlog = TlogWriter(Path(log_dir) / TLOG_NAME)
        except OSError as exc:
            raise LinkError(
                f"log directory {log_dir}: cannot write {TLOG_NAME} ({exc.strerror or exc})"
            ) from None
    try:
        return Link(spec, signing_key=signing_key, tlog=tlog)
    except OffboardError:
        if tlog is not None:
            tlog.close()
        raise


class LiveLog:
    """The crash-safe side of a flight's log while it flies (see the module text)."""

    def __init__(self, flight: Flight, link: Link, log_dir: Path) -> None:
        self.flight = flight
        self.dir = Path(log_dir)
        self.tlog: TlogWriter | None = link.tlog
        self.health = self.tlog.health if self.tlog is not None else LogHealth()
        self.health.echo = flight.options.echo
        self.spool = ChunkSpool(self.dir / CHUNKS_NAME, self.health)
        self._base = flight.result().meta  # nothing recorded yet: cheap
        self._phase: object = None
        flight.recorder.spool_to(self.spool, on_chunk=self.tick)
        self.write_meta()

    def tick(self) -> None:
        """After each chunk: the tlog to the kernel, meta.json when the phase changed."""
        if self.tlog is not None:
            self.tlog.flush_if_due()
        if self.flight.machine.phase != self._phase:
            self.write_meta()

    def write_meta(self) -> None:
        """``meta.json`` as known so far, ``"outcome": "in_flight"`` (never raises)."""
        flight = self.flight
        self._phase = phase = flight.machine.phase
        plan, view = flight.plan, flight.view
        meta = dict(self._base)
        meta.update(
            outcome="in_flight",
            exit_code=None,
            message=f"the flight was in {phase.name} when this was written",
            phase=phase.name,
            autopilot=view.personality.name if view.personality else None,
            trajectory_t0_vehicle_s=plan.trajectory_t0_s if plan else None,
            trajectory_duration_s=plan.trajectory_duration_s if plan else None,
            rows=len(flight.recorder),
        )
        meta.update(self.health.meta())
        try:
            write_meta(self.dir, meta)
        except OSError as exc:
            self.health.failed("meta.json", exc)

    def finish(self) -> None:
        """The last rows to ``flight.chunks``, the tlog to the kernel."""
        self.flight.recorder.close_spool()
        if self.tlog is not None:
            self.tlog.flush()

    def note(self, result: FlightResult) -> None:
        """The failure count into ``result`` (meta and the message's final report)."""
        if not self.health.lost:
            return
        result.meta.update(self.health.meta())
        text = self.health.summary()
        result.message = f"{result.message}; {text}" if result.message else text


def fly_on_link(
    link: Link,
    vehicle_file: VehicleFile,
    mission: MissionConfig,
    controller: Controller,
    options: FlyOptions,
) -> FlightResult:
    """Fly on an open link; the flight log is written even if set-up fails half-way."""
    flight = Flight(link, vehicle_file, mission, controller, options)
    live = LiveLog(flight, link, options.log_dir) if options.log_dir is not None else None
    result: FlightResult | None = None
    try:
        result = flight.run()
        return result
    except OffboardError as exc:
        result = FlightResult(exc.exit_code, "setup_failed", str(exc))
        raise
    except Exception as exc:  # a bug: logged as such, never as the default "landed"
        text = f"internal error: {type(exc).__name__}: {exc}"
        result = FlightResult(errors.EXIT_INTERNAL, "internal_error", text)
        raise
    finally:
        try:
            if live is not None:
                _save(flight, result, options, live)
        finally:
            link.close()
            if live is not None and result is not None:
                live.note(result)


def _save(
    flight: Flight, result: FlightResult | None, options: FlyOptions, live: LiveLog | None = None
) -> None:
    """Write the flight log; a full disk or a directory gone mid-flight is reported (one
    line, unless a log write failed before), counted, and does not hide how the flight
    ended."""
    if live is not None:
        live.finish()
    final = _logged_result(flight, result)
    health = live.health if live is not None else LogHealth(echo=options.echo)
    final.meta.update(health.meta())
    try:
        save_log(options.log_dir, final.columns, final.meta)
    except OSError as exc:
        if not health.warned:
            health.warned = True
            options.echo(
                f"could not write the flight log to {options.log_dir}: {describe_error(exc)}"
            )
        health.failed(NPZ_NAME, exc)
    else:
        if live is not None:
            live.spool.discard()


def _logged_result(flight: Flight, result: FlightResult | None) -> FlightResult:
    """What the log records: ``result`` if it has rows, else what the flight recorded so
    far under ``result``'s exit code, outcome and message (a set-up failure), if any."""
    if result is not None and result.columns:
        return result
    final = flight.result()
    if result is None:
        return final
    outcome = {
        "exit_code": result.exit_code,
        "outcome": result.outcome,
        "message": result.message,
    }
    final.meta.update(outcome)
    return dataclasses.replace(final, **outcome)


def fly(
    connect: str,
    vehicle_file: VehicleFile,
    mission: MissionConfig,
    controller: Controller,
    options: FlyOptions,
    *,
    signing_key: bytes | None = None,
) -> FlightResult:
    """Open ``connect`` (a pymavlink connection string) and fly ``mission`` on it."""
    link = open_link(connect, signing_key=signing_key, log_dir=options.log_dir)
    return fly_on_link(link, vehicle_file, mission, controller, options)
