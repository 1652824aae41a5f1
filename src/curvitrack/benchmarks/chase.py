"""``curvitrack bench sim`` (alias ``bench chase``): real-time factor of the closed loop (vessel,
camera, predictor, mission, MPC, quadrotor), one core.

Target: real-time factor >= 20 including MPC and predictor (for study campaigns: >= 100).
Prints the median of several seeded runs (simulated seconds per wall second, and per CPU
second of the process: steadier on a shared machine), and the median MPC solve time of one
run. ``--json`` prints ``{"real_time_factor": r, ...}``.

``--baseline SRC`` times another source tree (e.g. ``../main/src``, a clean checkout of main)
beside this one in the same run: every timed run is a fresh process (a short warm-up chase, then
the timed one), the two trees take turns with the same seeds, and the medians and their ratios
are printed. The runs' median follow distances are printed too: equal numbers say the two trees
computed the same chases.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import click

from curvitrack.benchmarks.timing import time_call

if TYPE_CHECKING:
    from curvitrack.sim.chase_log import ChaseResult

TARGET_RTF = 20.0

#: One timed chase in a fresh interpreter, using only the API that old trees share: prints JSON.
_ONE_RUN = """
import json, sys, time
import numpy as np
from curvitrack.configbase import build_config
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.closed_loop import run_chase
o = json.loads(sys.argv[1])
fields = {"scenario": o["scenario"], "duration": o["warmup"]}
run_chase(build_config(ChaseConfig, fields, "options"), o["predictor"], 0)
config = build_config(ChaseConfig, fields | {"duration": o["duration"]}, "options")
wall, cpu = time.perf_counter(), time.process_time()
result = run_chase(config, o["predictor"], o["seed"])
wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
print(json.dumps({"wall_s": wall, "cpu_s": cpu,
                  "mpc_solve_median_ms": 1e3 * float(np.median(result.solve_time)),
                  "median_follow_distance_m": float(np.median(result.distance))}))
"""


def _run_in(source: Path, options: dict[str, object]) -> dict[str, float]:
    """One timed chase of the tree ``source`` (its ``src`` folder) in a fresh process."""
    env = os.environ | {"PYTHONPATH": str(source)}
    done = subprocess.run(
        [sys.executable, "-c", _ONE_RUN, json.dumps(options)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise click.ClickException(f"the chase in {source} failed: {last}")
    return json.loads(done.stdout)


def _side_by_side(baseline: Path, repeats: int, options: dict[str, object]) -> dict[str, float]:
    """Medians of this tree and ``baseline`` taking turns (same seeds), and their ratios."""
    here = Path(__file__).resolve().parents[2]
    runs: dict[str, list[dict[str, float]]] = {"new": [], "old": []}
    for seed in range(1, repeats + 1):  # the seeds of the in-process timed runs
        for side, source in (("old", baseline), ("new", here)):
            runs[side].append(_run_in(source, options | {"seed": seed}))
    duration = float(options["duration"])  # type: ignore[arg-type]
    result: dict[str, float] = {"simulated_s": duration, "repeats": repeats}
    for side, side_runs in runs.items():
        for key in ("wall_s", "cpu_s", "mpc_solve_median_ms", "median_follow_distance_m"):
            result[f"{side}_{key}"] = statistics.median(r[key] for r in side_runs)
        result[f"{side}_real_time_factor"] = duration / result[f"{side}_wall_s"]
        result[f"{side}_cpu_real_time_factor"] = duration / result[f"{side}_cpu_s"]
    result["speedup_wall"] = result["old_wall_s"] / result["new_wall_s"]
    result["speedup_cpu"] = result["old_cpu_s"] / result["new_cpu_s"]
    result["same_follow_distances"] = float(
        all(
            abs(n["median_follow_distance_m"] - o["median_follow_distance_m"]) <= 1e-6
            for n, o in zip(runs["new"], runs["old"], strict=True)
        )
    )
    return result


def _print_side_by_side(result: dict[str, float], baseline: Path) -> None:
    for side, title in (("old", f"baseline {baseline}"), ("new", "this tree")):
        click.echo(
            f"{title}: real-time factor {result[f'{side}_real_time_factor']:.1f} (wall), "
            f"{result[f'{side}_cpu_real_time_factor']:.1f} (CPU); MPC median "
            f"{result[f'{side}_mpc_solve_median_ms']:.3f} ms; median follow distance "
            f"{result[f'{side}_median_follow_distance_m']:.4f} m"
        )
    same = "the same" if result["same_follow_distances"] else "DIFFERENT"
    click.echo(
        f"speed-up {result['speedup_wall']:.2f}x (wall), {result['speedup_cpu']:.2f}x (CPU), "
        f"medians of {result['repeats']:g} runs each taking turns; follow distances {same}"
    )


@click.command("sim")
@click.option("--duration", type=float, default=60.0, show_default=True, help="Simulated time [s].")
@click.option("--repeats", type=int, default=3, show_default=True, help="Timed runs.")
@click.option("--scenario", default="triangle", show_default=True)
@click.option("--predictor", default="curvitrack", show_default=True)
@click.option(
    "--baseline",
    type=click.Path(exists=True, file_okay=False, path_type=Path),
    default=None,
    help="Another tree's src folder (e.g. a clean checkout of main) to time beside this one.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def sim(
    duration: float,
    repeats: int,
    scenario: str,
    predictor: str,
    baseline: Path | None,
    as_json: bool,
) -> None:
    """Time follow-only chases (no landing, so every run lasts the full duration)."""
    import numpy as np

    from curvitrack.configbase import build_config
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.closed_loop import run_chase

    config = build_config(ChaseConfig, {"scenario": scenario, "duration": duration}, "options")
    config_text = f"{config.vessel} at {config.speed:g} m/s"
    if repeats < 1:
        raise click.BadParameter("must be >= 1", param_hint="--repeats")
    if baseline is not None:
        options = {
            "scenario": scenario,
            "duration": duration,
            "predictor": predictor,
            "warmup": min(duration, 2.0),
        }
        compared = _side_by_side(baseline.resolve(), repeats, options)
        if as_json:
            click.echo(json.dumps(compared, indent=2))
        else:
            click.echo(f"closed loop, {scenario} ({config_text}), {predictor}, {duration:g} s")
            _print_side_by_side(compared, baseline)
        return
    results: list[ChaseResult] = []
    cpu: list[float] = []

    def timed_run() -> None:
        start = time.process_time()
        results.append(run_chase(config, predictor, len(results)))
        cpu.append(time.process_time() - start)

    timing = time_call(timed_run, repeats)
    cpu_per_run = statistics.median(cpu[1:])  # without time_call's warm-up run
    last = results[-1]
    result = {
        "simulated_s": duration,
        "median_wall_s": timing.median,
        "real_time_factor": duration / timing.median,
        "cpu_real_time_factor": duration / cpu_per_run,
        "target_real_time_factor": TARGET_RTF,
        "mpc_solve_median_ms": 1e3 * float(np.median(last.solve_time)),
        "median_follow_distance_m": float(np.median(last.distance)),
        "repeats": repeats,
    }
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    click.echo(
        f"closed loop, {scenario} ({config_text}), {predictor}: {duration:g} s simulated in "
        f"{timing.median:.2f} s median "
        f"(real-time factor {result['real_time_factor']:.1f}, target >= {TARGET_RTF:g}; "
        f"{result['cpu_real_time_factor']:.1f} per CPU second); "
        f"MPC median {result['mpc_solve_median_ms']:.2f} ms; median follow distance "
        f"{result['median_follow_distance_m']:.2f} m"
    )
