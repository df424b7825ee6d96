"""Open the link, fly, save the logs, close: the whole of one ``fly`` run as a function."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..config import VehicleFile
from ..config.mission import MissionConfig
from ..control.interface import Controller
from .errors import LinkError, OffboardError
from .flight import Flight, FlightResult, FlyOptions
from .flightlog import save_log
from .mav import Link, parse_connection
from .tlog import TlogWriter

TLOG_NAME = "mavlink.tlog"


def open_link(connect: str, *, signing_key: bytes | None, log_dir: Path | None) -> Link:
    """Validate the connection string and open it, logging to ``log_dir/mavlink.tlog``.

    Raises :class:`~.errors.LinkError` (exit 2) if ``log_dir`` cannot be created or written.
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


def fly_on_link(
    link: Link,
    vehicle_file: VehicleFile,
    mission: MissionConfig,
    controller: Controller,
    options: FlyOptions,
) -> FlightResult:
    """Fly on an open link; the flight log is written even if set-up fails half-way."""
    flight = Flight(link, vehicle_file, mission, controller, options)
    result: FlightResult | None = None
    try:
        result = flight.run()
        return result
    except OffboardError as exc:
        result = FlightResult(exc.exit_code, "setup_failed", str(exc))
        raise
    finally:
        try:
            if options.log_dir is not None:
                _save(flight, result, options)
        finally:
            link.close()


def _save(flight: Flight, result: FlightResult | None, options: FlyOptions) -> None:
    """Write the flight log; a full disk or a directory gone mid-flight is reported, and
    does not hide how the flight ended."""
    final = _logged_result(flight, result)
    try:
        save_log(options.log_dir, final.columns, final.meta)
    except OSError as exc:
        options.echo(f"could not write the flight log to {options.log_dir}: {exc.strerror or exc}")


def _logged_result(flight: Flight, result: FlightResult | None) -> FlightResult:
    """What the log records: ``result`` if it has rows, else what the flight recorded so
    far under ``result``'s exit code, outcome and message (a set-up failure), if any."""
    if result is not None and result.columns:
        return result
    final = flight._result()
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
