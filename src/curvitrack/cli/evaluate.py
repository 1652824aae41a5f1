"""``curvitrack evaluate``: xy prediction errors of several methods on one log (Table I layout)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from curvitrack.cli.predictor_options import (
    every_option,
    horizons_option,
    lateral_drag_option,
    parse_horizon_option,
    parse_methods_option,
    predictor_overrides,
)
from curvitrack.configbase import require_finite
from curvitrack.errors import InputError

if TYPE_CHECKING:  # the command line imports numpy only when it runs
    import numpy as np
    from numpy.typing import NDArray


def format_table(results: dict[str, dict[str, dict[str, float]]]) -> str:
    """Markdown table: horizon, method, mean / max / std [m], count."""
    from curvitrack.io.markdown import markdown_table

    header = ("horizon [s]", "method", "mean [m]", "max [m]", "std [m]", "n")
    rows = [
        (horizon, method, f"{s['mean']:.3f}", f"{s['max']:.3f}", f"{s['std']:.3f}", s["count"])
        for horizon, methods in results.items()
        for method, s in methods.items()
    ]
    return markdown_table(header, rows)


def unscored_reason(
    log_t: NDArray[np.float64], truth_t: NDArray[np.float64], warmup: float, horizon: float
) -> str:
    """Why no prediction of a log could be scored at ``horizon`` against a truth, in words."""
    if truth_t[-1] < log_t[0] + horizon or truth_t[0] > log_t[-1]:
        return (
            f"the truth (t = {truth_t[0]:g} .. {truth_t[-1]:g} s) does not overlap the "
            f"log's predictions (t = {log_t[0]:g} .. {log_t[-1]:g} s, + {horizon:g} s)"
        )
    start = truth_t[0] + warmup
    if start > log_t[-1]:
        return (
            f"the warm-up of {warmup:g} s ends at t = {start:g} s, after the log's last pose "
            f"(t = {log_t[-1]:g} s); give a shorter --warmup"
        )
    return (
        f"no prediction issued after the warm-up ({warmup:g} s) has its target time "
        f"within the truth; give a shorter horizon, warm-up or --every"
    )


def horizon_key(h: float) -> str:
    """``1.0 -> "1"``, ``0.5 -> "0.5"``: the JSON key of a horizon."""
    return f"{h:g}"


@click.command()
@click.argument("log", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option(
    "--truth",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="Ground-truth pose log (default: the log's own later poses).",
)
@click.option(
    "--methods",
    default="curvitrack,lkf12,ukf3d",
    show_default=True,
    help="Comma-separated predictors.",
)
@horizons_option
@click.option(
    "--sensors",
    "sensors_dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Sensor folder for the baselines' extra sensors (see `predict`).",
)
@click.option(
    "--warmup",
    type=float,
    default=5.0,
    show_default=True,
    help="Predictions issued in the first WARMUP seconds are not scored [s].",
)
@every_option
@lateral_drag_option
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def evaluate(
    log: Path,
    truth: Path | None,
    methods: str,
    horizons: str,
    sensors_dir: Path | None,
    warmup: float,
    every: float,
    lateral_drag: float | None,
    as_json: bool,
) -> None:
    """Score each method's xy predictions at each horizon: mean, max and std of the error.

    A horizon at which no prediction can be scored (a warm-up longer than the log, a truth that
    does not overlap it) is an error, not a mean of 0 over 0 samples.
    """
    from curvitrack.cli.predict import measurement_stream
    from curvitrack.io.poselog import read_pose_log
    from curvitrack.prediction.registry import make_predictor, method_config
    from curvitrack.studies.prediction_metrics import evaluate as score

    names = parse_methods_option(methods)
    h = parse_horizon_option(horizons)
    warmup = require_finite("--warmup", warmup, non_negative=True)
    every = require_finite("--every", every, non_negative=True)
    results: dict[str, dict[str, dict[str, float]]] = {horizon_key(x): {} for x in h}
    used = {}
    reference = read_pose_log(truth) if truth is not None else None
    for name in names:
        poses, stream, sensors = measurement_stream(log, name, sensors_dir)
        overrides = predictor_overrides(lateral_drag).get(name, {})
        predictor = make_predictor(name, method_config(name, sensors, **overrides))
        against = poses if reference is None else reference
        stats = score(predictor, stream, against, h, warmup_s=warmup, every_s=every)
        for horizon, s in stats.items():
            if s.count == 0:
                reason = unscored_reason(poses.t, against.t, warmup, horizon)
                raise InputError(f"{log}: {name} at {horizon:g} s: nothing to score: {reason}")
            results[horizon_key(horizon)][name] = s.as_dict()
        used[name] = {"sensors": list(sensors), "rejected": dict(predictor.rejections)}
    if as_json:
        click.echo(json.dumps({"warmup_s": warmup, "horizons": results, "methods": used}, indent=2))
        return
    click.echo(f"warm-up: {warmup:g} s not scored; truth: {truth or 'the log itself'}")
    for name, info in used.items():
        click.echo(
            f"{name}: sensors {', '.join(info['sensors'])}; rejected {info['rejected'] or 'none'}"
        )
    click.echo(format_table(results))
