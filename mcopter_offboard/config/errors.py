"""The one error type every bad configuration raises."""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

#: A bad value is quoted in the error up to this many characters (a pasted blob is not).
MAX_INPUT_CHARS = 80


class ConfigError(ValueError):
    """A configuration file is unreadable or invalid.

    The message names the file, the key path (dotted, list indices in brackets) and the
    reason, e.g. ``configs/q.yaml: vehicle.mass_kg: must be > 0 (got -4.9)``.
    """


def _key_path(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "<root>"


def _reason(err: dict) -> str:
    kind = err["type"]
    if kind == "missing":
        return "missing required key"
    if kind == "extra_forbidden":
        return "unknown key"
    msg = str(err["msg"])
    msg = msg.removeprefix("Value error, ")
    if "input" in err and kind not in ("missing",) and not isinstance(err["input"], dict):
        got = repr(err["input"])
        if len(got) > MAX_INPUT_CHARS:
            got = got[: MAX_INPUT_CHARS - 3] + "..."
        msg += f" (got {got})"
    return msg


def from_validation_error(source: str | Path, exc: ValidationError) -> ConfigError:
    """Turn pydantic's error list into one message: ``file: key.path: reason; ...``."""
    parts = [f"{_key_path(tuple(e['loc']))}: {_reason(e)}" for e in exc.errors()]
    return ConfigError(f"{source}: " + "; ".join(parts))
