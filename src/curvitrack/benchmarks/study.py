"""``curvitrack bench study``: chase-study throughput on 1 and 2 local workers, in one run.

The same attempts (the chase study's default configuration, ``--attempts`` per method) run once
in this process (``--workers 1``) and once on a 2-process Dask LocalCluster (the study engine,
:mod:`curvitrack.studies.engine`), each into a fresh temporary store. The cluster is started and
every worker has imported the simulator before the clock starts: the figure is the study's
throughput, not the cluster's start-up (a one-off per command, printed beside it). Goal: a
speed-up of at least 1.8 on a 2-core machine. ``--json`` prints ``{"attempts_per_s_1",
"attempts_per_s_2", "speedup", ...}``.
"""

from __future__ import annotations

import json
import time

import click

GOAL_SPEEDUP = 1.8


def _warm(_: int) -> bool:
    """A task that makes a worker import the closed loop (untimed)."""
    import curvitrack.sim.closed_loop  # noqa: F401

    return True


@click.command("study")
@click.option("--attempts", type=int, default=4, show_default=True, help="Attempts per method.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def study(attempts: int, as_json: bool) -> None:
    """Attempts per second of the chase study on 1 and 2 local workers, and their ratio."""
    from curvitrack.errors import InputError
    from curvitrack.studies.chase_study import ChaseStudyConfig, run_chase_study
    from curvitrack.studies.engine import Engine

    if attempts < 1:
        raise InputError(f"--attempts must be >= 1, got {attempts}")
    config = ChaseStudyConfig(attempts=attempts)
    total = attempts * len(config.methods)
    rates = {}
    with Engine(1) as engine:
        start = time.perf_counter()
        run_chase_study(config, engine=engine, progress=False)
        rates[1] = total / (time.perf_counter() - start)
    with Engine(2) as engine:
        start = time.perf_counter()
        client = engine.client()
        client.gather(client.map(_warm, range(2), pure=False))
        startup = time.perf_counter() - start
        start = time.perf_counter()
        run_chase_study(config, engine=engine, progress=False)
        rates[2] = total / (time.perf_counter() - start)
    result = {
        "attempts_per_s_1": rates[1],
        "attempts_per_s_2": rates[2],
        "speedup": rates[2] / rates[1],
        "goal_speedup": GOAL_SPEEDUP,
        "attempts": total,
        "cluster_startup_s": startup,
    }
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    click.echo(
        f"chase study, {total} attempts: {rates[1]:.3f} attempts/s on 1 worker, {rates[2]:.3f} "
        f"on 2 (speed-up x{result['speedup']:.2f}, goal >= {GOAL_SPEEDUP:g}); cluster start-up "
        f"{startup:.1f} s, not timed"
    )
