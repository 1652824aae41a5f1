"""``curvitrack tune``: fit every method's noise parameters by one and the same procedure."""

from __future__ import annotations

import json
from pathlib import Path

import click


@click.command()
@click.option(
    "--methods",
    default="curvitrack,curvitrack_fixed,lkf12,ukf3d",
    show_default=True,
    help="Comma-separated predictors to tune (curvitrack_fixed: the paper's fixed Ky/m).",
)
@click.option(
    "--on",
    "cases",
    type=click.Choice(["family", "wamv"]),
    default="family",
    show_default=True,
    help="family: every vessel of the family, each manoeuvre (pose alone, every method); wamv: "
    "the earlier WAM-V lawnmower and triangle (seeds 101, 102; the baselines with four sensors).",
)
@click.option(
    "--budget",
    type=click.IntRange(min=1),
    default=24,
    show_default=True,
    help="Objective evaluations per method (the same for every method).",
)
@click.option(
    "--duration",
    type=float,
    default=60.0,
    show_default=True,
    help="Simulated seconds per tuning case.",
)
@click.option(
    "--workers",
    type=int,
    default=None,
    help="--on family: local worker processes (a Dask LocalCluster; default: the core count); "
    "1 runs in this process.",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="tcp://HOST:PORT",
    help="--on family: run on this running Dask cluster instead of local workers.",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Write the tuned parameters as TOML (one table per method).",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def tune(
    methods: str,
    cases: str,
    budget: int,
    duration: float,
    workers: int | None,
    scheduler: str | None,
    out: Path | None,
    as_json: bool,
) -> None:
    """Tune by a fixed-budget coordinate search in log space (curvitrack.studies.tuning).

    The objective is the sum over the tuning cases of the 1 s and 2 s mean xy errors. The
    prediction study's figure-8 (seed 7) is never a tuning case.
    """
    from curvitrack.configbase import require_finite
    from curvitrack.errors import InputError
    from curvitrack.io.files import check_output_file, write_text
    from curvitrack.studies.engine import check_workers

    names = list(dict.fromkeys(name.strip() for name in methods.split(",") if name.strip()))
    if not names:
        raise InputError("--methods: give at least one method")
    duration = require_finite("--duration", duration, positive=True)
    check_workers(workers, scheduler)
    if cases != "family" and (workers is not None or scheduler is not None):
        raise InputError("--workers and --scheduler need --on family (--on wamv runs in-process)")
    if out is not None:
        check_output_file(out)
    if cases == "family":
        results = _tune_family(names, budget, duration, workers, scheduler, as_json)
    else:
        results = _tune_wamv(names, budget, duration)
    for name, r in results.items():
        if not as_json:
            click.echo(
                f"{name}: objective {r['default_objective_m']:.3f} -> {r['objective_m']:.3f} m: "
                f"{r['parameters']}"
            )
    if out is not None:
        lines = [f"# curvitrack tune --on {cases} --budget {budget} --duration {duration:g}"]
        for name, r in results.items():
            lines.append(f"\n[{name}]")
            lines += [f"{k} = {v!r}" for k, v in r["parameters"].items()]
        write_text(out, "\n".join(lines) + "\n")
    if as_json:
        click.echo(json.dumps(results, indent=2))


def _tune_family(
    names, budget: int, duration: float, workers: int | None, scheduler: str | None, quiet: bool
) -> dict:
    from curvitrack.configbase import build_config
    from curvitrack.studies.generalization import GeneralizationSettings, tune_on_family

    settings = build_config(
        GeneralizationSettings, {"duration": duration, "budget": budget}, source="tune options"
    )
    say = None if quiet else (lambda line: click.echo(line, err=True))
    tuned = tune_on_family(settings, names, workers=workers, scheduler=scheduler, progress=say)
    return {
        name: {"parameters": best, "objective_m": cost, "default_objective_m": default}
        for name, (best, default, cost) in tuned.items()
    }


def _tune_wamv(names, budget: int, duration: float) -> dict:
    from curvitrack.cli.predictor_options import parse_methods_option
    from curvitrack.studies.prediction_cases import CaseSettings, simulate_case
    from curvitrack.studies.tuning import TUNING_CASES, tune_method

    settings = CaseSettings(duration=duration, every_s=0.5)
    cases = [simulate_case(scenario, seed, settings) for scenario, seed in TUNING_CASES]
    results = {}
    for name in parse_methods_option(",".join(names)):
        result = tune_method(name, cases, settings, budget)
        results[name] = {
            "parameters": result.parameters,
            "objective_m": result.objective,
            "default_objective_m": result.default_objective,
        }
    return results
