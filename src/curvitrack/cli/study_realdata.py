"""``curvitrack study realdata``: every method on imported real pose logs, plus the sideslip."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import click

from curvitrack.cli.predictor_options import (
    every_option,
    horizons_option,
    lateral_drag_option,
    predictor_overrides,
)


def _check_scored(results: dict[str, dict], logs: tuple[Path, ...], warmup: float) -> None:
    """A method and horizon with nothing scored is an error, not a mean of 0 over 0 samples."""
    from curvitrack.cli.evaluate import unscored_reason
    from curvitrack.errors import InputError
    from curvitrack.io.poselog import read_pose_log

    paths = {path.stem: path for path in logs}
    for name, result in results.items():
        for method, per_horizon in result["stats"].items():
            for horizon, stats in per_horizon.items():
                if stats.count == 0:
                    t = read_pose_log(paths[name]).t
                    reason = unscored_reason(t, t, warmup, float(horizon))
                    raise InputError(
                        f"{paths[name]}: {method} at {horizon:g} s: nothing to score: {reason}"
                    )


@click.command()
@click.argument(
    "logs", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False, path_type=Path)
)
@horizons_option
@click.option("--warmup", type=float, default=10.0, show_default=True, help="Not scored [s].")
@every_option
@lateral_drag_option
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def realdata(
    logs: tuple[Path, ...],
    horizons: str,
    warmup: float,
    every: float,
    lateral_drag: float | None,
    as_json: bool,
) -> None:
    """Score curvitrack, lkf12, ukf3d on pose LOGS (from import-nmea / import-log).

    Also prints each log's sideslip (course over ground minus heading while faster than
    0.5 m/s) and CurviTrack with the steady sideslip removed from the heading (curvitrack-crab).
    """
    from curvitrack.cli.predictor_options import parse_horizon_option
    from curvitrack.configbase import require_finite
    from curvitrack.studies.realdata_study import run_realdata_study

    h = parse_horizon_option(horizons)
    warmup = require_finite("--warmup", warmup, non_negative=True)
    every = require_finite("--every", every, non_negative=True)
    overrides = predictor_overrides(lateral_drag)
    results = run_realdata_study(list(logs), h, warmup, every, overrides=overrides)
    _check_scored(results, logs, warmup)
    if as_json:
        click.echo(
            json.dumps(
                {
                    name: {
                        "sideslip": asdict(r["sideslip"]),
                        "stats": {
                            m: {f"{k:g}": s.as_dict() for k, s in per.items()}
                            for m, per in r["stats"].items()
                        },
                    }
                    for name, r in results.items()
                },
                indent=2,
            )
        )
        return
    from curvitrack.io.markdown import markdown_table

    methods = list(dict.fromkeys(m for r in results.values() for m in r["stats"]))
    # one column per method and horizon (one empty column without any)
    columns = [f"{m} {x:g} s" for m in methods for x in h] or [""]
    rows = []
    for name, r in results.items():
        s = r["sideslip"]
        cells = [
            f"{r['stats'][m][float(x)].mean:.2f}" if m in r["stats"] else "-"
            for m in methods
            for x in h
        ] or [""]
        sideslip = f"{s.median_deg:+.1f} / {s.spread_deg:.1f} / {s.p90_abs_deg:.1f}"
        rows.append((name, sideslip, *cells))
    header = ("log", "sideslip median / spread / p90 [deg]", *columns)
    click.echo(markdown_table(header, rows))
    click.echo(
        "cells: mean xy error [m]; each method on the pose log alone; warm-up "
        f"{warmup:g} s; scored every {every:g} s; "
        "curvitrack-crab: heading corrected by the median sideslip"
        + (f"; curvitrack Ky/m = {lateral_drag:g} 1/s" if lateral_drag is not None else "")
    )
