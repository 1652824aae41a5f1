"""``curvitrack bench study``: chase-study throughput on 1 and 2 local workers, in one run.

The same attempts (the chase study's default configuration, ``--attempts`` per method) run in
this process (``--workers 1``) and on a 2-process Dask LocalCluster (the study engine,
:mod:`curvitrack.studies.engine`), each into a fresh temporary store, in ``--rounds`` adjacent
pairs; the speed-up is the median of the pairs' ratios (the shared machine's speed drifts between
minutes: one pair's two runs see nearly the same machine). The cluster is started and every
process has imported the simulator and loaded its compiled kernels before the clock starts: the
figure is the study's throughput, not the cluster's start-up (a one-off per command, printed
beside it). Goal: a speed-up of at least 1.8 on a 2-core machine. ``--json`` prints
``{"attempts_per_s_1", "attempts_per_s_2", "speedup", "speedups", ...}``.
"""

from __future__ import annotations

import json
import time

import click

GOAL_SPEEDUP = 1.8


def _warm(_: int) -> bool:
    """A task that makes a worker import the closed loop and load its compiled kernels from the
    cache (a short chase that lands; untimed: ~0.3 s per process, a one-off like the import)."""
    from curvitrack.configbase import build_config
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.closed_loop import run_chase

    warm_up = {"duration": 8.0, "landing_time": 1.0}  # following, landing, touching down
    run_chase(build_config(ChaseConfig, warm_up, "bench study warm-up"), "curvitrack", 0)
    return True


def _rate(engine, config, total: int) -> float:
    """Attempts per second of one chase study of ``config`` on ``engine`` (a fresh store)."""
    from curvitrack.studies.chase_study import run_chase_study

    start = time.perf_counter()
    run_chase_study(config, engine=engine, progress=False)
    return total / (time.perf_counter() - start)


@click.command("study")
@click.option(
    "--attempts",
    type=int,
    default=16,
    show_default=True,
    help="Attempts per method (fewer leave one worker idle at the end of each run for a larger "
    "share of it).",
)
@click.option(
    "--rounds",
    type=int,
    default=3,
    show_default=True,
    help="Rounds of (1 worker, then 2 workers); the speed-up is the median of the rounds' ratios "
    "(adjacent runs: the shared machine's drifting speed cancels).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def study(attempts: int, rounds: int, as_json: bool) -> None:
    """Attempts per second of the chase study on 1 and 2 local workers, and their ratio."""
    from statistics import median

    from curvitrack.errors import InputError
    from curvitrack.studies.chase_study import ChaseStudyConfig
    from curvitrack.studies.engine import Engine

    if attempts < 1 or rounds < 1:
        raise InputError(f"--attempts and --rounds must be >= 1, got {attempts} and {rounds}")
    config = ChaseStudyConfig(attempts=attempts)
    total = attempts * len(config.methods)
    with Engine(1) as one, Engine(2) as two:
        start = time.perf_counter()
        client = two.client()
        client.gather(client.map(_warm, range(2), pure=False))
        startup = time.perf_counter() - start
        _warm(0)  # this process warms up too, untimed
        pairs = [(_rate(one, config, total), _rate(two, config, total)) for _ in range(rounds)]
    ratios = [b / a for a, b in pairs]
    result = {
        "attempts_per_s_1": median(a for a, _ in pairs),
        "attempts_per_s_2": median(b for _, b in pairs),
        "speedup": median(ratios),
        "speedups": ratios,
        "goal_speedup": GOAL_SPEEDUP,
        "attempts": total,
        "rounds": rounds,
        "cluster_startup_s": startup,
    }
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    click.echo(
        f"chase study, {total} attempts x {rounds} rounds: {result['attempts_per_s_1']:.3f} "
        f"attempts/s on 1 worker, {result['attempts_per_s_2']:.3f} on 2 (medians); speed-up "
        f"x{result['speedup']:.2f} (rounds: {', '.join(f'{r:.2f}' for r in ratios)}; goal >= "
        f"{GOAL_SPEEDUP:g}); cluster start-up {startup:.1f} s, not timed"
    )
