"""What ``tune`` leaves in ``--out DIR`` once the workers are done.

- ``best_vehicle.yaml``: the input vehicle YAML with the best trial's gains (a full vehicle
  file that ``simulate``, ``montecarlo`` and ``fly`` load), its header naming the study,
  the trial, its cost and the command;
- ``summary.json``: the best trial (number, cost and its terms, parameters, per-draw RMSE),
  the start trial's cost (the input's own gains, when the space contains them), the count
  of trials per state;
- ``history.png``, ``importance.png``, ``parallel_coordinate.png``: Optuna's matplotlib
  plots (cost per trial with the running best; PED-ANOVA parameter importance, which needs
  no scikit-learn; each trial as a line through its parameters).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import optuna
import yaml
from optuna.trial import FrozenTrial, TrialState

from ..config import load_vehicle_file
from ..metrics import json_safe
from .space import SearchSpace

#: File names in ``--out``.
BEST_YAML = "best_vehicle.yaml"
SUMMARY = "summary.json"
PLOTS = ("history.png", "importance.png", "parallel_coordinate.png")


def start_trial(study: optuna.Study) -> FrozenTrial | None:
    """The finished trial of the input's own gains, if the study has one."""
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if t.user_attrs.get("start"):
            return t
    return None


def write_best_vehicle(space: SearchSpace, best: FrozenTrial, path: Path, header: str) -> Path:
    """The input vehicle YAML with ``best``'s gains, checked by loading it back."""
    text = yaml.safe_dump(space.vehicle_data(best.params), sort_keys=False, default_flow_style=None)
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    path.write_text(comment + text, encoding="utf-8")
    load_vehicle_file(path)
    return path


def summary(study: optuna.Study, space: SearchSpace, best: FrozenTrial) -> dict[str, Any]:
    """The JSON summary of the study (see the module docstring)."""
    start = start_trial(study)
    states = {s.name: 0 for s in TrialState}
    for t in study.get_trials(deepcopy=False):
        states[t.state.name] += 1
    return json_safe(
        {
            "study": study.study_name,
            "controller": space.controller,
            "best": _trial_dict(best),
            "start": None if start is None else _trial_dict(start),
            "trials": states,
        }
    )  # type: ignore[return-value]


def _trial_dict(t: FrozenTrial) -> dict[str, Any]:
    return {
        "number": t.number,
        "cost_mm": t.value,
        "terms": t.user_attrs.get("terms"),
        "params": t.params,
        "rmse_position_m": t.user_attrs.get("rmse_position_m"),
    }


def write_summary(data: dict[str, Any], out: Path) -> Path:
    path = out / SUMMARY
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return path


def write_plots(study: optuna.Study, out: Path) -> list[str]:
    """The three PNGs; returns a note per plot that could not be drawn (too few trials)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.importance import PedAnovaImportanceEvaluator
    from optuna.visualization import matplotlib as ovm

    makers = (
        lambda: ovm.plot_optimization_history(study),
        lambda: ovm.plot_param_importances(study, evaluator=PedAnovaImportanceEvaluator()),
        lambda: ovm.plot_parallel_coordinate(study),
    )
    notes: list[str] = []
    for name, make in zip(PLOTS, makers, strict=True):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # optuna.visualization.matplotlib is experimental
            try:
                ax = make()
            except (ValueError, RuntimeError) as exc:
                notes.append(f"{name}: not drawn ({exc})")
                continue
        fig = _figure(ax)
        fig.tight_layout()
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
    return notes


def _figure(ax: Any) -> Any:
    first = ax.ravel()[0] if hasattr(ax, "ravel") else ax
    return first.get_figure()


def header_lines(study: optuna.Study, best: FrozenTrial, command: str) -> str:
    """The comment block of ``best_vehicle.yaml``."""
    return (
        f"Tuned by mcopter-offboard tune: study {study.study_name!r}, best of "
        f"{len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))} trials: "
        f"trial {best.number}, cost {best.value:.3f} mm (tune.cost)\n"
        f"command: {command}"
    )
