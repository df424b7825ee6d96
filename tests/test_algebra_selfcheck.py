"""``run_selfcheck``: passes on the real algebra, fails (exit 1) when a law is broken."""

from __future__ import annotations

import numpy as np
import pytest

from mcopter_offboard import algebra, selfcheck


def test_selfcheck_passes_and_prints_the_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert selfcheck.run_selfcheck() == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.endswith(" ok")]
    assert len(rows) == 9
    for row in rows:  # every reported worst error is a number below 1e-12
        assert float(row.split()[-3]) < 1e-12
    assert "all checks passed" in out


def test_selfcheck_fails_on_a_broken_product(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    good = algebra._mul

    def off_by_a_bit(a, b):  # scalar part wrong by 1e-9: breaks every law using products
        c = good(a, b)
        return (c[0] + 1e-9, *c[1:])

    monkeypatch.setattr(algebra, "_mul", off_by_a_bit)
    assert selfcheck.run_selfcheck() == 1
    assert "FAIL" in capsys.readouterr().out


def test_selfcheck_reports_a_crash_as_failure(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def boom(self: algebra.Motor) -> np.ndarray:
        raise RuntimeError("no log today")

    monkeypatch.setattr(algebra.Motor, "log", boom)
    assert selfcheck.run_selfcheck() == 1
    out = capsys.readouterr().out
    assert "raised RuntimeError" in out and "FAIL" in out
