"""A fleet's rows, its summary (percentiles per controller and metric) and its figures.

Percentiles are numpy's default (linear interpolation between order statistics, over the
runs whose value is defined: NaN = an empty window is left out and counted). A recovery that
never happens is +inf and sorts last: a percentile that falls on or beyond it is +inf
(JSON null, with ``n_inf`` saying how many).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..metrics import Metrics
from .runner import RunResult

#: The numeric metrics summarised and plotted (every field of Metrics but the flags).
METRICS = tuple(name for name, kind in Metrics.__annotations__.items() if kind in ("float", float))
PERCENTILES = (5.0, 50.0, 95.0)


def row(result: RunResult) -> dict[str, object]:
    """One run as flat columns: controller, run, every metric, the draw, the flags."""
    out: dict[str, object] = {"controller": result.controller, "run": result.draw.index}
    out.update(asdict(result.metrics))
    out.update(result.draw.row())
    out["diverged"] = result.diverged
    out["failed"] = result.failed
    return out


def write_csv(path: Path, results: Sequence[RunResult]) -> Path:
    """One row per run (``row``); an undefined metric is ``nan``, a recovery that never
    happens ``inf`` (what ``float()`` and pandas read back)."""
    rows = [row(r) for r in results]
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


def percentile(values: np.ndarray, q: float) -> float:
    """The q-th percentile by linear interpolation between the order statistics at
    (n - 1) q / 100 (numpy's default), written out so that an infinite order statistic
    gives +inf instead of numpy's inf - inf = NaN."""
    x = np.sort(values)
    h = (x.size - 1) * q / 100.0
    lo = math.floor(h)
    a, b = float(x[lo]), float(x[min(lo + 1, x.size - 1)])
    frac = h - lo
    return a if frac == 0.0 or a == b else a + frac * (b - a)


def _stats(values: np.ndarray) -> dict[str, float | int | None]:
    defined = values[~np.isnan(values)]
    out: dict[str, float | int | None] = {
        "n": int(defined.size),
        "n_undefined": int(values.size - defined.size),
        "n_inf": int(np.isinf(defined).sum()),
    }
    for q in PERCENTILES:
        out[f"p{q:g}"] = percentile(defined, q) if defined.size else None
    out["max"] = float(defined.max()) if defined.size else None
    return out


def summarize(results: Sequence[RunResult]) -> dict[str, dict[str, object]]:
    """Per controller: runs, crash / divergence counts, the failing draws, and p5, p50,
    p95 and max of every metric (non-finite numbers still floats: see ``json_safe``)."""
    out: dict[str, dict[str, object]] = {}
    for name in dict.fromkeys(r.controller for r in results):
        mine = [r for r in results if r.controller == name]
        failed = [r for r in mine if r.failed]
        out[name] = {
            "runs": len(mine),
            "crashed": sum(r.metrics.crashed for r in mine),
            "diverged": sum(r.diverged for r in mine),
            "failed": len(failed),
            "failed_draws": [
                {"crashed": r.metrics.crashed, "diverged": r.diverged, **r.draw.row()}
                for r in failed
            ],
            "metrics": {
                m: _stats(np.array([getattr(r.metrics, m) for r in mine], dtype=float))
                for m in METRICS
            },
        }
    return out


def figures(results: Sequence[RunResult], out_dir: Path) -> list[Path]:
    """One PNG per metric: the empirical CDF of each controller, side by side on one axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    names = list(dict.fromkeys(r.controller for r in results))
    paths = []
    for metric in METRICS:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for name in names:
            v = np.array([getattr(r.metrics, metric) for r in results if r.controller == name])
            v = v[np.isfinite(v)]
            if v.size:
                ax.ecdf(v, label=f"{name} ({v.size} runs)")
            else:
                ax.plot([], [], label=f"{name} (no finite value)")
        ax.set_xlabel(metric)
        ax.set_ylabel("fraction of runs <= x")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        fig.tight_layout()
        path = out_dir / f"{metric}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
