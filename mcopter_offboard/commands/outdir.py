"""The ``--out DIR`` of the study commands (``simulate``, ``montecarlo``): made once, or why not."""

from __future__ import annotations

from pathlib import Path


def make_out_dir(out: Path) -> str | None:
    """Create ``out`` (and its parents); None on success, else the one-line reason."""
    if out.exists() and not out.is_dir():
        return f"--out: {out} exists and is not a directory"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"--out: cannot create {out} ({exc.strerror or exc})"
    return None
